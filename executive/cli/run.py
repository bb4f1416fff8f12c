"""Subcommands of the run stage: ``run`` (one task in the kitchen) and ``demo`` (the pipeline)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from groundsym.errors import ExecutionError
from groundsym.files import write_text_atomic

from .arguments import seed

TASKS = ("set-table", "stow-away")


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    p = subparsers.add_parser(
        "run",
        help="run set-table or stow-away in the PyBullet kitchen with the central executive",
        description=(
            "Make a problem from the memory (each object where it was last observed) and "
            "the symbols, plan it with Fast Downward, and execute it in the kitchen: every "
            "putdown samples a pose from the symbol's region, every step is monitored from "
            "perception and the rest of the plan looked ahead; a discrepancy replans "
            "(bounded). A stow-away item whose home has no room goes to its next most "
            "likely home that has; an object seen where no symbol is is fetched from "
            "there ('elsewhere'). The robot's pickups and putdowns are added to the memory. "
            "Success is judged against the simulator's ground truth; exit code 6 when it "
            "failed."
        ),
    )
    p.add_argument(
        "task",
        nargs="+",
        choices=TASKS,
        help=(
            "the task; several run one after another in the same kitchen (a fresh kitchen "
            "has nothing on the table, so stow-away comes after set-table: "
            "'groundsym run set-table stow-away')"
        ),
    )
    p.add_argument(
        "--memory",
        default="memory.db",
        metavar="M.db",
        help="long-term memory (default: memory.db)",
    )
    p.add_argument(
        "--symbols",
        default="symbols.json",
        metavar="symbols.json",
        help="grounded location symbols (default: symbols.json)",
    )
    p.add_argument(
        "--domain", metavar="D.pddl", help="PDDL domain (default: the shipped kitchen.pddl)"
    )
    p.add_argument("--kb", metavar="kb.json", help="knowledge base (default: the shipped one)")
    p.add_argument("--scene", metavar="S", help="kitchen scene file (default: the shipped one)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="seed of the kitchen")
    p.add_argument(
        "--faults",
        metavar="SPEC",
        help="faults such as slip=0.2,displace=0.1,door=0.1,clutter=3,missing=0.1",
    )
    p.add_argument(
        "--planner-timeout", type=float, default=30.0, metavar="S", help="per plan (default 30)"
    )
    p.add_argument(
        "--max-replans", type=int, default=10, metavar="N", help="replan bound (default 10)"
    )
    p.add_argument("--item", action="append", metavar="NAME", help="set-table: an item (repeat)")
    p.add_argument(
        "--no-survey",
        action="store_true",
        help=(
            "plan from memory alone; by default the robot first looks at every place, since "
            "a new kitchen is laid out afresh from its seed"
        ),
    )
    p.add_argument("--gui", action="store_true", help="show the kitchen in a window")
    p.add_argument("--log", metavar="ep.jsonl", help="write the episode log here")
    p.add_argument("--render-dir", metavar="DIR", help="draw the kitchen before and after into DIR")
    p.set_defaults(handler=run_command)

    p = subparsers.add_parser(
        "demo",
        help="the whole pipeline: demonstrations, grounding, PDDL, plan, set-table, stow-away",
        description=(
            "From an empty memory: a scripted operator commands the robot through chores "
            "in the kitchen (demonstrations), the support locations are grounded as "
            "location symbols (fridge, table, cupboard, shelf, counter, drawer) with a "
            "scripted teacher confirming the uncertain ones, the kitchen domain is extended "
            "with them, and set-table then stow-away are planned and executed. Every stage "
            "writes its file into the output folder; a report ends it."
        ),
    )
    p.add_argument(
        "--out",
        default="groundsym-demo",
        metavar="DIR",
        help="output folder (default: ./groundsym-demo)",
    )
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="seed (default 0)")
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        metavar="N",
        help="demonstration episodes (default 6)",
    )
    p.add_argument("--pictures", action="store_true", help="draw the memory and the symbols")
    p.set_defaults(handler=demo_command)


def _say(text: str) -> None:
    print(text, flush=True)


def run_command(args: argparse.Namespace) -> int:
    """Run one task in the kitchen; return 0 when the ground truth agrees it succeeded."""
    from groundsym.knowledge import KnowledgeBase
    from groundsym.pddl import extend_domain, load_domain
    from groundsym.store import open_memory
    from groundsym.symbols import SymbolTable

    from ..execution.settings import ExecutiveSettings
    from ..task import shipped_domain
    from .judge import judged_task

    settings = ExecutiveSettings(
        max_replans=args.max_replans,
        planner_timeout=args.planner_timeout,
        survey=not args.no_survey,
    )
    symbols = SymbolTable.load(args.symbols)
    kb = KnowledgeBase.load(args.kb) if args.kb else KnowledgeBase.default()
    domain = extend_domain(load_domain(args.domain or shipped_domain()), symbols.symbols)
    from sim.faults import FaultSettings
    from sim.kitchen import Kitchen

    faults = FaultSettings.parse(args.faults) if args.faults else None
    with (
        open_memory(args.memory) as store,
        Kitchen(args.scene, seed=args.seed, gui=args.gui, faults=faults) as kitchen,
    ):
        render = getattr(kitchen, "render", None) if args.render_dir else None
        if render is not None:
            Path(args.render_dir).mkdir(parents=True, exist_ok=True)
            render(Path(args.render_dir) / "before.png")
        elif args.render_dir:
            print("groundsym run: this kitchen draws no pictures", file=sys.stderr)
        results = []
        for task in args.task:
            result = judged_task(
                kitchen,
                domain,
                symbols,
                task,
                spatial=store.memory,
                learn=store.add,
                kb=kb,
                settings=settings,
                seed=args.seed,
                items=args.item,
                say=_say,
            )
            results.append((task, result))
            if render is not None:
                render(Path(args.render_dir) / f"after-{task}.png")
            if not result.success:
                break  # the next task would start from a kitchen the robot left half done
    if args.log:
        text = "".join(r.log.to_text() for _, r in results)
        write_text_atomic(Path(args.log), text)
    for _, result in results:
        print(result.summary())
    for task, result in results:
        if not result.success:
            reason = result.report.message or "; ".join(result.verdict.failures)
            raise ExecutionError(f"{task} did not reach its goal: {reason}")
    return 0


def demo_command(args: argparse.Namespace) -> int:
    """Run the whole pipeline; return 0 when both tasks succeeded by the ground truth."""
    from .demo import DEMO_EPISODES, DemoSettings, run_demo

    settings = DemoSettings(
        out=Path(args.out),
        seed=args.seed,
        episodes=DEMO_EPISODES if args.episodes is None else args.episodes,
        pictures=args.pictures,
    )
    report = run_demo(settings, _say)
    if not report.success:
        failed = [n for n, t in report.tasks.items() if not t.success]
        raise ExecutionError(
            f"the demo ran every stage, but {', '.join(failed) or 'no task'} did not reach "
            f"its goal; see {settings.out}/report.txt and the episode logs there"
        )
    return 0
