"""PDDL parsing and planning latency: groundsym next to its baselines, measured in one run.

For kitchen problems of 5, 20, 50 and 200 items (plus six locations and a hand) this
prints three tables:

1. parse time of a domain and problem: groundsym's lark parser (with its semantic
   checks) next to unified-planning's ``PDDLReader`` and the ``pddl`` package;
2. plan latency on the same files: Fast Downward's own command
   (``python fast-downward.py DOMAIN PROBLEM --search <lama-first>``) next to
   groundsym's ``plan()`` (a fresh planner per call: parse, translate, search,
   validate), the ``groundsym plan`` command as a process of its own, the
   unified-planning backend (``OneshotPlanner``), and replanning with one
   :class:`~executive.planning.Planner` kept between calls. Every round plans for a
   problem with another initial state, each way on the same file, one after another
   (so a load spike on the shared machine hits all of them alike); each cell shows the
   best and the median over the rounds, each ratio is over FD's command (best / median).
   Every groundsym plan is validated; Fast Downward's command validates nothing;
3. where the time goes: Fast Downward's translator and search as processes of their
   own (and the search time the search reports), next to the kept planner's parts:
   translation in the warm process, groundsym's plan check on the trees, and what
   unified-planning's PlanValidator would cost instead (building its task, validating).

4. start-up: each command as a process of its own, median wall time over ``--runs``
   runs (default 10), next to its baseline run in turn with it: ``groundsym --version``
   next to a bare ``python -c pass`` (target: at most 4x), ``groundsym check DOMAIN
   PROBLEM`` next to Fast Downward's translator on the same files (the kitchen domain
   with the shipped problems, and tests/data/pddl pairs the translator takes; target: at
   most 1x), ``groundsym plan`` next to Fast Downward's own command at 5 items (target:
   at most 1.2x). The first run of each is a warm-up (Python's bytecode, groundsym's
   parser cache) and is not kept; the children may write bytecode, as an installed
   Python does, whatever PYTHONDONTWRITEBYTECODE says here.

Run: ``python benchmarks/pddl.py`` (``--quick`` for 5 and 20 items only; ``--repeat N``
rounds per size; ``--startup`` for the start-up table alone).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

# Run as a script, too: the repository on the path, and not this folder, where this
# file would hide the `pddl` package it measures.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

from benchmarks.common import best_time, print_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains" / "kitchen.pddl"
CONTAINERS = ("fridge", "cupboard", "drawer")
SURFACES = ("table", "counter", "shelf")
CLASSES = ("cup", "plate", "knife", "milk", "cereal", "juice", "bowl", "spoon")


def kitchen_problem(items: int, shift: int = 0) -> str:
    """Return a stow-away problem: items spread over six locations, each to another one.

    shift moves every item's initial place along (0, 2, 3, 4 or 5: a place other than
    its goal's), which gives the replanning rounds their changed initial states.
    """
    if shift % 6 == 1:
        raise ValueError("shift 1 would start every item at its goal")
    places = (*CONTAINERS, *SURFACES)
    names = [f"{CLASSES[i % len(CLASSES)]}-{i}" for i in range(items)]
    init = [f"(at {name} {places[(i + shift) % 6]})" for i, name in enumerate(names)]
    goal = [f"(at {name} {places[(i + 1) % 6]})" for i, name in enumerate(names)]
    goal += [f"(not (open {c}))" for c in CONTAINERS]
    lines = [
        f"(define (problem bench-{items})",
        "  (:domain kitchen)",
        "  (:objects",
        "    " + " ".join(names) + " - item",
        "    " + " ".join(CONTAINERS) + " - container",
        "    " + " ".join(SURFACES) + " - surface",
        "    hand - hand)",
        "  (:init",
        *(f"    {fact}" for fact in init),
        "    (handempty hand)",
        *(f"    (accessible {s})" for s in SURFACES),
        "  )",
        "  (:goal (and",
        *(f"    {g}" for g in goal),
        "  )))",
    ]
    return "\n".join(lines) + "\n"


#: The initial-state shifts of the rounds, in turn.
SHIFTS = (0, 2, 3, 4, 5)


def parse_rows(sizes: Sequence[int], folder: Path) -> list[list[object]]:
    """Return the parse-time rows (ms) for each size."""
    import pddl.parser.domain
    import pddl.parser.problem
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    from groundsym.pddl import parse_domain, parse_problem

    get_environment().credits_stream = None
    domain_text = DOMAIN.read_text()
    domain_parser = pddl.parser.domain.DomainParser()
    problem_parser = pddl.parser.problem.ProblemParser()
    # unified-planning refuses an action and a predicate of the same name: give it the
    # domain with the clash renamed (what groundsym's for_planner hands it)
    up_domain = domain_text.replace("(:action open", "(:action open-container")
    rows: list[list[object]] = []
    for size in sizes:
        problem_text = (folder / f"bench-{size}-0.pddl").read_text()
        up_problem = problem_text.replace("hand - hand", "hand-1 - hand").replace(
            "(handempty hand)", "(handempty hand-1)"
        )

        def ours(problem_text: str = problem_text) -> None:
            parse_problem(problem_text, domain=parse_domain(domain_text))

        def theirs(up_problem: str = up_problem) -> None:
            PDDLReader().parse_problem_string(up_domain, up_problem)

        def package(problem_text: str = problem_text) -> None:
            domain_parser(domain_text)
            problem_parser(problem_text)

        ours_s = best_time(ours, repeat=5)
        up_s = best_time(theirs, repeat=3)
        package_s = best_time(package, repeat=3)
        rows.append(
            [
                size,
                ours_s * 1e3,
                up_s * 1e3,
                package_s * 1e3,
                f"{up_s / ours_s:.1f}x",
                f"{package_s / ours_s:.1f}x",
            ]
        )
    return rows


def fast_downward_command(problem: Path, folder: Path) -> list[str]:
    """Return Fast Downward's own command for the kitchen domain and problem."""
    from executive.planning import SATISFICING_SEARCH, driver_script

    return [
        sys.executable,
        str(driver_script()),
        "--plan-file",
        str(folder / "fd.plan"),
        str(DOMAIN),
        str(problem),
        "--search",
        SATISFICING_SEARCH,
    ]


