"""Argument types shared by the subcommands."""

from __future__ import annotations

import argparse


def seed(text: str) -> int:
    """Return a random seed given on the command line: a whole number ≥ 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number ≥ 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is a whole number ≥ 0, got {value}")
    return value
