"""The ``groundsym explore`` subcommand: fill the spatial memory by demonstrations."""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path
from typing import Any

from groundsym.errors import InputError

from .arguments import check_scene, seed


def register_explore(subparsers: Any) -> None:
    """Add the ``explore`` subcommand to the groundsym parser."""
    p = subparsers.add_parser(
        "explore",
        help="demonstrate chores in the simulated kitchen and fill the spatial memory",
        description=(
            "A scripted operator commands the robot through breakfast, tidying and putting "
            "the shopping away; the robot records every pick, put-down and sighting "
            "(sim/operator.py documents the operator's placement policy) and adds them "
            "to the long-term memory, created if missing."
        ),
    )
    p.add_argument("--episodes", type=int, default=1, metavar="N", help="episodes (default 1)")
    p.add_argument("--memory", required=True, metavar="M.db", help="long-term memory file")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument(
        "--observations", metavar="OUT.jsonl", help="also write the observations as JSON Lines"
    )
    p.add_argument("--scene", metavar="FILE", help="kitchen scene file (default: the shipped one)")
    p.add_argument("--gui", action="store_true", help="show the PyBullet window")
    p.set_defaults(handler=explore_command)


def explore_command(args: argparse.Namespace) -> int:
    """Run the demonstrations, write the observations, add them to the memory."""
    if args.episodes < 1:
        raise InputError(f"--episodes must be at least 1, got {args.episodes}")
    for option, value in (("--memory", args.memory), ("--observations", args.observations)):
        if value is not None:
            folder = Path(value).parent
            if not folder.exists():
                raise InputError(
                    f"{option} {value}: the folder {folder} does not exist; create it first"
                )
    check_scene(args.scene)

    import numpy as np

    from groundsym.store import open_memory, write_observations
    from sim.kitchen import Kitchen
    from sim.operator import Recorder, explore

    if Path(args.memory).exists():
        # Refuse a file that is not a memory before spending minutes on demonstrations.
        open_memory(args.memory).close()
    # The operator draws from its own stream, apart from the kitchen's ([S, 1..3]).
    rng = np.random.default_rng([args.seed, 11])
    records: list[Recorder] = []
    with Kitchen(args.scene, seed=args.seed, gui=args.gui) as kitchen:
        observations = explore(kitchen, args.episodes, rng, progress=lambda _, r: records.append(r))
    done, failed = len(records[-1].done), len(records[-1].failed)
    with open_memory(args.memory, create=True) as memory:
        added = memory.add(observations)
    if args.observations is not None:
        try:
            write_observations(args.observations, observations)
        except OSError as exc:
            raise InputError(f"{args.observations}: cannot write: {exc.strerror or exc}") from None
    counts = Counter(o.action for o in observations)
    print(
        f"{args.episodes} episode{'s' if args.episodes != 1 else ''}: {added} observations "
        f"({counts['pickup']} pickup, {counts['putdown']} putdown, {counts['seen']} seen) "
        f"added to {args.memory}; the robot carried out {done} of {done + failed} commands"
    )
    return 0
