"""What the planner cannot take and no compiler can turn into something it can."""

from __future__ import annotations

from groundsym.errors import SourceError
from groundsym.files import source_line

from ..ast import Domain, Position, Problem


class UnsupportedFeatureError(SourceError):
    """A domain or problem uses what the planner cannot take and cannot be compiled away."""


def refuse(tree: Domain | Problem, message: str, pos: Position) -> UnsupportedFeatureError:
    """Return the error for message at pos in tree's file (no location when pos is unknown)."""
    if pos.line <= 0:
        return UnsupportedFeatureError(message, tree.path)
    return UnsupportedFeatureError(
        message, tree.path, pos.line, pos.column, source_line(tree.source, pos.line)
    )
