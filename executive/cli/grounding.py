"""Subcommands of the grounding stage: ``ground``, ``symbols ...`` and ``experiment fridge``."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import Any

from groundsym.errors import InputError

from .arguments import seed

DEFAULT_SYMBOLS = "symbols.json"


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    from groundsym.grounding import (
        BIND_THRESHOLD,
        CLAIM_PROBABILITY,
        CONFIRM_MARGIN,
        DEFAULT_MODEL,
        MAX_DEVIATION,
        MODELS,
    )

    p = subparsers.add_parser(
        "ground",
        help="name the clusters of support locations in memory with location symbols",
        description=(
            "Cluster the support locations (pickup and putdown observations) of a memory by "
            "spatial generalization and name the clusters. The default model, evidence, "
            "scores each cluster by what it holds (the knowledge base's P_L(location | "
            "class) turned by Bayes' rule), whether the robot had to open a door or drawer "
            "to reach it, its height and what stands over it; joins the clusters that make "
            "one place (stacked in one footprint, or side by side on one height); then "
            "places claim their best symbol, strongest first, while P >= the threshold (a "
            "symbol once taken is ruled out for places more than 1 m away), the rest stay "
            "unnamed for the teacher, and a symbol nobody claimed goes to the unnamed "
            "place it is the likeliest free symbol for, at P >= 0.3. --model pool is the "
            "paper's linear opinion pool with an optimal one-to-one assignment. "
            "Writes symbols.json and prints the binding and the full matrix."
        ),
    )
    p.add_argument("--memory", required=True, metavar="M.db", help="long-term memory file")
    p.add_argument("--kb", metavar="KB", help="knowledge base JSON (default: Table I/II)")
    p.add_argument(
        "--locations",
        metavar="A,B,...",
        help="the location set L to ground (default: every location of the knowledge base)",
    )
    p.add_argument(
        "--method",
        choices=("runnalls", "west", "williams"),
        default="runnalls",
        help="mixture reduction of the spatial generalization (default: runnalls)",
    )
    p.add_argument(
        "--max-deviation",
        type=float,
        default=None,
        metavar="M",
        help=f"maximum deviation of a cluster in metres (default: {MAX_DEVIATION})",
    )
    p.add_argument(
        "--clusters",
        type=int,
        default=None,
        metavar="K",
        help="reduce to K clusters instead of stopping at M",
    )
    p.add_argument(
        "--include-seen", action="store_true", help="also let 'seen' observations ground symbols"
    )
    p.add_argument(
        "--model",
        choices=MODELS,
        default=DEFAULT_MODEL,
        help=f"grounding model (default: {DEFAULT_MODEL}; pool: the paper's opinion pool)",
    )
    p.add_argument(
        "--threshold",
        type=float,
        default=None,
        metavar="P",
        help=(
            "smallest P(symbol | cluster) of a binding (default: "
            f"{CLAIM_PROBABILITY} under evidence, {BIND_THRESHOLD} under pool)"
        ),
    )
    p.add_argument(
        "--like",
        action="append",
        default=[],
        metavar="NEW=SYMBOL",
        help="a location of L the knowledge base lacks borrows SYMBOL's column (repeatable)",
    )
    p.add_argument(
        "-o", "--output", required=True, metavar="SYMBOLS", help="write symbols.json here"
    )
    p.add_argument("--plot", metavar="PNG", help="also draw the regions (top view) here")
    p.add_argument(
        "--keep-answers",
        metavar="SYMBOLS",
        help="carry the teacher's answers over from an earlier symbols file, for the "
        "clusters that cover the same places",
    )
    p.set_defaults(handler=ground_command)

    p = subparsers.add_parser(
        "symbols",
        help="show, extend and confirm grounded location symbols (symbols.json)",
        description="Inspect and change a symbols.json written by `groundsym ground`.",
    )
    sub = p.add_subparsers(dest="symbols_command", metavar="ACTION")
    sub.required = True

    def symbols_file(q: argparse.ArgumentParser) -> None:
        q.add_argument(
            "-s",
            "--symbols",
            default=DEFAULT_SYMBOLS,
            metavar="SYMBOLS",
            help=f"symbols file (default: {DEFAULT_SYMBOLS})",
        )

    q = sub.add_parser("show", help="print the symbols, unnamed clusters and the matrix")
    symbols_file(q)
    q.add_argument(
        "--locate", metavar="X,Y,Z", help="print the symbol whose region contains this position"
    )
    q.add_argument("--json", action="store_true", help="print symbols.json itself")
    q.set_defaults(handler=show_command)

    q = sub.add_parser(
        "add",
        help="add a location name to L and recompute the binding",
        description=(
            "Add NAME to the location set and bind again. A name the knowledge base has no "
            "column for borrows the column (and function) of --like SYMBOL; without --like "
            "only a teacher can bind it (`groundsym symbols confirm`)."
        ),
    )
    q.add_argument("name", metavar="NAME", help="the new location symbol")
    symbols_file(q)
    q.add_argument("--like", metavar="SYMBOL", help="borrow this location's column")
    q.add_argument("--function", choices=("in", "on"), help="the new location's function")
    q.add_argument("--kb", metavar="KB", help="knowledge base JSON (default: Table I/II)")
    q.add_argument("-o", "--output", metavar="SYMBOLS", help="write here (default: in place)")
    q.set_defaults(handler=add_command)

    q = sub.add_parser(
        "confirm",
        help="ask a teacher about uncertain bindings ('is this cluster the counter?')",
        description=(
            "Ask a teacher about every binding whose margin over its runner-up is below "
            "--margin, and about each unnamed cluster (is it an unbound symbol, or another "
            "part of its most probable symbol?), in the order of the common-sense prior; a "
            "yes binds the pair (or merges the cluster into that symbol's region), a no "
            "forbids it. The answers "
            "are recorded and counted in the symbols file. The teacher is the person at the "
            "terminal, or --oracle with the ground-truth places of a simulation."
        ),
    )
    symbols_file(q)
    q.add_argument(
        "--oracle",
        metavar="TRUTH",
        help='answer from ground truth: {"fridge": {"min": [..], "max": [..]}, ...}',
    )
    q.add_argument(
        "--margin",
        type=float,
        default=CONFIRM_MARGIN,
        metavar="D",
        help=f"ask about bindings whose margin is below D (default: {CONFIRM_MARGIN})",
    )
    q.add_argument("--all", action="store_true", help="ask about every cluster")
    q.add_argument(
        "--pictures",
        metavar="DIR",
        help="draw a PNG per question here (the cluster in red, top and side view)",
    )
    q.add_argument(
        "--scene",
        metavar="FILE",
        help="with --pictures, also a camera view of each cluster in this simulated "
        "kitchen ('shipped': the shipped one), every door and drawer open",
    )
    q.add_argument(
        "--no-merge",
        action="store_true",
        help="do not ask whether a cluster is another part of a place bound elsewhere",
    )
    q.add_argument(
        "--order",
        choices=("prior", "uniform"),
        default="prior",
        help="order of the questions (default: prior)",
    )
    q.add_argument("--seed", type=seed, default=0, help="seed of --order uniform")
    q.add_argument(
        "--max-questions", type=int, default=None, metavar="N", help="ask at most N questions"
    )
    q.add_argument("-o", "--output", metavar="SYMBOLS", help="write here (default: in place)")
    q.set_defaults(handler=confirm_command)

    q = sub.add_parser(
        "suggest",
        help="offer each unnamed cluster the best name from the knowledge base's vocabulary",
    )
    symbols_file(q)
    q.add_argument("--kb", metavar="KB", help="knowledge base JSON (default: Table I/II)")
    q.add_argument("--add", action="store_true", help="add the suggested names to L")
    q.add_argument("-o", "--output", metavar="SYMBOLS", help="write here (default: in place)")
    q.set_defaults(handler=suggest_command)

    p = subparsers.add_parser(
        "experiment",
        help="run the paper's experiments in a pure numpy simulation",
    )
    sub = p.add_subparsers(dest="experiment_command", metavar="EXPERIMENT")
    sub.required = True
    q = sub.add_parser(
        "fridge",
        help="the paper's fridge experiment (Fig. 6 and 7)",
        description=(
            "beer, juice and milk are put down and picked up in a fridge, bread, coffee, "
            "cup, dough and pot on a table, each placement going to the other place with "
            "probability 0.1; spatial generalization at M = 0.4 m and the default knowledge "
            "base give P(fridge | cluster). Prints one line per seed and the mean and sd."
        ),
    )
    q.add_argument("--seed", type=seed, default=0, help="first seed (default: 0)")
    q.add_argument(
        "--seeds",
        type=int,
        default=20,
        metavar="N",
        help="number of seeds, seed .. seed+N-1 (default: 20)",
    )
    q.add_argument(
        "--placements",
        type=int,
        default=10,
        metavar="N",
        help="placements per object (default: 10)",
    )
    q.add_argument(
        "--max-deviation",
        type=float,
        default=MAX_DEVIATION,
        metavar="M",
        help=f"maximum deviation in metres (default: {MAX_DEVIATION})",
    )
    q.add_argument(
        "--method",
        choices=("runnalls", "west", "williams"),
        default="runnalls",
        help="mixture reduction (default: runnalls)",
    )
    q.add_argument(
        "--swap",
        type=float,
        default=0.1,
        metavar="P",
        help="probability that a placement goes to the other place (default: 0.1)",
    )
    q.add_argument("--plot", metavar="PNG", help="draw the first seed's Fig. 7 analogue")
    q.set_defaults(handler=fridge_command)


def _kb(path: str | None) -> Any:
    from groundsym.knowledge import KnowledgeBase

    return KnowledgeBase.default() if path is None else KnowledgeBase.load(path)


def _names(text: str | None, option: str) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise InputError(f"expected {option} a,b,... with at least one name, got {text!r}")
    return names


def _pairs(values: list[str]) -> dict[str, str]:
    pairs = {}
    for value in values:
        new, sep, old = value.partition("=")
        if not sep or not new or not old:
            raise InputError(f"expected --like NEW=SYMBOL, got {value!r}")
        pairs[new.strip()] = old.strip()
    return pairs


def _position(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise InputError(f"expected --locate X,Y,Z (metres), got {text!r}")
    return values


def _check_positive(value: float | int | None, option: str) -> None:
    if value is not None and not value > 0:
        raise InputError(f"expected {option} > 0, got {value}")


def ground_command(args: argparse.Namespace) -> int:
    """Ground the locations in a memory and write symbols.json."""
    from groundsym.grounding import describe_table, ground, kb_rows
    from groundsym.plotting import plot_table
    from groundsym.store import open_memory
    from groundsym.symbols import SymbolTable

    _check_positive(args.max_deviation, "--max-deviation")
    _check_positive(args.clusters, "--clusters")
    if args.threshold is not None and not 0.0 <= args.threshold <= 1.0:
        raise InputError(f"expected --threshold in [0, 1], got {args.threshold}")
    kb = _kb(args.kb)
    locations = _names(args.locations, "--locations")
    like = _pairs(args.like)
    if locations is not None:
        known = set(kb.location_names())
        for name in locations:
            if name not in known and name not in like:
                from groundsym.errors import UnknownNameError

                raise UnknownNameError("location", name, known)
    previous = SymbolTable.load(args.keep_answers) if args.keep_answers else None
    with open_memory(args.memory) as store:
        table = ground(
            store.memory,
            kb,
            locations,
            method=args.method,
            max_deviation=args.max_deviation if args.clusters is None else None,
            clusters=args.clusters,
            include_seen=args.include_seen,
            threshold=args.threshold,
            like=like,
            previous=previous,
            model=args.model,
        )
    table.save(args.output)
    labels = {label for region in table.regions() for label in region.members}
    silent = sorted(labels - set(kb_rows(kb, labels, table.locations, table.like)))
    if args.plot:
        plot_table(table, args.plot, title=f"symbols grounded in {Path(args.memory).name}")
    print(describe_table(table))
    if previous is not None:
        print(f"kept {len(table.answers)} of {len(previous.answers)} teacher answers")
    if silent:
        print(f"no common-sense knowledge of {', '.join(silent)}: they give no opinion")
    print(f"wrote {args.output}" + (f" and {args.plot}" if args.plot else ""))
    return 0


def show_command(args: argparse.Namespace) -> int:
    """Print a symbols file, or the symbol at a position."""
    import json

    from groundsym.grounding import describe_table
    from groundsym.symbols import SymbolTable

    table = SymbolTable.load(args.symbols)
    if args.locate is not None:
        print(table.locate(_position(args.locate)))
    elif args.json:
        print(json.dumps(table.to_json(), indent=1))
    else:
        print(describe_table(table))
    return 0


def add_command(args: argparse.Namespace) -> int:
    """Add a location to a symbols file and bind again."""
    from groundsym.grounding import add_location, describe_table
    from groundsym.symbols import SymbolTable

    table = SymbolTable.load(args.symbols)
    new = add_location(table, _kb(args.kb), args.name, like=args.like, function=args.function)
    target = args.output or args.symbols
    new.save(target)
    print(describe_table(new))
    bound = args.name in new
    print(
        f"added {args.name!r}: "
        + (
            f"bound to {new.get(args.name).cluster}"
            if bound
            else "not bound yet; run `groundsym symbols confirm` to ask a teacher"
        )
    )
    return 0


def confirm_command(args: argparse.Namespace) -> int:
    """Ask a teacher about uncertain bindings and record the answers."""
    from groundsym.symbols import SymbolTable

    _check_positive(args.max_questions, "--max-questions")
    if args.scene and not args.pictures:
        raise InputError("--scene draws camera views into --pictures DIR: give --pictures too")
    scene = None if args.scene in (None, "shipped") else args.scene
    if scene is not None:
        from .arguments import check_scene

        check_scene(scene)
    table = SymbolTable.load(args.symbols)
    with contextlib.ExitStack() as stack:
        camera = _camera(stack, scene) if args.scene else None
        return _confirm(args, table, camera)


def _camera(stack: contextlib.ExitStack, scene: str | None) -> Any:
    """Return a camera (region, path) drawing views of the simulated kitchen, open for stack."""
    from sim.kitchen import Kitchen
    from sim.render import render_rgb, view_of, write_png

    kitchen = stack.enter_context(Kitchen(scene, seed=0))
    kitchen.open_all()

    def camera(region: Any, path: Path) -> Path:
        x, y, z = (float(v) for v in region.mean)
        return write_png(render_rgb(kitchen, view_of(kitchen, (x, y, z))), path)

    return camera


def _confirm(args: argparse.Namespace, table: Any, camera: Any) -> int:
    """Run the teacher's loop of confirm_command and write the answers."""
    import numpy as np

    from groundsym.grounding import describe_table
    from groundsym.grounding.teacher import (
        OracleTeacher,
        Teacher,
        TeacherStoppedError,
        TerminalTeacher,
        confirm,
    )

    teacher: Teacher
    if args.oracle:
        oracle = OracleTeacher.load(args.oracle)
        oracle.check_names(table.locations, args.oracle)
        teacher = oracle
    else:
        pictures = None
        if args.pictures:
            pictures = Path(args.pictures)
            if pictures.exists() and not pictures.is_dir():
                raise InputError(f"--pictures {pictures}: not a folder")
            pictures.mkdir(parents=True, exist_ok=True)
        teacher = TerminalTeacher(sys.stdin, sys.stdout, table, pictures, camera)
    target = args.output or args.symbols
    try:
        done = confirm(
            table,
            teacher,
            margin=args.margin,
            order=args.order,
            rng=np.random.default_rng(args.seed),
            everything=args.all,
            max_questions=args.max_questions,
            merge=not args.no_merge,
        )
    except TeacherStoppedError as stopped:
        if not stopped.given:
            raise  # nothing answered: nothing to keep, the file stays as it was
        stopped.table.save(target)
        print(
            f"groundsym symbols: {stopped}; kept the {stopped.given} "
            f"{'answer' if stopped.given == 1 else 'answers'} given before it in {target}",
            file=sys.stderr,
        )
        return 130 if stopped.interrupted else stopped.exit_code
    done.save(target)
    asked = len(done.answers) - len(table.answers)
    print(describe_table(done, args.margin))
    print(f"asked {asked} questions ({len(done.answers)} answered in all); wrote {target}")
    return 0


