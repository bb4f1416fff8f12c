"""Success of the central executive in the PyBullet kitchen, judged by the household.

Prepares ``--robots`` robots, each from its own demonstrations in the shipped kitchen
(demonstration seeds 0, 1, ...), grounded with the scripted teacher. Then each robot
runs its own ``--seeds`` layout seeds: a fresh kitchen laid out from the seed (objects at
other spots of their places), optionally with faults, in which it runs set-table and
then stow-away with its prepared memory and symbols.

Then ``--kitchens`` generated kitchens (``groundsym sim generate --seed K``, K = 1, 2,
...), each with a robot of its own (demonstrations with seed K there, grounded with the
scripted teacher), run ``--kitchen-seeds`` layout seeds each, without faults.

The household judges every episode from the simulator's ground truth, against goals it
fixes when the task starts, whatever the executive chose (executive.evaluation):
set-table wants one object of each of cup, plate, knife, milk and cereal in the true
table; stow-away every object truly in the table at its start at one of its household
homes (the scene's [homes] but the table: where the household itself puts the class
away) and every door and drawer closed. An episode is a ``success``, ``placed
elsewhere`` (an object the executive re-homed because its home had no room rests in
another place: not a success) or a ``failure``. A *false success* is an episode the
executive reported as reaching its goal while the household calls it a failure (a
defect; should be 0).

Targets: a Wilson lower bound of 95 % nominally, a success rate of 90 % under each fault
and in the generated kitchens. Printed per task and condition: episodes, success with
its pooled Wilson 95 % interval, how many of the successes have an object at a lighter
home than its class's heaviest (a coffee in the cupboard, not on the shelf: a stricter
judge's failures), placed elsewhere, failures, the spread of the success rate over the
robots (lowest, highest), mean replans and wall time, false successes; and per robot its symbols and
teacher answers. Episodes run serially, on local Dask workers (``--workers N``) or on a
running Dask scheduler (``--scheduler tcp://HOST:PORT``); each episode is one Dask task,
and the results are the same as a serial run of the same seeds.

Fault rates (per sim/faults.py), documented here as the benchmark's conditions::

    slip=0.2        a grasp slips with probability 0.2 per transport
    displace=0.05   a person moves an object with probability 0.05 per action
    door=0.05       a door closes behind the robot with probability 0.05 per action
    clutter=3       three extra objects on the table
    missing=0.2     each object is elsewhere than believed with probability 0.2
    miss=0.1        each visible object goes undetected in a view with probability 0.1

    python benchmarks/episodes.py      # 5 robots x 40 seeds, x 10 per fault; 30 kitchens x 3
    python benchmarks/episodes.py --robots 1 --seeds 5 --faults '' --kitchens 0  # quick
    python benchmarks/episodes.py --workers 2       # the same, on two Dask workers
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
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
    from sim.scene import Scene

FAULTS = {
    "slip": "slip=0.2",
    "displace": "displace=0.05",
    "door": "door=0.05",
    "clutter": "clutter=3",
    "missing": "missing=0.2",
    "miss": "miss=0.1",
}
TASKS = ("set-table", "stow-away")
#: The condition of the generated kitchens (nominal, no faults).
GENERATED = "generated"
#: The set-table items: None asks for the task's default, cup, plate, knife, milk, cereal.
ITEMS: tuple[str, ...] | None = None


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
    seed: int = 0
    kitchen: int | None = None


def prepare(seed: int = 0, episodes: int = 6, kitchen: int | None = None) -> Prepared:
    """Return the robot prepared by demonstrations (seed) and grounding in a kitchen.

    ``kitchen`` is the seed of a generated kitchen (default: the shipped kitchen).
    """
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
    with Kitchen(scene_of(kitchen), seed=seed) as world:
        observations = explore(world, episodes, np.random.default_rng([seed, 11]))
        places = dict(world.truth.places)
    memory = SpatialMemory()
    memory.add_many(observations)
    oracle = OracleTeacher(places)
    locations = [name for name in DEMO_LOCATIONS if name in places]
    table = confirm(ground(memory, kb, locations), oracle, everything=True)
    domain = extend_domain(load_domain(shipped_domain()), table.symbols)
    return Prepared(memory, table, domain, kb, oracle.questions, seed, kitchen)


@dataclass(frozen=True, slots=True)
class Outcome:
    """One episode: task, condition, robot, layout seed, the household's outcome and cause.

    ``believed`` is whether the executive reported reaching its goal; ``other_home`` the
    stowed objects at home at a lighter home of their class (the household's verdict).
    """

    task: str
    condition: str
    robot: int
    seed: int
    outcome: str
    believed: bool
    replans: int
    wall: float
    cause: str
    other_home: tuple[str, ...] = ()

    @property
    def success(self) -> bool:
        """Return True when the household calls the episode a success."""
        return self.outcome == "success"

    @property
    def false_success(self) -> bool:
        """Return True when the executive reported success and the household a failure."""
        return self.believed and self.outcome == "failure"


@dataclass(frozen=True, slots=True)
class Job:
    """One layout seed for one robot under one condition (one Dask task)."""

    robot: int
    condition: str
    seed: int
    kitchen: int | None = None


@dataclass(frozen=True, slots=True)
class Robot:
    """What a prepared robot learned: its symbols, teacher answers, grounding check."""

    robot: int
    symbols: tuple[str, ...]
    questions: int
    misgrounded: dict[str, str | None]
    seconds: float
    kitchen: int | None = None


_PREPARED: dict[tuple[int, int | None], Prepared] = {}
_SCENES: dict[int, Scene] = {}
_PLANNERS: list[Planner] = []


def scene_of(kitchen: int | None) -> Scene | None:
    """Return the generated kitchen of a seed (made once per process), None: the shipped one."""
    if kitchen is None:
        return None
    if kitchen not in _SCENES:
        from sim.generate import generate_scene
        from sim.scene import parse_scene

        _SCENES[kitchen] = parse_scene(generate_scene(kitchen), f"generated kitchen {kitchen}")
    return _SCENES[kitchen]


def prepared_robot(seed: int, kitchen: int | None = None) -> Prepared:
    """Return the robot of a demonstration seed in a kitchen, prepared once per process."""
    key = (seed, kitchen)
    if key not in _PREPARED:
        _PREPARED[key] = prepare(seed, kitchen=kitchen)
    return _PREPARED[key]


def _planner() -> Planner:
    """Return this process's planner (started once, closed when the process exits)."""
    if not _PLANNERS:
        import atexit

        from executive.planning import Planner

        _PLANNERS.append(Planner(backend="direct"))
        atexit.register(_PLANNERS[0].close)
    return _PLANNERS[0]


def describe_robot(seed: int, kitchen: int | None = None) -> Robot:
    """Return what the robot of a seed learned, with the grounding check by the truth."""
    from executive.evaluation import grounding_check
    from sim.kitchen import Kitchen

    started = time.monotonic()
    prepared = prepared_robot(seed, kitchen)
    with Kitchen(scene_of(kitchen), seed=0) as world:
        misgrounded = grounding_check(world.truth, prepared.symbols)
    return Robot(
        seed,
        tuple(prepared.symbols.names()),
        prepared.questions,
        misgrounded,
        time.monotonic() - started,
        kitchen,
    )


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
    robot = prepared.seed
    out = []
    try:
        kitchen = Kitchen(scene_of(prepared.kitchen), seed=seed, faults=faults)
    except Exception as exc:  # a layout the scene cannot hold counts as a failure
        return [
            Outcome(t, condition, robot, seed, "failure", False, 0, 0.0, f"kitchen: {exc}")
            for t in TASKS
        ]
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
                        robot,
                        seed,
                        "failure",
                        False,
                        0,
                        time.monotonic() - started,
                        f"{type(exc).__name__}: {exc}",
                    )
                )
                continue
            cause = result.cause
            if not result.success and result.report.message:
                cause += " | " + result.report.message
            out.append(
                Outcome(
                    task,
                    condition,
                    robot,
                    seed,
                    result.outcome,
                    result.report.success,
                    result.report.replans,
                    time.monotonic() - started,
                    cause,
                    () if result.household is None else result.household.other_home,
                )
            )
    return out


