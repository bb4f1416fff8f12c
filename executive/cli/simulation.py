"""Subcommands of the simulation stage."""

from __future__ import annotations

from typing import Any


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    del subparsers
