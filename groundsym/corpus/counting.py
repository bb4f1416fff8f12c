"""Counting prepositional contexts of objects and locations in syntactic n-gram files.

For every line matching pattern (7) (see :mod:`groundsym.corpus.ngrams`) with weight w
(its total count, or the sum of its year entries inside a span of years):

- N_obj += w when the first word is one of obj's surface words (any NN third token);
- N_obj,loc += w when, in addition, the third word is one of loc's surface words;
- the preposition (middle word, lower case) of every matching line whose third word is a
  location's surface word is tallied for that location (whatever the first word), and for
  the object-location pair when the first word is an object.

Candidates: a scanner (a regular expression with the literal prefix ``NN/`` and
look-behinds) finds every surface word of interest right before ``/NN/`` (``/NNS/`` for a
plural, when plurals are admitted); of the lines it finds, those holding a ``/prep/`` label
are the candidates (a superset of the matching lines). Any other line cannot match the
pattern, so it is counted in ``lines`` but never parsed: malformed lines are detected (and
counted, the first few reported as ``file:line``) among the candidate lines; with
``CountSpec(every_line=True)`` (``--check-every-line``) every line is a candidate and every
malformed line is counted.

The file is inflated in a second thread while the blocks before it are scanned (ISA-L
lets go of the GIL), so on two cores a count takes about the time of its scanning.

The fast path: the candidate lines of a block are joined and one full-line expression
(compiled once per file) takes, with ``findall``, every well-formed line of the exact
pattern-(7) shape (markers interleaved anywhere, words without '/', a total count of at
most MAX_COUNT_DIGITS digits, trailing ``\r`` allowed), giving (the first word when it
is an object word, its POS, the preposition, the third word when it is a location word,
its POS, the total count, the year fields). Weights are summed per distinct such key over
the whole file, and only then are words lower-cased and mapped to symbols. With years,
the year fields of a line that names an object or a location are checked by one
expression and the entries inside the span summed by another. A candidate line the
expression does not take (malformed, another shape, a word holding '/', ...) gets the
exact check, a split-and-parse of the line as :func:`count_file_reference` does it. A line
the expression takes counts the same whether or not it is a candidate, so when more than
``WHOLE_SHARE`` of a block's lines were taken, the next block goes through the expression
whole, without the scanner; its other lines get the exact check only when candidates.
:func:`count_file_reference` parses every line, the slow and plain version of the same
count, and the tests hold them equal.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from groundsym.corpus.ngrams import (
    MARKER_LABELS,
    NOUN,
    PLURAL_NOUN,
    PREP,
    LineFormatError,
    line_weight,
    match_pattern,
    parse_line,
)
from groundsym.corpus.reader import READ_SIZE, Block, iter_blocks, iter_blocks_ahead
from groundsym.errors import CorpusError, InputError
from groundsym.knowledge import (
    CHECKED_CANDIDATES,
    CHECKED_EVERY_LINE,
    MAX_COUNT_DIGITS,
    KnowledgeBase,
    Source,
)

__all__ = [
    "MAX_EXAMPLES",
    "WHOLE_SHARE",
    "CountSpec",
    "CountSpecError",
    "Tally",
    "count_file",
    "count_file_reference",
    "count_files",
    "parse_synonyms",
    "parse_years",
]

#: How many malformed lines are kept as ``file:line: reason`` examples.
MAX_EXAMPLES = 5

#: Above this share of a block's lines taken by the fast expression, the next block goes
#: through it whole (the candidates are so many that finding them costs more than it saves).
WHOLE_SHARE = 0.5

Progress = Callable[[int], None]


class CountSpecError(InputError, ValueError):
    """The objects, locations, synonyms, plurals or years asked for are not valid."""


def _word(text: str, what: str) -> bytes:
    word = text.strip()
    if not word or any(c in word for c in " \t\n\r"):
        raise CountSpecError(f"expected {what} to be one word without spaces or tabs, got {text!r}")
    return word.encode("utf-8").lower()


@dataclass(frozen=True, slots=True)
class CountSpec:
    """What to count: the object and location symbols with their surface words, and the years.

    ``object_words`` / ``location_words`` map a lower-case surface word (bytes, as in the
    files) to its symbol; ``plural_objects`` / ``plural_locations`` do the same for words
    tagged ``NNS``, which are admitted only when a plural map was given. ``years`` is an
    inclusive (from, to) span or None for the total count. ``every_line`` makes every line
    a candidate (slower): then every malformed line of a file is counted and reported.
    """

    objects: tuple[str, ...]
    locations: Mapping[str, tuple[str, ...]]
    object_words: Mapping[bytes, str]
    location_words: Mapping[bytes, str]
    plural_objects: Mapping[bytes, str] = field(default_factory=dict)
    plural_locations: Mapping[bytes, str] = field(default_factory=dict)
    years: tuple[int, int] | None = None
    every_line: bool = False

    def __post_init__(self) -> None:
        if not self.objects:
            raise CountSpecError("expected at least one object to count, got none")
        if not self.locations:
            raise CountSpecError("expected at least one location to count, got none")
        if self.years is not None and self.years[0] > self.years[1]:
            raise CountSpecError(
                f"expected a span of years FROM-TO with FROM <= TO, got {self.years[0]}-"
                f"{self.years[1]}"
            )

    @classmethod
    def build(
        cls,
        objects: Sequence[str],
        locations: Sequence[str] | Mapping[str, Sequence[str]],
        synonyms: Mapping[str, str] | None = None,
        plurals: Mapping[str, str] | None = None,
        years: tuple[int, int] | None = None,
        object_words: Mapping[str, Sequence[str]] | None = None,
        every_line: bool = False,
    ) -> CountSpec:
        """Return the spec of objects and locations (each its own surface word), plus synonyms.

        A synonym maps a surface word to an object or a location (``refrigerator`` ->
        ``fridge``); a plural maps an NNS surface word to a singular surface word or symbol
        (``cups`` -> ``cup``) and admits NNS tokens.
        """
        objs = tuple(dict.fromkeys(o.strip() for o in objects))
        loc_map: dict[str, list[str]] = (
            {k.strip(): list(v) for k, v in locations.items()}
            if isinstance(locations, Mapping)
            else {loc.strip(): [loc.strip()] for loc in locations}
        )
        for name in (*objs, *loc_map):
            _word(name, "a symbol")
        obj_words: dict[bytes, str] = {}
        loc_words: dict[bytes, str] = {}
        surface_objs: dict[str, list[str]] = {o: [o] for o in objs}
        for obj, ws in (object_words or {}).items():
            if obj not in surface_objs:
                raise CountSpecError(f"object_words names {obj!r}, which is not an object")
            surface_objs[obj] = list(dict.fromkeys([obj, *ws]))

        def add(table: dict[bytes, str], word: bytes, symbol: str, kind: str) -> None:
            old = table.get(word)
            if old is not None and old != symbol:
                raise CountSpecError(
                    f"the surface word {word.decode()!r} is given to two {kind}s, {old!r} and "
                    f"{symbol!r}; give each word to one {kind}"
                )
            table[word] = symbol

        for obj, ws in surface_objs.items():
            for text in ws:
                add(obj_words, _word(text, "an object word"), obj, "object")
        for loc, ws in loc_map.items():
            for text in [loc, *ws]:
                add(loc_words, _word(text, "a location word"), loc, "location")
        for word, target in (synonyms or {}).items():
            surface, t = _word(word, "a synonym"), target.strip()
            if t not in surface_objs and t not in loc_map:
                raise CountSpecError(
                    f"the synonym {word}={target} names {target!r}, which is neither an object "
                    f"({', '.join(objs)}) nor a location ({', '.join(loc_map)})"
                )
            if t in surface_objs:
                add(obj_words, surface, t, "object")
                surface_objs[t].append(word.strip())
            if t in loc_map:
                add(loc_words, surface, t, "location")
                loc_map[t].append(word.strip())
        plural_objs: dict[bytes, str] = {}
        plural_locs: dict[bytes, str] = {}
        for plural, singular in (plurals or {}).items():
            p, s = _word(plural, "a plural"), _word(singular, "a singular word")
            found = False
            if s in obj_words:
                add(plural_objs, p, obj_words[s], "object")
                found = True
            if s in loc_words:
                add(plural_locs, p, loc_words[s], "location")
                found = True
            if not found:
                raise CountSpecError(
                    f"the plural {plural}={singular} names {singular!r}, which is not a surface "
                    f"word of an object or a location"
                )
        return cls(
            objects=objs,
            locations={k: tuple(dict.fromkeys([k, *v])) for k, v in loc_map.items()},
            object_words=obj_words,
            location_words=loc_words,
            plural_objects=plural_objs,
            plural_locations=plural_locs,
            years=years,
            every_line=every_line,
        )

    @property
    def admits_plurals(self) -> bool:
        """Return whether NNS tokens are admitted (a plural map was given)."""
        return bool(self.plural_objects or self.plural_locations)

    def surface_objects(self) -> dict[str, tuple[str, ...]]:
        """Return every object's surface words (str), the object name first."""
        out: dict[str, list[str]] = {o: [o] for o in self.objects}
        for w, o in self.object_words.items():
            text = w.decode("utf-8")
            if text not in out[o]:
                out[o].append(text)
        return {o: tuple(ws) for o, ws in out.items()}

    def scanner(self) -> re.Pattern[bytes]:
        """Return the regular expression that finds candidate lines in a whole buffer.

        It matches ``NN/`` (or ``NNS/``) right after any surface word of interest (ASCII
        case-insensitive), then the rest of the field (the n-gram's other words): the
        literal prefix makes the scan fast, a look-behind on the words' last three letters
        rejects most nouns, and look-behinds grouped by word length (a look-behind must
        have a fixed width) check the word.
        """
        if self.every_line:
            return re.compile(b"(?m)^[^\n]*")  # every line
        words = set(self.object_words) | set(self.location_words)
        plural = set(self.plural_objects) | set(self.plural_locations)
        singular = _last_letters(words, b"/NN/") + _lookbehinds(words, b"/NN/")
        if not plural:
            return re.compile(b"NN/" + singular + b"[^\t\n]*")
        plural_part = _last_letters(plural, b"/NNS/") + _lookbehinds(plural, b"/NNS/")
        return re.compile(b"NN(?:/" + singular + b"|S/" + plural_part + b")[^\t\n]*")


