"""Nesting depth of bracketed text, measured before a parser recurses into it.

Python's parsers and the tree walks after them recurse once a level, so a file of
100,000 opening brackets would end in a RecursionError. Every reader of PDDL, JSON or TOML
measures the nesting first (one vectorised pass over the text, in chunks so that memory
stays bounded) and refuses a file nested deeper than its format's bound with a located
error. Comments (PDDL, TOML) and strings (JSON, TOML) are blanked out first, keeping every offset.
"""

from __future__ import annotations

import re

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Final


__all__ = [
    "MAX_JSON_DEPTH",
    "MAX_PDDL_DEPTH",
    "MAX_TOML_DEPTH",
    "first_too_deep",
    "json_too_deep",
    "line_and_column",
    "pddl_too_deep",
    "toml_too_deep",
]

#: Deepest PDDL nesting read (parentheses): far beyond any hand-written domain or
#: problem, and well inside what the checks, the compilers and the planner recurse through.
MAX_PDDL_DEPTH: Final = 200

#: Deepest JSON nesting read (arrays and objects): groundsym's files need at most four.
MAX_JSON_DEPTH: Final = 100

#: Deepest TOML nesting read (arrays and inline tables): scenes and ontologies need three.
MAX_TOML_DEPTH: Final = 50

#: Characters measured at a time (a chunk costs 12 bytes a character while measured).
_CHUNK: Final = 1 << 20

#: Below this many brackets the depth is measured by a loop over them, not with numpy,
#: whose import alone costs more than the loop (a PDDL domain has a few thousand).
_LOOP_BELOW: Final = 200_000

_PDDL_COMMENT = re.compile(r";[^\n]*")
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
# TOML strings (multi-line first) and comments, leftmost first: a '#' in a string is text
_TOML_QUOTED = re.compile(
    r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*'
)


def _blank(match: re.Match[str]) -> str:
    return " " * len(match.group())


def first_too_deep(
    text: str,
    opening: str,
    closing: str,
    limit: int,
    *,
    chunk: int = _CHUNK,
    loop_below: int = _LOOP_BELOW,
) -> int | None:
    """Return the offset of the first opening bracket nested deeper than limit, or None.

    A closing bracket without its opening one does not lower the depth below zero. Texts
    with fewer than loop_below opening brackets are measured by a loop over the brackets;
    longer ones with numpy, chunk characters at a time.
    """
    openings = sum(text.count(c) for c in opening)
    if openings <= limit:
        return None  # cannot be that deep: the common case costs one count a bracket
    if openings < loop_below:
        return _first_too_deep_loop(text, opening, closing, limit)
    import numpy as np  # here: only very long texts get this far, and start-up stays quick

    opens = [ord(c) for c in opening]
    closes = [ord(c) for c in closing]
    depth = 0
    for begin in range(0, len(text), chunk):
        codes = np.frombuffer(text[begin : begin + chunk].encode("utf-32-le"), dtype="<u4")
        step = np.zeros(codes.shape, dtype=np.int64)
        for code in opens:
            step[codes == code] = 1
        for code in closes:
            step[codes == code] = -1
        running = depth + np.cumsum(step)
        # the depth clamped at zero: the running sum less its lowest point so far below 0
        levels = running - np.minimum(np.minimum.accumulate(running), 0)
        over = np.flatnonzero(levels > limit)
        if over.size:
            return begin + int(over[0])
        depth = int(levels[-1])
    return None


def _first_too_deep_loop(text: str, opening: str, closing: str, limit: int) -> int | None:
    depth = 0
    for match in re.finditer(f"[{re.escape(opening + closing)}]", text):
        if match.group() in opening:
            depth += 1
            if depth > limit:
                return match.start()
        elif depth:
            depth -= 1
    return None


def pddl_too_deep(text: str, limit: int = MAX_PDDL_DEPTH) -> int | None:
    """Return the offset of the first '(' of text nested deeper than limit, comments aside."""
    if text.count("(") <= limit:
        return None
    return first_too_deep(_PDDL_COMMENT.sub(_blank, text), "(", ")", limit)


def json_too_deep(text: str, limit: int = MAX_JSON_DEPTH) -> int | None:
    """Return the offset of the first '[' or '{' of text nested deeper than limit, strings aside."""
    if text.count("[") + text.count("{") <= limit:
        return None
    return first_too_deep(_JSON_STRING.sub(_blank, text), "[{", "]}", limit)


def toml_too_deep(text: str, limit: int = MAX_TOML_DEPTH) -> int | None:
    """Return the offset of the first '[' or '{' of text nested deeper than limit, else None.

    Strings and comments are left aside.
    """
    if text.count("[") + text.count("{") <= limit:
        return None
    return first_too_deep(_TOML_QUOTED.sub(_blank, text), "[{", "]}", limit)


def line_and_column(text: str, offset: int) -> tuple[int, int]:
    """Return the 1-based (line, column) of offset in text."""
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return line, column