def _spread(times: Sequence[float]) -> str:
    return f"{min(times):.3f} / {statistics.median(times):.3f}"


def _ratio(ours: Sequence[float], theirs: Sequence[float]) -> str:
    best = min(ours) / min(theirs)
    median = statistics.median(ours) / statistics.median(theirs)
    return f"{best:.2f} / {median:.2f}x"


def plan_rows(sizes: Sequence[int], folder: Path, repeat: int) -> list[list[object]]:
    """Return the plan-latency rows (s: best / median of the rounds) for each size."""
    from executive.planning import Planner, plan
    from groundsym.pddl import load_domain, load_problem

    groundsym = [sys.executable, "-c", "import sys; from executive.cli import main; "]
    groundsym[-1] += "sys.exit(main(sys.argv[1:]))"
    rows: list[list[object]] = []
    kept_domain = load_domain(DOMAIN)  # the executive holds its domain between replans
    with Planner(timeout=300.0) as kept:
        kept.warm_up()
        for size in sizes:
            times: dict[str, list[float]] = {k: [] for k in ("fd", "ours", "cli", "up", "kept")}
            steps: set[int] = set()
            for round_ in range(repeat + 1):  # round 0 warms every way up and is not kept
                shift = SHIFTS[round_ % len(SHIFTS)]
                path = folder / f"bench-{size}-{shift}.pddl"
                path.write_text(kitchen_problem(size, shift))
                command = fast_downward_command(path, folder)
                cli = [*groundsym, "plan", str(DOMAIN), str(path), "--backend", "direct"]

                def fd(command: list[str] = command) -> None:
                    subprocess.run(command, cwd=folder, capture_output=True, check=True)

                def ours(path: Path = path, steps: set[int] = steps) -> None:
                    domain = load_domain(DOMAIN)
                    result = plan(domain, load_problem(path, domain), timeout=300.0)
                    steps.add(len(result.raise_for_status().steps))

                def process(command: list[str] = cli) -> None:
                    subprocess.run(command, cwd=ROOT, capture_output=True, check=True)

                def through_up(path: Path = path) -> None:
                    domain = load_domain(DOMAIN)
                    with Planner(timeout=300.0, backend="unified-planning") as planner:
                        planner.solve(domain, load_problem(path, domain)).raise_for_status()

                def replan(path: Path = path) -> None:
                    problem = load_problem(path, kept_domain)
                    kept.solve(kept_domain, problem).raise_for_status()

                for name, run in (
                    ("fd", fd),
                    ("ours", ours),
                    ("cli", process),
                    ("up", through_up),
                    ("kept", replan),
                ):
                    start = time.perf_counter()
                    run()
                    if round_:
                        times[name].append(time.perf_counter() - start)
            fd_s = times["fd"]
            rows.append(
                [
                    size,
                    "/".join(str(n) for n in sorted(steps)),
                    _spread(fd_s),
                    _spread(times["ours"]),
                    _ratio(times["ours"], fd_s),
                    _spread(times["cli"]),
                    _ratio(times["cli"], fd_s),
                    _spread(times["up"]),
                    _ratio(times["up"], fd_s),
                    _spread(times["kept"]),
                    _ratio(times["kept"], fd_s),
                ]
            )
    return rows