def _last_letters(words: Iterable[bytes], suffix: bytes) -> bytes:
    # A look-behind on the words' last three letters (fewer when a word is shorter), each
    # a set of bytes, rejects most nouns at once.
    width = min(3, *(len(w) for w in words))
    sets = b""
    for k in range(width, 0, -1):
        letters = sorted({w[-k : len(w) - k + 1] for w in words})
        sets += b"[" + b"".join(re.escape(c) for c in letters) + b"]"
    return b"(?<=(?i:" + sets + b")" + re.escape(suffix) + b")"


def _lookbehinds(words: Iterable[bytes], suffix: bytes) -> bytes:
    by_length: dict[int, list[bytes]] = {}
    for w in sorted(words):
        by_length.setdefault(len(w), []).append(re.escape(w))
    branches = [
        b"(?<=(?i:" + b"|".join(ws) + b")" + re.escape(suffix) + b")"
        for _, ws in sorted(by_length.items())
    ]
    return b"(?:" + b"|".join(branches) + b")"


@dataclass(slots=True)
class Tally:
    """Integer counts of one or more files; merging tallies is exact and order-independent.

    ``pairs[(obj, loc)]`` = N_obj,loc; ``totals[obj]`` = N_obj; ``prepositions[loc][prep]``
    and ``pair_prepositions[(obj, loc)][prep]`` are weights of preposition words (bytes).
    ``lines`` counts every line; ``malformed`` counts the malformed lines among the lines
    checked: the candidate lines by default, every line with ``CountSpec(every_line=True)``.
    """

    pairs: dict[tuple[str, str], int] = field(default_factory=dict)
    totals: dict[str, int] = field(default_factory=dict)
    prepositions: dict[str, dict[bytes, int]] = field(default_factory=dict)
    pair_prepositions: dict[tuple[str, str], dict[bytes, int]] = field(default_factory=dict)
    lines: int = 0
    malformed: int = 0
    examples: list[str] = field(default_factory=list)
    sources: list[Source] = field(default_factory=list)

    def add_match(self, obj: str | None, loc: str | None, prep: bytes, weight: int) -> None:
        """Add one matching line of the given weight (obj/loc None when not of interest)."""
        if obj is not None:
            self.totals[obj] = self.totals.get(obj, 0) + weight
        if loc is not None:
            preps = self.prepositions.setdefault(loc, {})
            preps[prep] = preps.get(prep, 0) + weight
            if obj is not None:
                key = (obj, loc)
                self.pairs[key] = self.pairs.get(key, 0) + weight
                pp = self.pair_prepositions.setdefault(key, {})
                pp[prep] = pp.get(prep, 0) + weight

    def add_malformed(self, where: str, reason: str) -> None:
        """Count one malformed line, keeping the first few as ``where: reason``."""
        self.malformed += 1
        if len(self.examples) < MAX_EXAMPLES:
            self.examples.append(f"{where}: {reason}")

    def merge(self, other: Tally) -> None:
        """Add other's counts to this tally (sources and examples appended in order)."""
        for key, n in other.pairs.items():
            self.pairs[key] = self.pairs.get(key, 0) + n
        for obj, n in other.totals.items():
            self.totals[obj] = self.totals.get(obj, 0) + n
        for loc, preps in other.prepositions.items():
            mine = self.prepositions.setdefault(loc, {})
            for p, n in preps.items():
                mine[p] = mine.get(p, 0) + n
        for key, preps in other.pair_prepositions.items():
            mine = self.pair_prepositions.setdefault(key, {})
            for p, n in preps.items():
                mine[p] = mine.get(p, 0) + n
        self.lines += other.lines
        self.malformed += other.malformed
        self.examples.extend(other.examples[: max(0, MAX_EXAMPLES - len(self.examples))])
        self.sources.extend(other.sources)

    def to_knowledge_base(self, spec: CountSpec) -> KnowledgeBase:
        """Return the knowledge base of these counts (eq. 5, eq. 6 and preposition shares).

        Its ``malformed_lines`` is this tally's ``malformed``, with ``malformed_checked``
        saying which lines were checked: the candidate lines, or every line when the spec
        has ``every_line``.
        """
        locs = tuple(spec.locations)
        counts = {o: {loc: self.pairs.get((o, loc), 0) for loc in locs} for o in spec.objects}
        totals = {o: self.totals.get(o, 0) for o in spec.objects}
        shares = {loc: _shares(self.prepositions[loc]) for loc in locs if loc in self.prepositions}
        pairs: dict[str, dict[str, dict[str, float]]] = {}
        for (obj, loc), preps in sorted(self.pair_prepositions.items()):
            pairs.setdefault(obj, {})[loc] = _shares(preps)
        return KnowledgeBase(
            objects=spec.objects,
            locations=dict(spec.locations),
            counts=counts,
            object_totals=totals,
            preposition_shares=shares,
            pair_preposition_shares=pairs,
            object_words=spec.surface_objects(),
            lines_read=self.lines,
            malformed_lines=self.malformed,
            malformed_checked=CHECKED_EVERY_LINE if spec.every_line else CHECKED_CANDIDATES,
            sources=tuple(self.sources),
        )


