"""Subcommands of the memory stage: ``groundsym memory add|remove|export|show|query|plot``."""

from __future__ import annotations

import argparse
import json
from typing import Any

from groundsym.errors import InputError
from groundsym.memory import (
    DEFAULT_GAMMA,
    DEFAULT_MERGE_BELOW,
    DEFAULT_PRUNE_BELOW,
    MemorySettings,
)
from groundsym.mixture import KINDS
from groundsym.reduction import METHODS

ADD_EPILOG = f"""\
order of operations for each observation, in the mixture of its class and kind
(support = pickup/putdown, seen = seen):
  1. aging: every component's weight w <- gamma * w
  2. pruning: components with weight < prune-below are removed
  3. the observation is added as a component of weight 1
  4. merging: while two components are closer than merge-below (Mahalanobis distance
     sqrt((mi-mj)^T (Si+Sj)^-1 (mi-mj)), not squared), the closest pair is replaced
     by its moment-preserving merge

defaults, chosen for a kitchen:
  --gamma {DEFAULT_GAMMA:g}: half-life of about 69 observations of a class; a cup or the milk
      is handled tens of times a day while its places stay for weeks, so the memory
      follows a rearranged kitchen within days and ignores one odd placement
  --prune-below {DEFAULT_PRUNE_BELOW:g}: a never-confirmed observation is forgotten after about 458
      later observations of its class, which bounds the size of each mixture
  --merge-below {DEFAULT_MERGE_BELOW:g}: about three in four repeated placements at one spot merge,
      while spots 10 cm apart seen with 2 cm noise (d = 3.5) stay apart
  --gamma 1 --prune-below 0 --merge-below 0 keeps every observation as its own component.

The settings are chosen when the memory file is created and stored in it; giving
different ones for an existing memory is an error.

observations are JSON Lines, one object a line:
  {{"label": "milk", "object": "milk-1", "mean": [x, y, z], "cov": [[...], [...], [...]],
   "action": "putdown", "task": "stow-away", "time": 12.5}}
("object" defaults to the label; "sigma" in metres may replace "cov"; "task" and
"time" are optional). A bad line is reported as file:line and nothing is added;
so is a line longer than 1 MiB. The files are read a line at a time.

Concurrent adds to one memory take turns: each waits up to 30 s for another's
transaction to end (SQLite's busy timeout), then adds after what it committed.
"""


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    memory = subparsers.add_parser(
        "memory",
        help="the spatial memory: add observations, show, query and plot it",
        description="The spatial memory: per-class Gaussian mixtures in an SQLite file.",
    )
    commands = memory.add_subparsers(dest="memory_command", metavar="SUBCOMMAND")
    memory.set_defaults(handler=lambda args: _help(memory))

    add = commands.add_parser(
        "add",
        help="add observations (JSON Lines) to a memory, creating it if needed",
        description="Add observations from JSON Lines files to a memory (one transaction\n"
        "per run: all or nothing), creating the memory file if it does not exist.",
        epilog=ADD_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _memory_option(add)
    add.add_argument("observations", nargs="+", metavar="OBS.jsonl", help="'-' reads stdin")
    add.add_argument(
        "--gamma", type=float, help=f"aging factor γ in (0, 1] (default {DEFAULT_GAMMA:g})"
    )
    add.add_argument(
        "--prune-below",
        type=float,
        help=f"pruning threshold W_prune ≥ 0 (default {DEFAULT_PRUNE_BELOW:g})",
    )
    add.add_argument(
        "--merge-below",
        type=float,
        help=f"merging distance D_min ≥ 0, Mahalanobis (default {DEFAULT_MERGE_BELOW:g})",
    )
    add.set_defaults(handler=add_command)

    remove = commands.add_parser(
        "remove",
        help="remove observations (by id, object or class) from a memory",
        description="Remove the observations selected by id, object or class (a union) from a "
        "memory, in one transaction, and print what was removed. The mixtures of the classes "
        "that held them are rebuilt from their remaining observations; the remaining "
        "observations are numbered 1, 2, ... again. Ids are the line numbers of "
        "`groundsym memory export`.",
    )
    _memory_option(remove)
    remove.add_argument(
        "--id", dest="ids", type=int, action="append", default=[], metavar="N",
        help="observation id (repeatable)",
    )  # fmt: skip
    remove.add_argument(
        "--object", dest="objects", action="append", default=[], metavar="NAME",
        help="every observation of this object (repeatable)",
    )  # fmt: skip
    remove.add_argument(
        "--label", dest="labels", action="append", default=[], metavar="CLASS",
        help="every observation of this class (repeatable)",
    )  # fmt: skip
    remove.set_defaults(handler=remove_command)

    export = commands.add_parser(
        "export",
        help="write every observation of a memory as JSON Lines",
        description="Write every observation of a memory, in the order they were added, as "
        "JSON Lines that `groundsym memory add` reads back (line N is observation id N).",
    )
    _memory_option(export)
    export.add_argument(
        "-o", "--output", default="-", metavar="OBS.jsonl", help="output file (default: stdout)"
    )
    export.set_defaults(handler=export_command)

    show = commands.add_parser("show", help="summarise a memory: settings, observations, mixtures")
    _memory_option(show)
    show.add_argument("--json", action="store_true", help="print JSON")
    show.set_defaults(handler=show_command)

    query = commands.add_parser(
        "query",
        help="spatial and ontological generalization: reduce mixtures to clusters",
        description="Reduce the mixtures of the given classes (all when omitted; a class of "
        "the ontology reads all its descendants) to clusters.",
    )
    _memory_option(query)
    _query_options(query)
    query.add_argument("--json", action="store_true", help="print JSON")
    query.set_defaults(handler=query_command)

    plot = commands.add_parser(
        "plot",
        help="draw a top view of the memory's components and clusters",
        description="Draw a top view (x–y, 2-sigma ellipses) of the components of each class "
        "and, with --clusters or --max-deviation, the clusters of that query.",
    )
    _memory_option(plot)
    _query_options(plot, need_stop=False)
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf, .svg)")
    plot.add_argument("--title", help="figure title")
    plot.set_defaults(handler=plot_command)


