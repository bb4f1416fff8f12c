"""Subcommands of the simulation stage: ``groundsym sim render|places|generate``, ``explore``.

``sim render`` draws the kitchen (the shipped one or ``--scene FILE``) as a PNG picture;
``sim places`` writes each place's true volume (the answers of a scripted teacher);
``sim generate`` writes a kitchen drawn from a seed (:mod:`sim.generate`);
``explore`` (in :mod:`executive.cli.explore`) fills the spatial memory by demonstrations.
PyBullet is imported only inside the handlers.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from groundsym.errors import InputError

from .arguments import check_scene, seed
from .explore import register_explore


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    sim = subparsers.add_parser(
        "sim",
        help="the simulated kitchen: draw it, write its places' true volumes",
        description="Commands about the PyBullet kitchen itself.",
    )
    commands = sim.add_subparsers(dest="sim_command", metavar="SIMCOMMAND")
    sim.set_defaults(handler=lambda args: _missing(sim))
    render = commands.add_parser(
        "render",
        help="draw the kitchen as a PNG picture",
        description=(
            "Load the kitchen (objects laid out from --seed, doors closed unless --open) and "
            "draw it from the room's open side."
        ),
    )
    render.add_argument("--scene", metavar="FILE", help="scene file (default: the shipped one)")
    render.add_argument("--seed", type=seed, default=0, metavar="S", help="layout seed (default 0)")
    render.add_argument(
        "-o", "--output", default="kitchen.png", metavar="PNG", help="picture to write"
    )
    render.add_argument("--width", type=int, default=1024, metavar="PX", help="default 1024")
    render.add_argument("--height", type=int, default=640, metavar="PX", help="default 640")
    render.add_argument("--open", action="store_true", help="open every door and drawer first")
    render.add_argument("--gui", action="store_true", help="show the PyBullet window too")
    render.set_defaults(handler=render_command)
    places = commands.add_parser(
        "places",
        help="write each place's true volume as JSON (for symbols confirm --oracle)",
        description=(
            "Write the simulator's ground truth of where each place is, as "
            '{"fridge": {"min": [x, y, z], "max": [x, y, z]}, ...} (metres, world frame): '
            "what `groundsym symbols confirm --oracle FILE` answers from. It is for "
            "evaluation and scripted teachers; the executive never reads it."
        ),
    )
    places.add_argument("--scene", metavar="FILE", help="scene file (default: the shipped one)")
    places.add_argument(
        "-o", "--output", default="places.json", metavar="JSON", help="file to write"
    )
    places.set_defaults(handler=places_command)
    generate = commands.add_parser(
        "generate",
        help="write a kitchen drawn from a seed as a scene file",
        description=(
            "Draw a kitchen from --seed (room, units along the walls turned to face the room, "
            "real sizes, a drawer and a second shelf where the seed wants them, the shipped "
            "kitchen's objects and homes), check that the simulator lays every place out "
            "within reach, and write it as a scene file (see sim/generate.py)."
        ),
    )
    generate.add_argument("--seed", type=seed, required=True, metavar="N", help="kitchen seed")
    generate.add_argument(
        "-o", "--output", default="scene.toml", metavar="TOML", help="scene file to write"
    )
    generate.set_defaults(handler=generate_command)

    # Demonstrations: `groundsym explore` lives in its own module.
    register_explore(subparsers)


def _missing(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def render_command(args: argparse.Namespace) -> int:
    """Render the kitchen to a PNG file."""
    if not (16 <= args.width <= 4096 and 16 <= args.height <= 4096):
        raise InputError(
            f"--width and --height must be 16–4096 pixels, got {args.width}×{args.height}"
        )
    output = Path(args.output)
    if not output.parent.is_dir() and str(output.parent):
        raise InputError(
            f"-o {args.output}: the folder {output.parent} does not exist; create it first"
        )
    check_scene(args.scene)

    from sim.kitchen import Kitchen
    from sim.render import render_kitchen

    with Kitchen(args.scene, seed=args.seed, gui=args.gui) as kitchen:
        if args.open:
            kitchen.open_all()
        render_kitchen(kitchen, output, args.width, args.height)
    print(f"wrote {output} ({args.width}×{args.height})")
    return 0


def places_command(args: argparse.Namespace) -> int:
    """Write the true volume of every place of the kitchen as JSON."""
    import json

    from groundsym.files import write_text_atomic

    output = Path(args.output)
    check_scene(args.scene)
    from sim.kitchen import Kitchen

    with Kitchen(args.scene, seed=0) as kitchen:
        boxes = kitchen.truth.places
    data = {
        name: {"min": box.lo.tolist(), "max": box.hi.tolist()}
        for name, box in sorted(boxes.items())
    }
    write_text_atomic(output, json.dumps(data, indent=2) + "\n")
    print(f"wrote {output}: {len(data)} places ({', '.join(data)})")
    return 0


def generate_command(args: argparse.Namespace) -> int:
    """Write the kitchen of a seed as a scene file."""
    from groundsym.files import write_text_atomic

    output = Path(args.output)
    if output.is_dir():
        raise InputError(f"-o {args.output}: is a folder; give the scene file to write")
    if not output.parent.is_dir() and str(output.parent):
        raise InputError(
            f"-o {args.output}: the folder {output.parent} does not exist; create it first"
        )
    from sim.generate import generate_scene
    from sim.scene import parse_scene

    text = generate_scene(args.seed)
    scene = parse_scene(text, output)
    write_text_atomic(output, text)
    places = ", ".join(scene.places())
    print(f"wrote {output}: kitchen {scene.name}, {len(scene.furniture)} pieces ({places})")
    return 0