def _shares(weights: Mapping[bytes, int]) -> dict[str, float]:
    total = sum(weights.values())
    if total == 0:
        return {}
    ordered = sorted(weights.items(), key=lambda kv: (-kv[1], kv[0]))
    return {p.decode("utf-8", "replace"): n / total for p, n in ordered if n}


# -- counting one file ---------------------------------------------------------------------


def count_file(
    path: str | Path,
    spec: CountSpec,
    on_progress: Progress | None = None,
    read_size: int = READ_SIZE,
    whole_share: float = WHOLE_SHARE,
) -> Tally:
    """Return the Tally of one corpus file (gzip or plain), scanning whole buffers.

    The file is read and inflated in a thread of its own, ahead of the scanning
    (:func:`groundsym.corpus.reader.iter_blocks_ahead`). When the fast expression took
    more than whole_share of a block's lines, the next block goes through it whole,
    without the scanner (0: every block; above 1: none).
    Raises CorpusError on an unreadable file or a truncated or corrupt gzip stream.
    """
    scanner = spec.scanner()
    fast = _FastLines(spec)
    tally = Tally()
    name = str(path)
    lines = 0
    whole = whole_share <= 0
    for block in iter_blocks_ahead(path, on_progress, read_size):
        _refuse_binary(block, name, lines)
        before = lines
        lines, taken = _scan_block(block, scanner, fast, spec, tally, name, lines, whole)
        whole = whole_share <= 0 or taken > whole_share * (lines - before)
    fast.flush(spec, tally)
    tally.lines = lines
    tally.sources.append(Source(name, lines))
    return tally