def run_job(job: Job) -> list[Outcome]:
    """Return the outcomes of one job, with this process's prepared robot and planner."""
    return run_seed(prepared_robot(job.robot, job.kitchen), job.seed, job.condition, _planner())


def run_jobs(
    jobs: Sequence[Job],
    robots: Sequence[tuple[int, int | None]],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, list[Outcome]], None] | None = None,
) -> tuple[list[Robot], list[Outcome]]:
    """Return the robots' descriptions and the jobs' outcomes, in the order given.

    Serially in this process, or as Dask tasks (one per robot, then one per job) on
    ``workers`` local worker processes or the cluster of ``scheduler``.
    """
    if workers is None and scheduler is None:
        described = [describe_robot(seed, kitchen) for seed, kitchen in robots]
        outcomes: list[Outcome] = []
        for n, job in enumerate(jobs, 1):
            outcomes.extend(run_job(job))
            if progress is not None:
                progress(n, outcomes)
        return described, outcomes
    from dask.distributed import as_completed

    # The tasks name this module's functions by their import path. Run as a script, they
    # would be functions of __main__, pickled by value with a fresh copy of this module's
    # caches for every task: each job would prepare its robot and start a planner again.
    from benchmarks import episodes as module
    from groundsym.corpus.distributed import connect, local_cluster

    context = connect(scheduler) if scheduler is not None else local_cluster(workers or 1)
    with context as client:
        robot_futures = [
            client.submit(module.describe_robot, seed, kitchen, pure=False)
            for seed, kitchen in robots
        ]
        described = client.gather(robot_futures)
        print(f"    {len(described)} robot(s) prepared", flush=True)
        futures = [client.submit(module.run_job, job, pure=False) for job in jobs]
        done: list[Outcome] = []
        for n, future in enumerate(as_completed(futures), 1):
            done.extend(future.result())
            if progress is not None:
                progress(n, done)
        results = client.gather(futures)
    return described, [o for outcome in results for o in outcome]


