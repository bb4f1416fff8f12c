"""Argument types and checks shared by the subcommands."""

from __future__ import annotations

import argparse
from pathlib import Path

from groundsym.errors import InputError


def seed(text: str) -> int:
    """Return a random seed given on the command line: a whole number ≥ 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number ≥ 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is a whole number ≥ 0, got {value}")
    return value


def check_scene(scene: str | None) -> None:
    """Raise InputError when a scene file was named but does not exist or is a folder."""
    if scene is None:
        return
    if Path(scene).is_dir():
        raise InputError(
            f"--scene {scene}: is a folder; give a scene file (TOML), such as "
            "sim/scenes/default/kitchen.toml"
        )
    if not Path(scene).is_file():
        raise InputError(f"--scene {scene}: no such file")