def _refuse_binary(block: Block, name: str, base: int) -> None:
    """Raise CorpusError at the first NUL byte of the block: the file is not text."""
    nul = block.data.find(b"\x00", block.start, block.end)
    if nul >= 0:
        line = base + block.data.count(b"\n", block.start, nul) + 1
        raise CorpusError(
            f"{name}:{line}: binary data (a NUL byte) in a corpus file: expected lines of "
            "syntactic n-grams (gzip or text); is this the right file?"
        )


def _scan_block(
    block: Block,
    scanner: re.Pattern[bytes],
    fast: _FastLines,
    spec: CountSpec,
    tally: Tally,
    name: str,
    base: int,
    whole: bool,
) -> tuple[int, int]:
    """Count the candidate lines of one block; return (line count after it, lines taken).

    With ``whole`` (or every_line) every line of the block goes through the fast
    expression, else only the candidate lines the scanner finds. Lines taken are those the
    fast expression took.
    """
    data, start, end = block.data, block.start, block.end
    lines = base + _count_newlines(data, start, end)
    if end > start and data[end - 1] != 0x0A:
        lines += 1  # the last line of the file, without its newline
    if end == start:
        return lines, 0
    if whole or spec.every_line:
        stop = end - 1 if data[end - 1] == 0x0A else end

        def where(i: int) -> str:
            return f"{name}:{base + i + 1}"

        results = fast.pattern.findall(b"\n" + data[start:stop])
        check = None if spec.every_line else scanner
        return lines, fast.count(results, spec, tally, where, check)
    # Line numbers are needed only for malformed lines; the newlines are counted from the
    # last one reported, not from the block's start, so many bad lines stay linear.
    counted_to, counted = start, base
    starts: list[int] = []

    def where_found(i: int) -> str:
        nonlocal counted_to, counted
        counted += data.count(b"\n", counted_to, starts[i])
        counted_to = starts[i]
        return f"{name}:{counted + 1}"

    find, rfind = data.find, data.rfind
    found = [b""]  # joined, each candidate line follows a newline
    next_line = start
    for m in scanner.finditer(data, start, end):
        hit = m.start()
        if hit < next_line:
            continue  # another word of a line already found
        line_start = rfind(b"\n", start, hit) + 1 or start
        next_line = find(b"\n", m.end(), end) + 1 or end
        if find(b"/prep/", line_start, next_line) >= 0:
            starts.append(line_start)
            found.append(data[line_start : next_line - (data[next_line - 1] == 0x0A)])
    if len(found) == 1:
        return lines, 0
    return lines, fast.count(fast.pattern.findall(b"\n".join(found)), spec, tally, where_found)