def chain_rows(sizes: Sequence[int], folder: Path) -> list[list[object]]:
    """Return where the time of Fast Downward's chain goes (ms), and of the kept planner."""
    import re

    from executive.planning import SATISFICING_SEARCH, Planner, search_binary
    from executive.planning.fast_downward import Translator
    from executive.planning.unified import to_up_plan, validate_plan
    from groundsym.pddl import Problem, for_planner, load_domain, load_problem
    from groundsym.pddl.plan import PlanStep
    from groundsym.pddl.semantics import Semantics

    rows: list[list[object]] = []
    translator = Translator()
    try:
        for size in sizes:
            path = folder / f"bench-{size}-0.pddl"
            sas = folder / f"bench-{size}.sas"
            translate = [sys.executable, "-m", "fast_downward.translate", str(DOMAIN), str(path)]
            translate += ["--sas-file", str(sas)]
            search = [str(search_binary()), "--search", SATISFICING_SEARCH]
            search += ["--internal-plan-file", str(folder / "chain.plan")]

            def run_translate(command: list[str] = translate) -> None:
                subprocess.run(command, cwd=folder, capture_output=True, check=True)

            def run_search(command: list[str] = search, sas: Path = sas) -> str:
                with sas.open("rb") as stream:
                    done = subprocess.run(command, stdin=stream, capture_output=True, check=True)
                return done.stdout.decode()

            translate_s = best_time(run_translate)
            search_s = best_time(run_search)
            found = re.search(r"Search time: ([0-9.]+)s", run_search())
            inner_s = float(found.group(1)) if found else float("nan")

            domain = load_domain(DOMAIN)
            task = for_planner(domain, load_problem(path, domain))
            assert task.domain is not None and task.problem is not None
            texts = (task.domain_text, task.problem_text)

            def warm(texts: tuple[str, str] = texts) -> None:
                translator.translate(*texts, time.monotonic() + 300)

            warm()
            warm_s = best_time(warm)
            with Planner(timeout=300.0, validate=False) as planner:
                steps = planner.solve_text(*texts).steps

                def read(texts: tuple[str, str] = texts, planner: Planner = planner) -> object:
                    return planner._read(*texts)

                problem = read()
                read_s = best_time(read)

            checker = Semantics(task.domain)

            def ours(
                steps: tuple[PlanStep, ...] = steps,
                checker: Semantics = checker,
                problem: Problem = task.problem,
            ) -> None:
                assert checker.validate(problem, steps) is None

            plan = to_up_plan(problem, steps)

            def theirs(problem: object = problem, plan: object = plan) -> None:
                assert validate_plan(problem, plan) is None

            rows.append(
                [
                    size,
                    translate_s * 1e3,
                    search_s * 1e3,
                    inner_s * 1e3,
                    warm_s * 1e3,
                    best_time(ours) * 1e3,
                    read_s * 1e3,
                    best_time(theirs) * 1e3,
                ]
            )
    finally:
        translator.close()
    return rows


#: Pairs of tests/data/pddl that both groundsym and Fast Downward's translator take.
STARTUP_PAIRS = ("adl", "costs", "derived", "recursive", "untyped")


def groundsym_command() -> list[str]:
    """Return the installed ``groundsym`` command, or the same entry point through -c."""
    script = Path(sys.executable).with_name("groundsym")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from executive.cli import main; sys.exit(main())"]


