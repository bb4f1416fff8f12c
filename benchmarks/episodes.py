"""Success of the central executive in the PyBullet kitchen, judged by the ground truth.

Prepares the robot once: demonstrations in the nominal kitchen (seed 0), grounding with
the scripted teacher, the extended domain. Then, for every seed, a fresh kitchen laid
out from that seed (objects at other spots of their places), optionally with faults,
runs set-table and then stow-away with the prepared memory and symbols. An episode
succeeds when the simulator's ground truth has every goal object inside the true volume
of its goal place (and the containers closed, for stow-away) — never by the executive's
own belief. A symbol's place is the one whose volume holds its region mean; when the
region spans two places (the counter's, which also took in the knife's drawer below it,
has its mean inside the drawer), the one holding most of the region's weight
(executive.episode.symbol_place). Printed per task and condition: success rate with its
Wilson 95 % interval, mean replans, mean wall time per episode, and the episodes where
the executive believed it had succeeded while the truth disagreed (a defect; should be 0).

Fault rates (per sim/faults.py), documented here as the benchmark's conditions::

    slip=0.2        a grasp slips with probability 0.2 per transport
    displace=0.05   a person moves an object with probability 0.05 per action
    door=0.05       a door closes behind the robot with probability 0.05 per action
    clutter=3       three extra objects on the table
    missing=0.2     each object is elsewhere than believed with probability 0.2
    miss=0.1        each visible object goes undetected in a view with probability 0.1

    python benchmarks/episodes.py                      # 200 nominal seeds, 50 per fault
    python benchmarks/episodes.py --seeds 10 --fault-seeds 5   # a quick check
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script, too

from benchmarks.common import print_table

if TYPE_CHECKING:
    from executive.cli.judge import TaskResult
    from executive.planning import Planner
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory
    from groundsym.pddl import Domain
    from groundsym.symbols import SymbolTable
    from sim.kitchen import Kitchen

FAULTS = {
    "slip": "slip=0.2",
    "displace": "displace=0.05",
    "door": "door=0.05",
    "clutter": "clutter=3",
    "missing": "missing=0.2",
    "miss": "miss=0.1",
}
TASKS = ("set-table", "stow-away")
#: The set-table items (cup, plate, knife, milk, cereal by default; the knife and the
#: cereal live behind a drawer and a door that the demonstrations may not have grounded).
ITEMS = ("cup", "plate", "milk")


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Return the Wilson score interval (low, high) of a success rate (95 % for z = 1.96)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True, slots=True)
class Prepared:
    """The robot after its demonstrations: memory, symbols, domain, knowledge base."""

    memory: SpatialMemory
    symbols: SymbolTable
    domain: Domain
    kb: KnowledgeBase
    questions: int


def prepare(seed: int = 0, episodes: int = 6) -> Prepared:
    """Return the robot prepared by demonstrations and grounding in the nominal kitchen."""
    from executive.cli.demo import DEMO_LOCATIONS
    from executive.task import shipped_domain
    from groundsym.grounding import ground
    from groundsym.grounding.teacher import OracleTeacher, confirm
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory
    from groundsym.pddl import extend_domain, load_domain
    from sim.kitchen import Kitchen
    from sim.operator import explore

    kb = KnowledgeBase.default()
    with Kitchen(seed=seed) as kitchen:
        observations = explore(kitchen, episodes, np.random.default_rng([seed, 11]))
        places = dict(kitchen.truth.places)
    memory = SpatialMemory()
    memory.add_many(observations)
    oracle = OracleTeacher(places)
    table = confirm(ground(memory, kb, DEMO_LOCATIONS), oracle, everything=True)
    domain = extend_domain(load_domain(shipped_domain()), table.symbols)
    return Prepared(memory, table, domain, kb, oracle.questions)


@dataclass(frozen=True, slots=True)
class Outcome:
    """One episode: task, condition, seed, truth's verdict, belief, replans, wall time (s)."""

    task: str
    condition: str
    seed: int
    success: bool
    believed: bool
    replans: int
    wall: float
    failure: str


def run_prepared(
    prepared: Prepared,
    kitchen: Kitchen,
    memory: SpatialMemory,
    task: str,
    seed: int,
    planner: Planner,
) -> TaskResult:
    """Return the result of one task run by the prepared robot in a kitchen laid out afresh."""
    from executive.cli.judge import judged_task
    from executive.execution.settings import ExecutiveSettings

    return judged_task(
        kitchen,
        prepared.domain,
        prepared.symbols,
        task,
        spatial=memory,
        learn=memory.add_many,
        kb=prepared.kb,
        seed=seed,
        planner=planner,
        items=ITEMS if task == "set-table" else None,
        # Each seed lays the kitchen out afresh: the robot looks around first.
        settings=ExecutiveSettings(survey=True),
    )