# -- the fast path: one expression for whole candidate lines ----------------------------

_MARKERS = b"(?:" + b"|".join(re.escape(m) for m in sorted(MARKER_LABELS)) + b")"
#: A token's word, POS and label as the fast expression takes them: without '/' (a word
#: holding '/' is left to the exact check), so each token splits one way only, the way of
#: ``rsplit(b"/", 3)``, without backtracking.
_WORD = rb"[^/ \t\n]+"
_FIELD = rb"[^/ \t\n]*"
_MARKER_TOKEN = _WORD + b"/" + _FIELD + b"/" + _MARKERS + rb"/[0-9]+"
_CONTENT_LABEL = rb"(?!" + _MARKERS + rb"/)" + _FIELD
_MARKERS_AFTER = rb"(?: " + _MARKER_TOKEN + rb")*+"


def _content_token(words: Iterable[bytes], nouns: bytes) -> bytes:
    # The word is captured only when it is one of the words (ASCII case-insensitive), so
    # that the results hold few distinct keys; any other word leaves the group empty.
    usable = sorted((w for w in words if b"/" not in w), key=lambda w: (-len(w), w))
    captured = b"(?i:(" + b"|".join(re.escape(w) for w in usable) + b"))|" if usable else b"()"
    return rb"(?:" + captured + _WORD + rb")/(" + nouns + rb")/" + _CONTENT_LABEL + rb"/[0-9]+"