def _help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _memory_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", required=True, metavar="M.db", help="memory file (SQLite)")


def _query_options(parser: argparse.ArgumentParser, need_stop: bool = True) -> None:
    parser.add_argument(
        "--class",
        dest="classes",
        action="append",
        metavar="CLASS",
        help="class to query (repeatable; default: all classes together)",
    )
    parser.add_argument("--method", choices=METHODS, default="runnalls", help="reduction")
    parser.add_argument("--clusters", type=int, metavar="K", help="stop at K clusters")
    parser.add_argument(
        "--max-deviation",
        type=float,
        metavar="M",
        help="stop when every further merge would give a cluster deviation above M metres",
    )
    parser.add_argument("--kind", choices=KINDS, default="support", help="which mixtures")
    parser.add_argument("--ontology", metavar="FILE", help="class ontology (TOML)")
    parser.set_defaults(need_stop=need_stop)


def add_command(args: argparse.Namespace) -> int:
    """Add the observations of the given files to the memory; return the exit code.

    The report is printed before the commit: a command whose output fails adds nothing.
    """
    import sys
    from pathlib import Path

    from groundsym.files import same_file
    from groundsym.store import open_memory, read_observations

    given = {
        "gamma": args.gamma,
        "prune_below": args.prune_below,
        "merge_below": args.merge_below,
    }
    given = {k: v for k, v in given.items() if v is not None}
    for i, name in enumerate(args.observations):
        if any(name == other or same_file(name, other) for other in args.observations[:i]):
            raise InputError(f"{name}: given twice; each observation file is added once")
    # Read (and check) every file before touching the memory: a bad line adds nothing.
    batches = [(name, read_observations(name)) for name in args.observations]
    path = Path(args.memory)
    created: Path | None = None
    if path.exists():
        memory = open_memory(path)
        stored = memory.settings
        wanted = MemorySettings(
            given.get("gamma", stored.gamma),
            given.get("prune_below", stored.prune_below),
            given.get("merge_below", stored.merge_below),
        )
        if wanted != stored:
            memory.close()
            open_memory(path, wanted)  # raises the message naming both settings
    else:
        memory = open_memory(path, MemorySettings(**given), create=True)
        created = path
    names = ", ".join(Path(name).name if name != "-" else "<stdin>" for name, _ in batches)

    def report() -> None:
        # Printed and flushed inside the transaction: when standard output cannot be
        # written (a full device, a closed pipe) the addition is rolled back.
        mixtures = memory.memory.buffers()
        print(
            f"added {total} observations from {names} to {args.memory} "
            f"({memory.memory.observation_count()} in all; "
            f"{len({label for _, label in mixtures})} classes, "
            f"{sum(b.n for b in mixtures.values())} components)"
        )
        sys.stdout.flush()

    total = sum(len(batch) for _, batch in batches)
    try:
        with memory:
            memory.add((obs for _, batch in batches for obs in batch), before_commit=report)
    except BaseException:
        # The add committed nothing: leave no empty memory behind (unless another writer
        # has meanwhile added to the memory this command created).
        if created is not None and memory.memory.observation_count() == 0:
            for leftover in (created, *(Path(f"{created}{s}") for s in ("-wal", "-shm"))):
                leftover.unlink(missing_ok=True)
        raise
    return 0


