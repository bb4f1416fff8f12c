"""Episode logs of the demo and of nominal seeds, with wall times taken out, to compare code.

A behaviour-preserving change must leave every episode the same. This script writes, into
``--out DIR``, the demo's episode logs and the logs of set-table then stow-away for each
nominal seed (prepared as ``benchmarks/episodes.py`` prepares the robot), each record with
its wall-clock fields removed (``seconds``, ``wall``, ``elapsed``), so two runs of the same
code give byte-identical files. With ``--compare OTHER`` it then compares the two folders
file by file and prints the first record that differs.

    python -m benchmarks.episode_logs --seeds 25 --out /tmp/logs-before
    # ... change the code ...
    python -m benchmarks.episode_logs --seeds 25 --out /tmp/logs-after --compare /tmp/logs-before
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script, too

#: Record fields that hold wall-clock time, which differs from run to run.
WALL_FIELDS = frozenset({"seconds", "wall", "elapsed"})


def strip_wall(value: Any) -> Any:
    """Return a JSON value with every wall-clock field removed, recursively."""
    if isinstance(value, dict):
        return {k: strip_wall(v) for k, v in value.items() if k not in WALL_FIELDS}
    if isinstance(value, list):
        return [strip_wall(v) for v in value]
    return value


def normalised(text: str) -> str:
    """Return JSON Lines text with the wall-clock fields of every record removed."""
    return "".join(
        json.dumps(strip_wall(json.loads(line)), sort_keys=True) + "\n"
        for line in text.splitlines()
        if line.strip()
    )


def demo_logs(out: Path) -> None:
    """Run the demo in a scratch folder and write its normalised episode logs into out."""
    from executive.cli import main as groundsym

    with tempfile.TemporaryDirectory() as scratch:
        code = groundsym(["demo", "--out", scratch])
        if code != 0:
            raise SystemExit(f"groundsym demo exited {code}")
        for name in ("set-table.jsonl", "stow-away.jsonl"):
            text = (Path(scratch) / name).read_text(encoding="utf-8")
            (out / f"demo-{name}").write_text(normalised(text), encoding="utf-8")
        for name in ("symbols.json", "set-table.pddl", "stow-away.pddl"):
            source = Path(scratch) / name
            if source.exists():
                (out / f"demo-{name}").write_bytes(source.read_bytes())


def seed_logs(out: Path, seeds: Sequence[int]) -> None:
    """Write the normalised logs of set-table then stow-away for each nominal seed into out."""
    from benchmarks.episodes import TASKS, prepare, run_prepared
    from executive.planning import Planner
    from sim.kitchen import Kitchen

    prepared = prepare()
    with Planner(backend="direct") as planner:
        for seed in seeds:
            memory = prepared.memory.copy()
            with Kitchen(seed=seed) as kitchen:
                for task in TASKS:
                    result = run_prepared(prepared, kitchen, memory, task, seed, planner)
                    text = normalised(result.log.to_text())
                    (out / f"seed-{seed:03d}-{task}.jsonl").write_text(text, encoding="utf-8")
            print(f"  seed {seed}: done", flush=True)


def digest(folder: Path) -> dict[str, str]:
    """Return the SHA-256 of every file in a folder, by name."""
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.is_file()
    }


def compare(ours: Path, theirs: Path) -> int:
    """Print how this run's files differ from another run's; return how many differ."""
    a, b = digest(ours), digest(theirs)
    differing = 0
    absent = sorted(set(b) - set(a))
    if absent:
        print(f"{len(absent)} file(s) of the other run not written here (not compared)")
    for name in sorted(a):
        if a[name] == b.get(name):
            continue
        differing += 1
        if name not in b:
            print(f"{name}: only in this run")
            continue
        left = (ours / name).read_text(encoding="utf-8").splitlines()
        right = (theirs / name).read_text(encoding="utf-8").splitlines()
        for number, (x, y) in enumerate(zip(left, right, strict=False), start=1):
            if x != y:
                print(f"{name}:{number}: differs\n  this:  {x[:300]}\n  other: {y[:300]}")
                break
        else:
            print(f"{name}: {len(left)} lines here, {len(right)} in the other run")
    print(f"{len(a) - differing} identical, {differing} differing")
    return differing


def main(argv: Sequence[str] | None = None) -> int:
    """Write the logs, optionally compare them; return 0 when identical (or not compared)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=25, help="nominal seeds (default 25)")
    parser.add_argument("--first-seed", type=int, default=1, help="first seed (default 1)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the logs")
    parser.add_argument("--compare", type=Path, help="a folder of logs of another run")
    parser.add_argument("--no-demo", action="store_true", help="leave out the demo's logs")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.no_demo:
        demo_logs(args.out)
    seed_logs(args.out, range(args.first_seed, args.first_seed + args.seeds))
    if args.compare is None:
        return 0
    return 1 if compare(args.out, args.compare) else 0


if __name__ == "__main__":
    sys.exit(main())