def _number_range(low: int, high: int) -> bytes:
    """Return an expression for the decimal numbers from low to high, leading zeros allowed."""
    parts: list[str] = []
    for digits in range(len(str(low)), len(str(high)) + 1):
        a = max(low, 10 ** (digits - 1) if digits > 1 else 0)
        b = min(high, 10**digits - 1)
        if a <= b:
            parts.extend(_same_length_range(str(a), str(b)))
    return ("0*(?:" + "|".join(parts) + ")").encode("ascii")


def _same_length_range(a: str, b: str) -> list[str]:
    # Alternatives matching exactly the strings s of len(a) digits with a <= s <= b.
    if a == b:
        return [a]
    if len(a) == 1:
        return [f"[{a}-{b}]"]
    if a[0] == b[0]:
        return [a[0] + "(?:" + "|".join(_same_length_range(a[1:], b[1:])) + ")"]
    rest = len(a) - 1
    out = [a[0] + "(?:" + "|".join(_same_length_range(a[1:], "9" * rest)) + ")"]
    if int(a[0]) + 1 <= int(b[0]) - 1:
        out.append(f"[{int(a[0]) + 1}-{int(b[0]) - 1}][0-9]{{{rest}}}")
    out.append(b[0] + "(?:" + "|".join(_same_length_range("0" * rest, b[1:])) + ")")
    return out


