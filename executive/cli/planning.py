"""Subcommands of the planning stage: ``plan``, ``problem`` and ``world snapshot``."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from typing import Any

from groundsym.errors import InputError, PlannerTimeoutError

TYPE_CHECKING = False
if TYPE_CHECKING:
    from executive.planning.fast_downward import Translator


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    p = subparsers.add_parser(
        "plan",
        help="plan for a PDDL domain and problem with Fast Downward",
        description=(
            "Plan with Fast Downward (lama-first; with --optimal A* with LM-cut, plan "
            "length minimised unless the problem has a metric), by default calling its "
            "translator and search directly; --backend unified-planning goes through "
            "unified-planning's OneshotPlanner instead. The plan is checked by groundsym's "
            "validator (unified-planning's plan semantics on groundsym's own trees, tested "
            "to agree with unified-planning's PlanValidator; tasks outside its STRIPS/ADL "
            "fragment go to unified-planning's) or, with --validator unified-planning, by "
            "unified-planning's PlanValidator, and printed, or written with -o, in the "
            "standard format: one (action arg ...) a line, then the cost."
        ),
    )
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("--optimal", action="store_true", help="ask for an optimal plan")
    p.add_argument(
        "--timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="time limit in seconds for translation and search together (default: 30; at "
        "most a week)",
    )
    p.add_argument(
        "--backend",
        choices=("unified-planning", "direct"),
        default="direct",
        help=(
            "Fast Downward's translator and search called directly (default, fastest), or "
            "unified-planning's OneshotPlanner; the plan is validated the same way"
        ),
    )
    p.add_argument(
        "--validator",
        choices=("groundsym", "unified-planning"),
        default="groundsym",
        help=(
            "who checks the plan: groundsym's validator (default; it starts without "
            "unified-planning) or unified-planning's PlanValidator"
        ),
    )
    p.add_argument("-o", "--output", metavar="PLAN", help="write the plan here")
    p.set_defaults(handler=plan_command)

    p = subparsers.add_parser(
        "problem",
        help="write a PDDL problem from a world state and a task",
        description=(
            "Write a problem for DOMAIN from a world state (world.json): set-table puts "
            "the items (default: cup, plate, knife, milk, cereal) on the table; stow-away "
            "puts every item on the table at its home (where memory holds its class most, "
            "else the knowledge base's best guess) and closes every container; --goal "
            "gives the goals yourself. The problem is parsed back and checked before it is "
            "written."
        ),
    )
    goal = p.add_mutually_exclusive_group(required=True)
    goal.add_argument("--task", choices=("set-table", "stow-away"), help="a task template")
    goal.add_argument(
        "--goal",
        action="append",
        metavar="ATOM",
        help="a goal such as '(at cup-1 table)' or '(not (open fridge))' (repeatable)",
    )
    p.add_argument("--domain", required=True, metavar="D", help="PDDL domain file")
    p.add_argument("--world", required=True, metavar="WORLD", help="world state (world.json)")
    p.add_argument("--memory", metavar="M.db", help="long-term memory (homes for stow-away)")
    p.add_argument("--symbols", metavar="symbols.json", help="the grounded location symbols")
    p.add_argument("--kb", metavar="kb.json", help="knowledge base (default: the shipped one)")
    p.add_argument(
        "--item",
        action="append",
        metavar="NAME",
        help="set-table: an item class or object to put on the table (repeatable)",
    )
    p.add_argument("--at", default="at", metavar="PRED", help="the spatial predicate")
    p.add_argument("--name", metavar="NAME", help="the problem's name")
    p.add_argument("-o", "--output", required=True, metavar="P.pddl", help="problem file")
    p.set_defaults(handler=problem_command)

    p = subparsers.add_parser("world", help="world states (world.json)")
    world = p.add_subparsers(dest="world_command", metavar="COMMAND", required=True)
    p = world.add_parser(
        "snapshot",
        help="make a world state from memory and symbols",
        description=(
            "Write world.json: each object's latest observation goes to the symbol whose "
            "region holds it; containers are closed and hands empty unless --open and "
            "--holding say otherwise."
        ),
    )
    p.add_argument("--memory", required=True, metavar="M.db", help="long-term memory")
    p.add_argument("--symbols", required=True, metavar="symbols.json", help="location symbols")
    p.add_argument("--hand", action="append", metavar="NAME", help="a hand's name (default: hand)")
    p.add_argument("--open", action="append", metavar="C", help="a container that is open")
    p.add_argument(
        "--holding", action="append", metavar="HAND=OBJECT", help="an object held in a hand"
    )
    p.add_argument("-o", "--output", required=True, metavar="world.json", help="output file")
    p.set_defaults(handler=snapshot_command)


def _write(path: str, text: str) -> None:
    from groundsym.files import write_text_atomic

    try:
        write_text_atomic(path, text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror or exc}") from None


def plan_command(args: argparse.Namespace) -> int:
    """Plan for DOMAIN and PROBLEM within --timeout; print or write the plan.

    The time limit runs from here over reading, translating, searching and validating:
    the command ends within it (and a second or two to stop and clean up) with exit code
    4, whatever the size of the problem. SIGTERM and SIGHUP stop it the same way, with
    the exit code 128 + the signal's number; either way the translator and search
    processes are killed and the temporary folders removed (see
    :mod:`executive.planning.deadline`).
    """
    if not math.isfinite(args.timeout) or args.timeout <= 0:
        raise InputError(f"--timeout must be a positive number of seconds, got {args.timeout:g}")
    from executive.planning.fast_downward import Translator

    start = time.monotonic()
    # The translator process imports Fast Downward while this one reads the files; it dies
    # with this process, and every way out below closes it.
    translator = Translator()
    if args.backend == "direct":
        translator.launch()
    try:
        return _plan(args, translator, start)
    finally:
        translator.close()


def _plan(args: argparse.Namespace, translator: Translator, start: float) -> int:
    """Read, plan and report within the time limit that began at start (monotonic s)."""
    from executive.planning.deadline import Guard, Stopped
    from executive.planning.planner import MAX_SECONDS

    seconds = min(args.timeout, MAX_SECONDS)
    stage = "reading the domain and problem"
    guard = Guard(seconds)
    try:
        with guard:
            from executive.planning import Planner, Status
            from groundsym.pddl.parser import load_domain, load_problem

            domain = load_domain(args.domain)
            problem = load_problem(args.problem, domain)
            stage = "translating, searching or validating"
            with Planner(
                optimal=args.optimal,
                timeout=seconds,
                backend=args.backend,
                validator=args.validator,
                translator=translator,
            ) as planner:
                left = max(seconds - (time.monotonic() - start), 1e-3)
                result = planner.solve(domain, problem, timeout=left)
            guard.disarm()
            if result.status == Status.TIMEOUT:
                for warning in result.warnings:
                    print(warning, file=sys.stderr)
                raise PlannerTimeoutError(_timeout_message(seconds, stage))
            stage = "writing the plan"
            return _report(args, result)
    except Stopped as stop:
        if stop.timed_out:
            raise PlannerTimeoutError(_timeout_message(seconds, stage)) from None
        print(
            f"groundsym plan: stopped by {signal.Signals(stop.signum).name} while {stage}; "
            "the planner's processes were stopped and its temporary files removed",
            file=sys.stderr,
        )
        return 128 + stop.signum


def _timeout_message(seconds: float, stage: str) -> str:
    return (
        f"no plan within the time limit of {seconds:g} s (--timeout), which ran out while "
        f"{stage}; raise --timeout or simplify the problem"
    )


def _report(args: argparse.Namespace, result: Any) -> int:
    """Print or write a planner's result; return the exit code."""
    for warning in result.warnings:
        print(warning, file=sys.stderr)
    result.raise_for_status()
    text = result.to_text()
    summary = (
        f"{len(result.steps)} steps, cost {text.rsplit('= ', 1)[1].split(' ', 1)[0]}, "
        f"{'optimal' if result.optimal else 'not proven optimal'}, "
        f"{result.seconds:.2f} s ({result.engine})"
    )
    if args.output:
        _write(args.output, text)
        print(f"wrote {args.output}: {summary}")
    else:
        sys.stdout.write(text)
        print(f"; {summary}", file=sys.stderr)
    return 0