def _children_cpu() -> float:
    """Return the CPU time (s, user + system) of every finished child process so far."""
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def _median_pair(
    ours: list[str], baseline: list[str], runs: int, cwd: Path, env: dict[str, str]
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Return ((wall, CPU) of ours, (wall, CPU) of baseline): medians (s) of runs in turn.

    The commands run one after the other, after one warm-up each; CPU counts the command's
    processes and theirs (the translator, the search), which a loaded machine inflates
    less than the wall time.
    """
    walls: tuple[list[float], list[float]] = ([], [])
    cpus: tuple[list[float], list[float]] = ([], [])
    for round_ in range(runs + 1):
        for wall, cpu, command in zip(walls, cpus, (ours, baseline), strict=True):
            start, start_cpu = time.perf_counter(), _children_cpu()
            done = subprocess.run(command, cwd=cwd, env=env, capture_output=True)
            elapsed, used = time.perf_counter() - start, _children_cpu() - start_cpu
            if done.returncode != 0:
                raise SystemExit(
                    f"{' '.join(command)} failed ({done.returncode}): {done.stderr.decode()}"
                )
            if round_:
                wall.append(elapsed)
                cpu.append(used)
    median = statistics.median
    return (median(walls[0]), median(cpus[0])), (median(walls[1]), median(cpus[1]))


def startup_rows(folder: Path, runs: int) -> list[list[object]]:
    """Return the start-up rows: command, medians, ratio, target, verdict, CPU and its ratio."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    groundsym = groundsym_command()
    sas = str(folder / "startup.sas")
    translate = [sys.executable, "-m", "fast_downward.translate"]
    data = ROOT / "tests" / "data" / "pddl"
    shipped = ("set-table-1.pddl", "stow-away-1.pddl")
    pairs = [(DOMAIN, ROOT / "problems" / name) for name in shipped]
    pairs += [(data / f"{n}-domain.pddl", data / f"{n}-problem.pddl") for n in STARTUP_PAIRS]
    problem = folder / "startup-5.pddl"
    problem.write_text(kitchen_problem(5))
    cases: list[tuple[str, list[str], str, list[str], float]] = [
        (
            "groundsym --version",
            [*groundsym, "--version"],
            "python -c pass",
            [sys.executable, "-c", "pass"],
            4.0,
        )
    ]
    for domain, prob in pairs:
        shown = f"{domain.relative_to(ROOT)} {prob.name}"
        cases.append(
            (
                f"groundsym check {shown}",
                [*groundsym, "check", str(domain), str(prob)],
                "FD translator",
                [*translate, str(domain), str(prob), "--sas-file", sas],
                1.0,
            )
        )
    cases.append(
        (
            "groundsym plan kitchen.pddl (5 items)",
            [*groundsym, "plan", str(DOMAIN), str(problem), "-o", str(folder / "startup.plan")],
            "FD command",
            fast_downward_command(problem, folder),
            1.2,
        )
    )
    rows: list[list[object]] = []
    for name, ours, base_name, baseline, target in cases:
        (ours_s, ours_cpu), (base_s, base_cpu) = _median_pair(ours, baseline, runs, folder, env)
        ratio = ours_s / base_s
        verdict = "met" if ratio <= target else "missed"
        rows.append(
            [
                name,
                ours_s,
                base_name,
                base_s,
                f"{ratio:.2f}x",
                f"<= {target:g}x",
                verdict,
                f"{ours_cpu:.3f} / {base_cpu:.3f}",
                f"{ours_cpu / base_cpu:.2f}x",
            ]
        )
    return rows


def _print_startup(folder: Path, runs: int) -> None:
    print(
        f"start-up (s, median of {runs} runs each, run in turn with the baseline; "
        "the target is on the wall time)"
    )
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print_table(
        [
            "command",
            "median",
            "baseline",
            "baseline median",
            "ratio",
            "target",
            "",
            "CPU ours / baseline",
            "CPU ratio",
        ],
        startup_rows(folder, runs),
    )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def main(argv: Sequence[str] | None = None) -> None:
    """Print the parse and plan tables."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else "")
    parser.add_argument("--quick", action="store_true", help="5 and 20 items only")
    parser.add_argument(
        "--repeat", type=int, default=3, help="rounds per size (best and median shown)"
    )
    parser.add_argument(
        "--startup", action="store_true", help="the start-up table alone (commands as processes)"
    )
    parser.add_argument(
        "--runs", type=int, default=10, help="runs of each start-up command (median shown)"
    )
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error(f"--runs must be at least 1, got {args.runs}")
    sizes = (5, 20) if args.quick else (5, 20, 50, 200)
    with tempfile.TemporaryDirectory(prefix="groundsym-bench-") as name:
        folder = Path(name)
        if args.startup:
            _print_startup(folder, args.runs)
            return
        for size in sizes:
            (folder / f"bench-{size}-0.pddl").write_text(kitchen_problem(size))
        start = time.perf_counter()
        print("parse time of kitchen.pddl + a problem (ms, best of 3-5)")
        print_table(
            ["items", "groundsym", "PDDLReader", "pddl pkg", "PDDLReader/ours", "pddl/ours"],
            parse_rows(sizes, folder),
        )
        print()
        print(
            f"plan latency (s, best / median of {args.repeat} rounds; lama-first; "
            "groundsym validates its plans)"
        )
        print_table(
            [
                "items",
                "steps",
                "FD command",
                "groundsym plan()",
                "/FD",
                "groundsym plan (process)",
                "/FD",
                "UP backend",
                "/FD",
                "replan (kept Planner)",
                "/FD",
            ],
            plan_rows(sizes, folder, args.repeat),
        )
        print()
        print("where the time goes (ms, best of 3)")
        print_table(
            [
                "items",
                "FD translate process",
                "FD search process",
                "of which search",
                "warm translate",
                "groundsym check",
                "UP task built",
                "UP PlanValidator",
            ],
            chain_rows(sizes, folder),
        )
        print()
        _print_startup(folder, args.runs)
        print(f"\n(total {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