class _FastLines:
    """The full-line expression of a spec, and the counting of what it finds.

    ``pattern`` matches every line (``findall`` gives one tuple per line): a well-formed
    line of the exact pattern-(7) shape gives (first word if an object word else b"",
    first POS, preposition, third word if a location word else b"", third POS, total
    count, the year fields); any other line gives empty groups and its text in the last
    group, for the exact check.
    """

    __slots__ = ("in_span", "pattern", "roles", "weights", "years_ok")

    def __init__(self, spec: CountSpec) -> None:
        nouns = b"NNS?" if spec.admits_plurals else b"NN"
        first = _content_token({*spec.object_words, *spec.plural_objects}, nouns)
        third = _content_token({*spec.location_words, *spec.plural_locations}, nouns)
        middle = b"(" + _WORD + b")/" + _FIELD + b"/" + re.escape(PREP) + rb"/[0-9]+"
        # The total count ends its field; the year fields are taken only with years.
        end = rb"(\t[^\n]*|\r*)$" if spec.years else rb"(?=\t|\r*$)()"
        line = (
            rb"[^\t\n]*\t(?:" + _MARKER_TOKEN + rb" )*+" + first + _MARKERS_AFTER + b" "
            + middle + _MARKERS_AFTER + b" " + third + _MARKERS_AFTER
            + rb"\t([0-9]{1,%d})" % MAX_COUNT_DIGITS + end
        )  # fmt: skip
        # Each line is searched from the newline before it (a literal, found fast).
        self.pattern = re.compile(rb"(?m)\n(?:" + line + rb"|([^\n]*))")
        self.years_ok = re.compile(rb"(?:\t[0-9]+,[0-9]{1,%d})*" % MAX_COUNT_DIGITS)
        span = spec.years or (0, 0)
        self.in_span = re.compile(rb"\t" + _number_range(*span) + rb",([0-9]+)")
        self.roles: dict[tuple[bytes, bytes, bytes, bytes], tuple[str | None, str | None]] = {}
        #: (first word, first POS, preposition, third word, third POS) -> summed weight
        self.weights: dict[tuple[bytes, bytes, bytes, bytes, bytes], int] = {}

    def role(
        self, spec: CountSpec, w1: bytes, p1: bytes, w3: bytes, p3: bytes
    ) -> tuple[str | None, str | None]:
        """Return (object, location) of the first and third words and POS tags (cached)."""
        key = (w1, p1, w3, p3)
        found = self.roles.get(key)
        if found is None:
            found = self.roles[key] = _roles(
                [w1, p1], [w3, p3], spec.object_words, spec.location_words, spec,
                spec.admits_plurals,
            )  # fmt: skip
        return found

    def year_weight(self, rest: bytes, span: tuple[int, int]) -> int:
        """Return the sum of the year entries inside span (raises LineFormatError)."""
        fields = rest.rstrip(b"\r")
        if self.years_ok.fullmatch(fields):
            return sum(map(int, self.in_span.findall(fields)))
        return line_weight(0, fields[1:].split(b"\t") if fields else [], span)

    def count(
        self,
        results: list[tuple[bytes, ...]],
        spec: CountSpec,
        tally: Tally,
        where: Callable[[int], str],
        scanner: re.Pattern[bytes] | None = None,
    ) -> int:
        """Count the results of ``pattern.findall`` on lines; return how many it took.

        where(i) names line i. A line the expression does not take gets the exact check,
        when it is a candidate: always without a scanner (the lines are candidates), else
        when it holds ``/prep/`` and the scanner finds a word of interest in it.
        """
        weights = self.weights
        years = spec.years
        taken = len(results)
        for i, (w1, p1, w2, w3, p3, total, rest, other) in enumerate(results):
            if not total:
                taken -= 1
                if scanner is None or (b"/prep/" in other and scanner.search(other)):
                    _count_line(other, spec, tally, functools.partial(where, i))
                continue
            if not (w1 or w3):
                continue  # neither an object word first nor a location word third
            key = (w1, p1, w2, w3, p3)
            if years is None:
                weights[key] = weights.get(key, 0) + int(total)
                continue
            if self.role(spec, w1, p1, w3, p3) == (None, None):
                continue
            try:
                weight = self.year_weight(rest, years)
            except LineFormatError as exc:
                tally.add_malformed(where(i), str(exc))
                continue
            weights[key] = weights.get(key, 0) + weight
        return taken

    def flush(self, spec: CountSpec, tally: Tally) -> None:
        """Add the weights summed so far to the tally, and start again from none."""
        for (w1, p1, w2, w3, p3), weight in self.weights.items():
            obj, loc = self.role(spec, w1, p1, w3, p3)
            if obj is not None or loc is not None:
                tally.add_match(obj, loc, w2.lower(), weight)
        self.weights = {}


def _count_newlines(data: bytes, start: int, end: int) -> int:
    # numpy counts a big block several times faster than bytes.count
    if end - start < 1 << 14:
        return data.count(b"\n", start, end)
    return int(np.count_nonzero(np.frombuffer(data, np.uint8, end - start, start) == 0x0A))