def problem_command(args: argparse.Namespace) -> int:
    """Write a problem for a task from a world state."""
    from executive.problems import check_places, known_locations, make_problem
    from groundsym.pddl.parser import load_domain, parse_problem
    from groundsym.pddl.writer import write_problem
    from groundsym.snapshot import WorldState

    domain = load_domain(args.domain)
    state = WorldState.load(args.world)
    symbols = _load_symbols(args.symbols) if args.symbols else None
    from groundsym.knowledge import KnowledgeBase

    # the knowledge base says where stow-away's items belong and which places have doors
    kb = KnowledgeBase.load(args.kb) if args.kb else KnowledgeBase.default()
    check_places(state, known_locations(domain, symbols, args.at), str(args.world))
    task = args.task if args.task else list(args.goal)
    if args.item and args.task != "set-table":
        raise InputError("--item is for --task set-table; give other goals with --goal")
    memory_file = _open_memory(args.memory) if args.memory else None
    try:
        problem = make_problem(
            domain,
            state,
            task,
            memory=None if memory_file is None else memory_file.memory,
            symbols=symbols,
            kb=kb,
            items=args.item,
            name=args.name,
            at=args.at,
        )
    finally:
        if memory_file is not None:
            memory_file.close()
    text = write_problem(problem)
    # what is written must read back; the file is not written yet, so name its source
    parse_problem(text, f"<the problem made from {args.world}>", domain=domain)
    _write(args.output, text)
    goals = _goal_count(problem)
    print(f"wrote {args.output}: {len(problem.objects)} objects, {goals} goals")
    held = {name for name in state.holding.values() if name}
    lost = sorted(o.name for o in state.objects if o.at is None and o.name not in held)
    if lost:
        print(
            f"warning: {len(lost)} object(s) at no known place, which no plan can move: "
            f"{', '.join(lost)} (their latest observations lie in no symbol's region; "
            "confirm the symbols or add demonstrations)",
            file=sys.stderr,
        )
    return 0


