"""What groundsym takes of PDDL: STRIPS, typing, ADL, derived predicates and action costs.

Anything else is refused with one message, at the ``:requirements`` entry that asks for it
or, when no entry does, at the first construct that needs it (``:durative-action``,
``oneof``, ``decrease``, ``<``, ...). ``:fluents`` and ``:numeric-fluents`` are taken
while the numbers are action costs only (``(increase (total-cost) ...)``, a numeric
``:init``, a metric); the first other use of a number is refused.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

from groundsym.errors import SourceError
from groundsym.files import source_line


class UnsupportedFeatureError(SourceError):
    """A domain or problem uses what the planner cannot take and cannot be compiled away."""


#: The one sentence that says what groundsym supports.
SUPPORTED = "groundsym supports STRIPS, typing, ADL, derived predicates and action costs"

#: Requirements taken while their numbers are action costs only.
NUMERIC_REQUIREMENTS = (":fluents", ":numeric-fluents")

#: Requirements refused wherever they are declared.
UNSUPPORTED_REQUIREMENTS = (
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":timed-initial-fluents",
    ":preferences",
    ":constraints",
    ":domain-axioms",
    ":safety-constraints",
    ":open-world",
    ":true-negation",
    ":expression-evaluation",
    ":ucpop",
    ":non-deterministic",
    ":probabilistic-effects",
)

# The constructs that need a refused requirement; none of them parses, so the first one
# at or before a syntax error is what the parser stopped at.
_CONSTRUCTS: tuple[tuple[re.Pattern[str], str, bool], ...] = tuple(
    (re.compile(pattern, re.IGNORECASE), requirement, near)
    for pattern, requirement, near in (
        (r"\(\s*(:durative-action)\b", ":durative-actions", False),
        (r"\(\s*(:constraints)\b", ":constraints", False),
        (r"\(\s*(preference)\b", ":preferences", False),
        (r"\(\s*(oneof)\b", ":non-deterministic", False),
        (r"\(\s*(probabilistic)\b", ":probabilistic-effects", False),
        (r"\(\s*(assign|decrease|scale-up|scale-down)\b", ":numeric-fluents", False),
        (r"\(\s*(<=|>=|<|>)", ":numeric-fluents", False),
        (r"\(\s*at\s+([0-9.]+)", ":timed-initial-literals", False),
        # a numeric comparison; (= (f) 1) in :init parses, so only where the parser stopped
        (r"\(\s*(=)\s*\(", ":numeric-fluents", True),
    )
)
_REQUIREMENTS = re.compile(r"\(\s*:requirements\b([^()]*)\)", re.IGNORECASE)
_WORD = re.compile(r":[a-z][a-z0-9_\-]*", re.IGNORECASE)


def _blank_comments(text: str) -> str:
    """text with every comment replaced by spaces (offsets kept)."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m.group(0)), text)


def _line_column(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def declared(text: str) -> Iterator[tuple[str, int, int]]:
    """Yield (requirement, line, column) of each entry of text's ``:requirements``."""
    plain = _blank_comments(text)
    for section in _REQUIREMENTS.finditer(plain):
        for word in _WORD.finditer(plain, section.start(1), section.end(1)):
            yield (word.group(0).lower(), *_line_column(plain, word.start()))


def refusal(
    requirement: str, line: int, column: int, text: str, path: str | None, *, construct: str = ""
) -> UnsupportedFeatureError:
    """Return the error for requirement, found at line:column of text (construct: what needs it)."""
    where = {r: at for r, at, _ in declared(text)}
    if requirement in NUMERIC_REQUIREMENTS:
        for r in NUMERIC_REQUIREMENTS:
            if r in where:
                requirement = r
                break
    said = [f"line {where[requirement]}"] if requirement in where else []
    if construct and construct.rstrip("s") != requirement.rstrip("s"):
        said.append(f"here: {construct!r}")
    what = f"{requirement!r}" + (f" ({'; '.join(said)})" if said else "")
    return UnsupportedFeatureError(
        f"{SUPPORTED}; {what} is not supported", path, line, column, source_line(text, line)
    )


def check_requirements(text: str, path: str | None) -> None:
    """Raise UnsupportedFeatureError at the first requirement of text groundsym refuses."""
    for requirement, line, column in declared(text):
        if requirement in UNSUPPORTED_REQUIREMENTS:
            raise refusal(requirement, line, column, text, path)


def _first(pattern: re.Pattern[str], near: bool, plain: str, offset: int) -> re.Match[str] | None:
    """The first match starting at or before offset (with near: one reaching offset)."""
    for match in pattern.finditer(plain):
        if match.start() > offset:
            return None
        if not near or match.end() >= offset:
            return match
    return None


def construct_before(text: str, line: int, column: int) -> tuple[str, str, int, int] | None:
    """Return (requirement, construct, line, column) of the first refused construct up to there."""
    plain = _blank_comments(text)
    lines = plain.splitlines(keepends=True)
    offset = sum(len(x) for x in lines[: max(line - 1, 0)]) + max(column - 1, 0)
    best: tuple[int, str, str] | None = None
    for pattern, requirement, near in _CONSTRUCTS:
        match = _first(pattern, near, plain, offset)
        if match is not None and (best is None or match.start(1) < best[0]):
            best = (match.start(1), requirement, match.group(1).lower())
    if best is None:
        return None
    at, requirement, construct = best
    return (requirement, construct, *_line_column(plain, at))
