"""What the planner cannot take and no compiler can turn into something it can."""

from __future__ import annotations

from groundsym.files import source_line

from ..ast import Domain, Position, Problem
from ..fragment import UnsupportedFeatureError

__all__ = ["UnsupportedFeatureError", "refuse"]


def refuse(tree: Domain | Problem, message: str, pos: Position) -> UnsupportedFeatureError:
    """Return the error for message at pos in tree's file (no location when pos is unknown)."""
    if pos.line <= 0:
        return UnsupportedFeatureError(message, tree.path)
    return UnsupportedFeatureError(
        message, tree.path, pos.line, pos.column, source_line(tree.source, pos.line)
    )