def _goal_count(problem: Any) -> int:
    from groundsym.pddl.ast import And

    goal = problem.goal
    return len(goal.parts) if isinstance(goal, And) else int(goal is not None)


def _load_symbols(path: str) -> Any:
    from groundsym.symbols import SymbolTable

    return SymbolTable.load(path)


def _open_memory(path: str) -> Any:
    from groundsym.store import open_memory

    return open_memory(path)


def snapshot_command(args: argparse.Namespace) -> int:
    """Write world.json from memory and symbols."""
    from groundsym.snapshot import snapshot

    holding: dict[str, str | None] = {}
    for entry in args.holding or ():
        hand, sep, item = entry.partition("=")
        if not sep or not hand or not item:
            raise InputError(f"--holding expects HAND=OBJECT, got {entry!r}")
        holding[hand] = item
    symbols = _load_symbols(args.symbols)
    with _open_memory(args.memory) as memory_file:
        state = snapshot(
            memory_file.memory,
            symbols,
            hands=tuple(args.hand or ("hand",)),
            open=dict.fromkeys(args.open or (), True),
            holding=holding,
        )
    _write(args.output, json.dumps(state.to_json(), indent=2) + "\n")
    placed = sum(obj.at is not None for obj in state.objects)
    print(f"wrote {args.output}: {len(state.objects)} objects, {placed} at a symbol")
    return 0
