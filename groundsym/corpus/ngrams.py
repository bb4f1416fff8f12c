"""Lines and tokens of the Google Books syntactic n-grams, and the prepositional pattern (7).

A line is ``head_word TAB syntactic-ngram TAB total_count TAB year,count TAB ...``; the
n-gram is space-separated tokens ``word/POS/deplabel/headindex`` (split from the right,
since a word may contain ``/``; the head index is 1-based inside the fragment, 0 for the
root). Everything here works on bytes, as read from the files; words are compared in
ASCII lower case.

Pattern (7) of the paper: once the functional markers (dependency labels ``det``,
``predet``, ``poss``, ``possessive``) are dropped, the fragment is exactly three tokens
``X/NN/•/•  p/•/prep/•  Y/NN/•/•``: POS exactly ``NN`` on the first and third token (or
``NNS`` when plurals are admitted) and the label exactly ``prep`` on the middle one.
"""

from __future__ import annotations

from dataclasses import dataclass

from groundsym.knowledge import MAX_COUNT_DIGITS

__all__ = [
    "MARKER_LABELS",
    "LineFormatError",
    "PatternMatch",
    "Token",
    "line_weight",
    "match_pattern",
    "parse_line",
    "parse_token",
]

#: Dependency labels of functional markers, dropped before matching pattern (7).
MARKER_LABELS: frozenset[bytes] = frozenset({b"det", b"predet", b"poss", b"possessive"})

NOUN = b"NN"
PLURAL_NOUN = b"NNS"
PREP = b"prep"


class LineFormatError(ValueError):
    """A corpus line does not follow the documented format (the message says how)."""


@dataclass(frozen=True, slots=True)
class Token:
    """One node of a syntactic n-gram: word, POS tag, dependency label, head index."""

    word: bytes
    pos: bytes
    label: bytes
    head: int


@dataclass(frozen=True, slots=True)
class PatternMatch:
    """The three content tokens of a line that matches pattern (7), words in lower case."""

    first: bytes
    first_pos: bytes
    preposition: bytes
    third: bytes
    third_pos: bytes


def _check_count(count: bytes, what: str) -> None:
    if len(count) > MAX_COUNT_DIGITS:
        shown = count[:24].decode("ascii") + ("..." if len(count) > 24 else "")
        raise LineFormatError(
            f"{what} {shown} is beyond any corpus (expected below 10^{MAX_COUNT_DIGITS})"
        )


def parse_token(text: bytes) -> Token:
    """Return the Token of ``word/POS/label/head`` (split from the right; word may hold '/')."""
    parts = text.rsplit(b"/", 3)
    if len(parts) != 4 or not parts[0]:
        raise LineFormatError(
            f"expected a token word/POS/label/head, found {text.decode('utf-8', 'replace')!r}"
        )
    word, pos, label, head = parts
    if not head.isdigit():
        raise LineFormatError(
            f"expected a head index (a number) at the end of the token "
            f"{text.decode('utf-8', 'replace')!r}, found {head.decode('utf-8', 'replace')!r}"
        )
    return Token(word, pos, label, int(head))


def parse_line(line: bytes) -> tuple[list[Token], int, list[bytes]]:
    """Return (tokens, total_count, year fields) of one corpus line, or raise LineFormatError."""
    fields = line.rstrip(b"\r\n").split(b"\t")
    if len(fields) < 3:
        raise LineFormatError(
            f"expected at least 3 tab-separated fields (head word, n-gram, count), "
            f"found {len(fields)}"
        )
    count = fields[2]
    if not count.isdigit():
        raise LineFormatError(
            f"expected an integer count in the third field, "
            f"found {count.decode('utf-8', 'replace')!r}"
        )
    _check_count(count, "count")
    tokens = [parse_token(t) for t in fields[1].split(b" ")]
    return tokens, int(count), fields[3:]


def line_weight(total: int, years: list[bytes], span: tuple[int, int] | None) -> int:
    """Return the count of a line: total, or the sum of its year entries inside span."""
    if span is None:
        return total
    low, high = span
    weight = 0
    for entry in years:
        year, sep, n = entry.partition(b",")
        if not sep or not year.isdigit() or not n.isdigit():
            raise LineFormatError(
                f"expected a year entry year,count, found {entry.decode('utf-8', 'replace')!r}"
            )
        _check_count(n, f"count of year {year.decode('ascii')}")
        if low <= int(year) <= high:
            weight += int(n)
    return weight


def match_pattern(tokens: list[Token], plurals: bool = False) -> PatternMatch | None:
    """Return the PatternMatch of tokens when they fit pattern (7), else None."""
    content = [t for t in tokens if t.label not in MARKER_LABELS]
    if len(content) != 3:
        return None
    first, middle, third = content
    nouns = (NOUN, PLURAL_NOUN) if plurals else (NOUN,)
    if first.pos not in nouns or third.pos not in nouns or middle.label != PREP:
        return None
    return PatternMatch(
        first.word.lower(), first.pos, middle.word.lower(), third.word.lower(), third.pos
    )
