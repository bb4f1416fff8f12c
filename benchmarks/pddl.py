"""PDDL parsing and planning latency: groundsym next to its baselines, measured in one run.

For kitchen problems of 5, 20, 50 and 200 items (plus six locations and a hand) this
prints two tables:

1. parse time of a domain and problem: groundsym's lark parser (with its semantic
   checks) next to unified-planning's ``PDDLReader`` and the ``pddl`` package;
2. plan latency on the same files: Fast Downward's own command
   (``python fast-downward.py DOMAIN PROBLEM --search <lama-first>``) next to groundsym's
   planner through unified-planning (a fresh one-shot planner, as ``groundsym plan``
   uses) and through the direct backend of a planner kept for replanning (warm
   translator process, the domain kept as unified-planning read it). Every groundsym
   plan is validated by unified-planning's PlanValidator; Fast Downward's is not;
3. where the time goes: Fast Downward's translator and search as processes of their
   own (and the search time the search reports), next to the direct backend's parts:
   translation in the warm process, building unified-planning's task, validating.

Run: ``python benchmarks/pddl.py`` (``--quick`` for 5 and 20 items only).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script, too

from benchmarks.common import best_time, print_table

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains" / "kitchen.pddl"
CONTAINERS = ("fridge", "cupboard", "drawer")
SURFACES = ("table", "counter", "shelf")
CLASSES = ("cup", "plate", "knife", "milk", "cereal", "juice", "bowl", "spoon")


def kitchen_problem(items: int) -> str:
    """Return a stow-away problem: items spread over six locations, each to another one."""
    places = (*CONTAINERS, *SURFACES)
    names = [f"{CLASSES[i % len(CLASSES)]}-{i}" for i in range(items)]
    init = [f"(at {name} {places[i % 6]})" for i, name in enumerate(names)]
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
        problem_text = (folder / f"bench-{size}.pddl").read_text()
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
    from executive.planner import SATISFICING_SEARCH, driver_script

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


def plan_rows(sizes: Sequence[int], folder: Path, repeat: int) -> list[list[object]]:
    """Return the plan-latency rows (s) for each size."""
    from executive.planner import Planner
    from groundsym.pddl import load_domain, load_problem

    rows: list[list[object]] = []
    with Planner(backend="direct", timeout=300.0) as warm:
        warm.warm_up()
        for size in sizes:
            path = folder / f"bench-{size}.pddl"
            command = fast_downward_command(path, folder)

            def fd(command: list[str] = command) -> None:
                subprocess.run(command, cwd=folder, capture_output=True, check=True)

            def through_up(path: Path = path) -> int:
                domain = load_domain(DOMAIN)
                with Planner(timeout=300.0) as planner:
                    result = planner.solve(domain, load_problem(path, domain))
                return len(result.raise_for_status().steps)

            def direct(path: Path = path) -> int:
                domain = load_domain(DOMAIN)
                result = warm.solve(domain, load_problem(path, domain))
                return len(result.raise_for_status().steps)

            steps = through_up()
            direct()  # the first call of a size reads its domain into the warm planner
            fd_s = best_time(fd, repeat)
            up_s = best_time(through_up, repeat)
            direct_s = best_time(direct, repeat)
            rows.append(
                [
                    size,
                    steps,
                    fd_s,
                    up_s,
                    f"{up_s / fd_s:.2f}x",
                    direct_s,
                    f"{fd_s / direct_s:.1f}x",
                ]
            )
    return rows


def chain_rows(sizes: Sequence[int], folder: Path) -> list[list[object]]:
    """Return where the time of Fast Downward's chain goes (ms), and of the direct backend."""
    import re

    from executive.planner import (
        SATISFICING_SEARCH,
        Planner,
        _Translator,
        _up_plan,
        _validate,
        search_binary,
    )
    from groundsym.pddl import for_planner, load_domain, load_problem

    rows: list[list[object]] = []
    translator = _Translator()
    try:
        for size in sizes:
            path = folder / f"bench-{size}.pddl"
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
            texts = (task.domain_text, task.problem_text)

            def warm(texts: tuple[str, str] = texts) -> None:
                translator.translate(*texts, time.monotonic() + 300)

            warm()
            warm_s = best_time(warm)
            with Planner(backend="direct", timeout=300.0, validate=False) as planner:
                steps = planner.solve_text(*texts).steps

                def read(texts: tuple[str, str] = texts, planner: Planner = planner) -> object:
                    return planner._read(*texts)

                problem = read()
                read_s = best_time(read)
            plan = _up_plan(problem, steps)

            def validate(problem: object = problem, plan: object = plan) -> None:
                _validate(problem, plan)

            validate_s = best_time(validate)
            rows.append(
                [
                    size,
                    translate_s * 1e3,
                    search_s * 1e3,
                    inner_s * 1e3,
                    warm_s * 1e3,
                    read_s * 1e3,
                    validate_s * 1e3,
                ]
            )
    finally:
        translator.close()
    return rows


def main(argv: Sequence[str] | None = None) -> None:
    """Print the parse and plan tables."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else "")
    parser.add_argument("--quick", action="store_true", help="5 and 20 items only")
    parser.add_argument("--repeat", type=int, default=3, help="plan runs per cell (best kept)")
    args = parser.parse_args(argv)
    sizes = (5, 20) if args.quick else (5, 20, 50, 200)
    with tempfile.TemporaryDirectory(prefix="groundsym-bench-") as name:
        folder = Path(name)
        for size in sizes:
            (folder / f"bench-{size}.pddl").write_text(kitchen_problem(size))
        start = time.perf_counter()
        print("parse time of kitchen.pddl + a problem (ms, best of 3-5)")
        print_table(
            ["items", "groundsym", "PDDLReader", "pddl pkg", "PDDLReader/ours", "pddl/ours"],
            parse_rows(sizes, folder),
        )
        print()
        print(f"plan latency (s, best of {args.repeat}; lama-first; groundsym validates its plans)")
        print_table(
            [
                "items",
                "steps",
                "FD command",
                "groundsym (UP)",
                "UP/FD",
                "groundsym direct (warm)",
                "FD/direct",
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
                "UP task built",
                "UP validation",
            ],
            chain_rows(sizes, folder),
        )
        print(f"\n(total {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