def _described(obs_id: int, obs: Any) -> str:
    x, y, z = obs.mean.tolist()
    return f"  {obs_id}: {obs.object} ({obs.label}) {obs.action} at ({x:.3f}, {y:.3f}, {z:.3f}) m"


def remove_command(args: argparse.Namespace) -> int:
    """Remove the selected observations from the memory; return the exit code."""
    import sys

    from groundsym.store import open_memory

    with open_memory(args.memory) as memory:

        def report(removed: list[tuple[int, Any]]) -> None:
            # Printed before the commit: a report that cannot be written removes nothing.
            mixtures = memory.memory.buffers()
            print(
                f"removed {len(removed)} observations from {args.memory} "
                f"({memory.memory.observation_count()} left; "
                f"{len({label for _, label in mixtures})} classes, "
                f"{sum(b.n for b in mixtures.values())} components):"
            )
            for obs_id, obs in removed:
                print(_described(obs_id, obs))
            sys.stdout.flush()

        memory.remove(args.ids, args.objects, args.labels, before_commit=report)
    return 0


def export_command(args: argparse.Namespace) -> int:
    """Write every observation of the memory as JSON Lines; return the exit code."""
    from groundsym.store import open_memory, write_observations

    with open_memory(args.memory) as memory:
        count = write_observations(args.output, memory.observations())
    if args.output != "-":
        print(f"exported {count} observations of {args.memory} to {args.output}")
    return 0


def show_command(args: argparse.Namespace) -> int:
    """Print a summary of the memory; return the exit code."""
    from groundsym.store import open_memory

    with open_memory(args.memory) as memory:
        s = memory.settings
        mem = memory.memory
        rows: list[dict[str, Any]] = []
        for kind in KINDS:
            for label in mem.classes(kind):
                mixture = mem.mixture(label, kind)
                rows.append(
                    {
                        "class": label,
                        "kind": kind,
                        "components": len(mixture),
                        "weight": mixture.total_weight,
                    }
                )
        if args.json:
            print(
                json.dumps(
                    {
                        "memory": str(args.memory),
                        "settings": {
                            "gamma": s.gamma,
                            "prune_below": s.prune_below,
                            "merge_below": s.merge_below,
                        },
                        "observations": mem.observation_count(),
                        "objects": len(mem.latest_observations()),
                        "mixtures": rows,
                    }
                )
            )
            return 0
        print(
            f"{args.memory}: {mem.observation_count()} observations of "
            f"{len(mem.latest_observations())} objects; gamma {s.gamma:g}, "
            f"prune_below {s.prune_below:g}, merge_below {s.merge_below:g}"
        )
        if rows:
            width = max(5, *(len(r["class"]) for r in rows))
            print(f"{'kind':<8} {'class':<{width}} {'components':>10} {'weight':>10}")
            for r in rows:
                print(
                    f"{r['kind']:<8} {r['class']:<{width}} {r['components']:>10} "
                    f"{r['weight']:>10.4g}"
                )
    return 0


def _ontology(args: argparse.Namespace) -> Any:
    from groundsym.ontology import Ontology

    return None if args.ontology is None else Ontology.load(args.ontology)


def query_command(args: argparse.Namespace) -> int:
    """Print the clusters of a generalization query; return the exit code."""
    from groundsym.store import open_memory

    if args.clusters is None and args.max_deviation is None:
        raise InputError(
            "memory query needs a stop condition: give --clusters K or --max-deviation M"
        )
    ontology = _ontology(args)
    with open_memory(args.memory) as memory:
        result = memory.memory.query(
            args.classes, args.method, args.clusters, args.max_deviation, args.kind, ontology
        )
    if args.json:
        print(json.dumps({"clusters": [c.to_json() for c in result]}))
        return 0
    if not result:
        print("no components of the classes asked for")
        return 0
    for number, cluster in enumerate(result, 1):
        members = ", ".join(
            f"{name} {weight:.3g}"
            for name, weight in sorted(cluster.members.items(), key=lambda kv: -kv[1])
        )
        x, y, z = cluster.mean.tolist()
        print(
            f"cluster {number}: weight {cluster.weight:.4g}, mean ({x:.3f}, {y:.3f}, {z:.3f}) m, "
            f"{len(cluster.weights)} components, deviation {cluster.deviation:.3f} m; "
            f"members: {members}"
        )
    return 0


def plot_command(args: argparse.Namespace) -> int:
    """Write a top-view figure of the memory; return the exit code."""
    from groundsym.plotting import plot_memory
    from groundsym.store import open_memory

    ontology = _ontology(args)
    with open_memory(args.memory) as memory:
        path = plot_memory(
            memory.memory,
            args.output,
            classes=args.classes,
            kind=args.kind,
            method=args.method,
            clusters=args.clusters,
            max_deviation=args.max_deviation,
            ontology=ontology,
            title=args.title,
        )
    print(f"wrote {path}")
    return 0