def run_seed(prepared: Prepared, seed: int, condition: str, planner: Planner) -> list[Outcome]:
    """Return the outcomes of set-table then stow-away in the kitchen of one seed."""
    from sim.faults import FaultSettings
    from sim.kitchen import Kitchen

    faults = FaultSettings.parse(FAULTS[condition]) if condition in FAULTS else None
    memory = prepared.memory.copy()
    out = []
    try:
        kitchen = Kitchen(seed=seed, faults=faults)
    except Exception as exc:  # a layout the scene cannot hold counts as a failure
        return [Outcome(t, condition, seed, False, False, 0, 0.0, f"kitchen: {exc}") for t in TASKS]
    with kitchen:
        for task in TASKS:
            started = time.monotonic()
            try:
                result = run_prepared(prepared, kitchen, memory, task, seed, planner)
            except Exception as exc:  # an error is a failed episode, reported
                out.append(
                    Outcome(
                        task,
                        condition,
                        seed,
                        False,
                        False,
                        0,
                        time.monotonic() - started,
                        f"{type(exc).__name__}: {exc}",
                    )
                )
                continue
            out.append(
                Outcome(
                    task,
                    condition,
                    seed,
                    result.success,
                    result.report.success,
                    result.report.replans,
                    time.monotonic() - started,
                    "; ".join(result.verdict.failures) + " | " + result.report.message,
                )
            )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print its table; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--seeds",
        type=int,
        default=200,
        help="nominal seeds (default 200; 0 runs no nominal episode)",
    )
    parser.add_argument("--fault-seeds", type=int, default=50, help="seeds per fault (default 50)")
    parser.add_argument(
        "--faults",
        default=",".join(FAULTS),
        help=f"fault conditions to run, of {', '.join(FAULTS)} (default: all; '' for none)",
    )
    parser.add_argument("--first-seed", type=int, default=1, help="first seed (default 1)")
    parser.add_argument("--verbose", action="store_true", help="print every failed episode")
    args = parser.parse_args(argv)

    from executive.planning import Planner

    started = time.monotonic()
    prepared = prepare()
    print(
        f"prepared in {time.monotonic() - started:.1f} s: {len(prepared.symbols.symbols)} symbols "
        f"({', '.join(prepared.symbols.names())}), {prepared.questions} teacher answers",
        flush=True,
    )
    conditions = [("nominal", args.seeds)] if args.seeds > 0 else []
    conditions += [(c, args.fault_seeds) for c in args.faults.split(",") if c]
    for condition, _ in conditions:
        if condition != "nominal" and condition not in FAULTS:
            parser.error(f"unknown fault {condition!r} (known: {', '.join(FAULTS)})")
    outcomes: list[Outcome] = []
    with Planner(backend="direct") as planner:
        for condition, count in conditions:
            t0 = time.monotonic()
            for n, seed in enumerate(range(args.first_seed, args.first_seed + count), 1):
                outcomes.extend(run_seed(prepared, seed, condition, planner))
                if n % 25 == 0 and n < count:
                    ok = sum(o.success for o in outcomes if o.condition == condition)
                    print(
                        f"    {condition}: {n}/{count} seeds, {ok}/{2 * n} episodes succeeded "
                        f"({time.monotonic() - t0:.0f} s)",
                        flush=True,
                    )
            done = [o for o in outcomes if o.condition == condition]
            counts = ", ".join(
                f"{task} {sum(o.success for o in done if o.task == task)}/"
                f"{sum(1 for o in done if o.task == task)}"
                for task in TASKS
            )
            print(
                f"  {condition}: {count} seeds in {time.monotonic() - t0:.0f} s: {counts}",
                flush=True,
            )
    rows = []
    for condition, _ in conditions:
        spec = FAULTS.get(condition, "-")
        for task in TASKS:
            done = [o for o in outcomes if o.condition == condition and o.task == task]
            n = len(done)
            k = sum(o.success for o in done)
            low, high = wilson(k, n)
            false_success = sum(o.believed and not o.success for o in done)
            target = 0.95 if condition == "nominal" else 0.90
            meets = (low if condition == "nominal" else k / max(n, 1)) >= target
            rows.append(
                (
                    task,
                    condition,
                    spec,
                    n,
                    f"{k / max(n, 1):.1%}",
                    f"[{low:.1%}, {high:.1%}]",
                    f"{'≥' if meets else '<'} {target:.0%}",
                    sum(o.replans for o in done) / max(n, 1),
                    sum(o.wall for o in done) / max(n, 1),
                    false_success,
                )
            )
    print()
    print_table(
        (
            "task",
            "condition",
            "faults",
            "episodes",
            "success",
            "Wilson 95%",
            "target",
            "replans",
            "wall s/episode",
            "false success",
        ),
        rows,
    )
    if args.verbose:
        for o in outcomes:
            if not o.success:
                print(f"{o.task} {o.condition} seed {o.seed}: {o.failure}")
    print(f"\ntotal {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