def table_rows(conditions: Sequence[str], outcomes: Sequence[Outcome]) -> list[tuple[object, ...]]:
    """Return one row per condition and task: rates, the robots' spread, false successes."""
    rows: list[tuple[object, ...]] = []
    for condition in conditions:
        spec = FAULTS.get(condition, "-" if condition != GENERATED else "own kitchens")
        for task in TASKS:
            done = [o for o in outcomes if o.condition == condition and o.task == task]
            n = len(done)
            if not n:
                continue
            k = sum(o.success for o in done)
            low, high = wilson(k, n)
            elsewhere = sum(o.outcome == "placed elsewhere" for o in done)
            other_home = sum(o.success and bool(o.other_home) for o in done)
            rates = []
            for robot in sorted({o.robot for o in done}):
                own = [o for o in done if o.robot == robot]
                rates.append(sum(o.success for o in own) / len(own))
            target = 0.95 if condition == "nominal" else 0.90  # faults and generated kitchens
            meets = (low if condition == "nominal" else k / n) >= target
            rows.append(
                (
                    task,
                    condition,
                    spec,
                    n,
                    f"{k / n:.1%}",
                    f"[{low:.1%}, {high:.1%}]",
                    other_home,
                    elsewhere,
                    n - k - elsewhere,
                    f"{min(rates):.0%}–{max(rates):.0%} ({len(rates)})",
                    f"{'≥' if meets else '<'} {target:.0%}",
                    sum(o.replans for o in done) / n,
                    sum(o.wall for o in done) / n,
                    sum(o.false_success for o in done),
                )
            )
    return rows


HEADERS = (
    "task",
    "condition",
    "faults",
    "episodes",
    "success",
    "Wilson 95%",
    "of which at another home",
    "placed elsewhere",
    "failure",
    "robots' spread",
    "target",
    "replans",
    "wall s/episode",
    "false success",
)