def suggest_command(args: argparse.Namespace) -> int:
    """Offer names from the knowledge base's vocabulary to unnamed clusters."""
    from groundsym.grounding import add_location, describe_table, suggest_names
    from groundsym.symbols import SymbolTable

    table = SymbolTable.load(args.symbols)
    kb = _kb(args.kb)
    offers = suggest_names(table, kb)
    if not offers:
        print("no suggestion: no unnamed cluster, or no name left above the threshold")
        return 0
    for cid, name, p in offers:
        print(f"{cid}: {name} (P = {p:.3f})")
    if args.add:
        new = table
        for _, name, _ in offers:
            new = add_location(new, kb, name)
        target = args.output or args.symbols
        new.save(target)
        print(describe_table(new))
        print(f"wrote {target}")
    return 0


def fridge_command(args: argparse.Namespace) -> int:
    """Run the fridge experiment over several seeds and print the figures."""
    from groundsym.experiment import format_fridge, plot_fridge, run_fridge_many

    _check_positive(args.seeds, "--seeds")
    _check_positive(args.placements, "--placements")
    _check_positive(args.max_deviation, "--max-deviation")
    if not 0.0 <= args.swap <= 1.0:
        raise InputError(f"expected --swap in [0, 1], got {args.swap}")
    results = run_fridge_many(
        range(args.seed, args.seed + args.seeds),
        placements=args.placements,
        max_deviation=args.max_deviation,
        method=args.method,
        swap=args.swap,
    )
    print(format_fridge(results))
    if args.plot:
        plot_fridge(results[0], args.plot)
        print(f"wrote {args.plot}")
    return 0