def _roles(
    first: list[bytes],
    third: list[bytes],
    obj_words: Mapping[bytes, str],
    loc_words: Mapping[bytes, str],
    spec: CountSpec,
    plurals: bool,
) -> tuple[str | None, str | None]:
    """Return (object, location) named by the first and third tokens (None when neither).

    The object is None unless the first token is an object word; the location is None
    unless the third is a location word. An object with a third token that is a noun but
    no location still counts toward N_obj: that case returns (obj, None).
    """
    fpos, tpos = first[1], third[1]
    if fpos == NOUN:
        obj = obj_words.get(first[0].lower())
    elif plurals and fpos == PLURAL_NOUN:
        obj = spec.plural_objects.get(first[0].lower())
    else:
        return None, None
    if tpos == NOUN:
        loc = loc_words.get(third[0].lower())
    elif plurals and tpos == PLURAL_NOUN:
        loc = spec.plural_locations.get(third[0].lower())
    else:
        return None, None
    return obj, loc


def _count_line(line: bytes, spec: CountSpec, tally: Tally, where: Callable[[], str]) -> None:
    """Count one line by parsing it, the reference's rule; where() names it when malformed.

    :func:`count_file_reference` counts every line so, and :func:`count_file` the
    candidate lines its fast expression does not take (malformed lines, other shapes,
    words holding '/').
    """
    try:
        tokens, total, years = parse_line(line)
    except LineFormatError as exc:
        tally.add_malformed(where(), str(exc))
        return
    plurals = spec.admits_plurals
    found = match_pattern(tokens, plurals=plurals)
    if found is None:
        return
    first = [found.first, found.first_pos]
    third = [found.third, found.third_pos]
    obj, loc = _roles(first, third, spec.object_words, spec.location_words, spec, plurals)
    if obj is None and loc is None:
        return
    try:
        weight = line_weight(total, years, spec.years)
    except LineFormatError as exc:
        tally.add_malformed(where(), str(exc))
        return
    tally.add_match(obj, loc, found.preposition, weight)


def count_file_reference(path: str | Path, spec: CountSpec) -> Tally:
    """Return the Tally of one file by parsing every line: slow, plain, the reference.

    Unlike :func:`count_file` it reports every malformed line of the file, not only the
    malformed lines among candidates.
    """
    tally = Tally()
    name = str(path)
    blocks = list(iter_blocks(path))
    base = 0
    for block in blocks:
        _refuse_binary(block, name, base)
        base += block.data.count(b"\n", block.start, block.end)
    text = b"".join(block.data[block.start : block.end] for block in blocks)
    lines = text.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    for number, line in enumerate(lines, start=1):
        _count_line(line, spec, tally, functools.partial("{}:{}".format, name, number))
    tally.lines = len(lines)
    tally.sources.append(Source(name, len(lines)))
    return tally


def count_files(
    paths: Sequence[str | Path], spec: CountSpec, on_progress: Progress | None = None
) -> Tally:
    """Return the merged Tally of the files, counted one after the other in this process."""
    total = Tally()
    for path in paths:
        total.merge(count_file(path, spec, on_progress))
    return total


# -- parsing options -----------------------------------------------------------------------


def parse_years(text: str) -> tuple[int, int]:
    """Return the inclusive span (from, to) of ``FROM-TO`` (or a single ``YEAR``)."""
    low, sep, high = text.strip().partition("-")
    if not sep:
        high = low
    if not (low.isdigit() and high.isdigit()):
        raise CountSpecError(f"expected years as FROM-TO (e.g. 1900-2008), got {text!r}")
    span = (int(low), int(high))
    if span[0] > span[1]:
        raise CountSpecError(f"expected years FROM-TO with FROM <= TO, got {text!r}")
    return span


def parse_synonyms(text: str) -> dict[str, str]:
    """Return {surface word: symbol} of ``word=symbol,word=symbol``."""
    out: dict[str, str] = {}
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        word, sep, target = item.partition("=")
        if not sep or not word.strip() or not target.strip():
            raise CountSpecError(
                f"expected word=symbol pairs separated by commas (e.g. refrigerator=fridge), "
                f"got {item!r}"
            )
        out[word.strip()] = target.strip()
    return out