def _line(o: Outcome) -> str:
    """Return one episode as a line: task, condition, robot, seed, outcome and cause."""
    text = f"{o.task} {o.condition} robot {o.robot} seed {o.seed}: {o.outcome}"
    if o.cause:
        return f"{text}: {o.cause}"
    if o.other_home:
        return f"{text} ({o.wall:.0f} s; at another home: {'; '.join(o.other_home)})"
    return f"{text} ({o.wall:.0f} s)"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print its tables; return 0."""
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--robots", type=int, default=5, help="robots, demonstration seeds 0.. (default 5)"
    )
    parser.add_argument(
        "--seeds",
        type=int,
        default=40,
        help="nominal layout seeds per robot (default 40; 0 runs no nominal episode)",
    )
    parser.add_argument(
        "--fault-seeds", type=int, default=10, help="layout seeds per robot and fault (default 10)"
    )
    parser.add_argument(
        "--faults",
        default=",".join(FAULTS),
        help=f"fault conditions to run, of {', '.join(FAULTS)} (default: all; '' for none)",
    )
    parser.add_argument(
        "--kitchens",
        type=int,
        default=30,
        help="generated kitchens, seeds 1.. (sim/generate.py), each with a robot of its own "
        "(default 30; 0 for none)",
    )
    parser.add_argument(
        "--kitchen-seeds",
        type=int,
        default=3,
        help="layout seeds per generated kitchen (default 3)",
    )
    parser.add_argument("--first-seed", type=int, default=1, help="first layout seed (default 1)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="run the episodes on N local Dask workers")
    where.add_argument("--scheduler", metavar="ADDRESS", help="run them on this Dask scheduler")
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="print every episode as it ends, and at the end those not a success or a success "
        "at another home",
    )
    args = parser.parse_args(argv)
    if args.robots < 1 or min(args.seeds, args.fault_seeds, args.kitchens, args.kitchen_seeds) < 0:
        parser.error("--robots must be ≥ 1, the other counts ≥ 0")
    conditions = [("nominal", args.seeds)] if args.seeds > 0 else []
    conditions += [(c, args.fault_seeds) for c in args.faults.split(",") if c]
    for condition, _ in conditions:
        if condition != "nominal" and condition not in FAULTS:
            parser.error(f"unknown fault {condition!r} (known: {', '.join(FAULTS)})")
    # Robot r runs layout seeds of its own: first + r * count + i.
    jobs = [
        Job(robot, condition, args.first_seed + robot * count + i)
        for condition, count in conditions
        for robot in range(args.robots)
        for i in range(count)
    ]
    # Generated kitchen k: its own robot (demonstration seed k) and layout seeds of its own.
    kitchens = range(1, args.kitchens + 1) if args.kitchen_seeds > 0 else range(0)
    jobs += [
        Job(k, GENERATED, args.first_seed + (k - 1) * args.kitchen_seeds + i, kitchen=k)
        for k in kitchens
        for i in range(args.kitchen_seeds)
    ]
    names = [c for c, _ in conditions] + ([GENERATED] if kitchens else [])
    started = time.monotonic()

    def progress(n: int, done: list[Outcome]) -> None:
        if args.verbose:
            for o in done[-len(TASKS) :]:
                print(f"    {_line(o)}", flush=True)
        if n % 25 == 0 or n == len(jobs):
            ok = sum(o.success for o in done)
            print(
                f"    {n}/{len(jobs)} seeds, {ok}/{len(done)} episodes succeeded "
                f"({time.monotonic() - started:.0f} s)",
                flush=True,
            )

    where_text = (
        f"{args.workers} Dask worker(s)"
        if args.workers
        else (f"the Dask scheduler {args.scheduler}" if args.scheduler else "this process")
    )
    print(
        f"{len(jobs)} seeds × {len(TASKS)} tasks: {args.robots} robot(s) in the shipped kitchen, "
        f"{len(kitchens)} generated kitchen(s); on {where_text}",
        flush=True,
    )
    robots, outcomes = run_jobs(
        jobs,
        sorted({(job.robot, job.kitchen) for job in jobs}, key=lambda r: (r[1] is not None, r)),
        workers=args.workers,
        scheduler=args.scheduler,
        progress=progress,
    )
    print()
    print_table(
        ("robot", "kitchen", "symbols", "teacher answers", "grounding check", "prepared in s"),
        [
            (
                r.robot,
                "shipped" if r.kitchen is None else f"generated {r.kitchen}",
                " ".join(r.symbols),
                r.questions,
                "ok"
                if not r.misgrounded
                else "; ".join(f"{s} lies in {p}" for s, p in r.misgrounded.items()),
                r.seconds,
            )
            for r in robots
        ],
    )
    print()
    print_table(HEADERS, table_rows(names, outcomes))
    if args.verbose:
        for o in outcomes:
            if not o.success or o.other_home:
                print(_line(o))
    print(f"\ntotal {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
