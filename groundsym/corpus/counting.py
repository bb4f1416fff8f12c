"""Counting prepositional contexts of objects and locations in syntactic n-gram files.

For every line matching pattern (7) (see :mod:`groundsym.corpus.ngrams`) with weight w
(its total count, or the sum of its year entries inside a span of years):

- N_obj += w when the first word is one of obj's surface words (any NN third token);
- N_obj,loc += w when, in addition, the third word is one of loc's surface words;
- the preposition (middle word, lower case) of every matching line whose third word is a
  location's surface word is tallied for that location (whatever the first word), and for
  the object-location pair when the first word is an object.

Speed comes from scanning each decompressed buffer once with a regular expression that
finds every surface word of interest right before ``/NN/``; of the lines it finds, those
holding a ``/prep/`` label are the candidates (a superset of the matching lines), and only
they are split and parsed. Any other line cannot match the pattern, so it is counted in
``lines`` but never parsed: malformed lines are detected (and counted, the first few
reported as ``file:line``) among the candidate lines; with ``CountSpec(every_line=True)``
(``--check-every-line``) every line is a candidate and every malformed line is counted.
:func:`count_file_reference` parses every line, the slow and plain version of the same
count, and the tests hold them equal.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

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
from groundsym.corpus.reader import READ_SIZE, Block, iter_blocks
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
        case-insensitive): the literal prefix makes the scan fast, a one-letter look-behind
        on the words' last letters rejects most nouns, and look-behinds grouped by word
        length (a look-behind must have a fixed width) check the word.
        """
        if self.every_line:
            return re.compile(b"(?m)^")  # the start of every line
        words = set(self.object_words) | set(self.location_words)
        plural = set(self.plural_objects) | set(self.plural_locations)
        singular = _last_letter(words, b"/NN/") + _lookbehinds(words, b"/NN/")
        if not plural:
            return re.compile(b"NN/" + singular)
        plural_part = _last_letter(plural, b"/NNS/") + _lookbehinds(plural, b"/NNS/")
        return re.compile(b"NN(?:/" + singular + b"|S/" + plural_part + b")")


def _last_letter(words: Iterable[bytes], suffix: bytes) -> bytes:
    # A one-byte look-behind on the words' last letters rejects most nouns at once.
    letters = sorted({w[-1:] for w in words})
    charset = b"".join(re.escape(c) for c in letters)
    return b"(?<=(?i:[" + charset + b"])" + re.escape(suffix) + b")"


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
) -> Tally:
    """Return the Tally of one corpus file (gzip or plain), scanning whole buffers.

    Raises CorpusError on an unreadable file or a truncated or corrupt gzip stream.
    """
    scanner = spec.scanner()
    tally = Tally()
    name = str(path)
    lines = 0
    for block in iter_blocks(path, on_progress, read_size):
        _refuse_binary(block, name, lines)
        lines = _scan_block(block, scanner, spec, tally, name, lines)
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
    block: Block, scanner: re.Pattern[bytes], spec: CountSpec, tally: Tally, name: str, base: int
) -> int:
    """Count the candidate lines of one block; return the line count after it."""
    data, start, end = block.data, block.start, block.end
    find, rfind, count = data.find, data.rfind, data.count
    next_line = start
    obj_words, loc_words = spec.object_words, spec.location_words
    plurals = spec.admits_plurals
    years = spec.years
    every_line = spec.every_line
    # Line numbers are needed only for malformed lines; the newlines are counted from the
    # last one reported, not from the block's start, so many bad lines stay linear.
    counted_to, counted = start, base

    def line_number(line_start: int) -> int:
        nonlocal counted_to, counted
        counted += count(b"\n", counted_to, line_start)
        counted_to = line_start
        return counted + 1

    for m in scanner.finditer(data, start, end):
        hit = m.start()
        if hit >= end:
            break  # the every-line scanner also matches just after the last newline
        if hit < next_line:
            continue  # another word of a line already counted
        line_start = rfind(b"\n", start, hit) + 1 or start
        line_end = find(b"\n", hit, end)
        if line_end < 0:
            line_end = end
        next_line = line_end + 1
        if not every_line and find(b"/prep/", line_start, line_end) < 0:
            continue  # no preposition: the line cannot match pattern (7)
        line = data[line_start:line_end]
        # -- the exact check of one line (kept inline: this is the hot path) --------------
        if line.endswith(b"\r"):
            line = line[:-1]
        fields = line.split(b"\t", 3)
        content = []
        well_formed = (
            len(fields) >= 3 and fields[2].isdigit() and len(fields[2]) <= MAX_COUNT_DIGITS
        )
        if well_formed:
            for tok in fields[1].split(b" "):
                parts = tok.rsplit(b"/", 3)
                if len(parts) != 4 or not parts[0] or not parts[3].isdigit():
                    well_formed = False
                    break
                if parts[2] not in MARKER_LABELS:
                    content.append(parts)
        if not well_formed:
            try:
                parse_line(line)
            except LineFormatError as exc:
                # line numbers are only needed here, so they are counted only here
                number = line_number(line_start)
                tally.add_malformed(f"{name}:{number}", str(exc))
            continue
        if len(content) != 3:
            continue
        first, middle, third = content
        if middle[2] != PREP:
            continue
        obj, loc = _roles(first, third, obj_words, loc_words, spec, plurals)
        if obj is None and loc is None:
            continue
        if years is None:
            weight = int(fields[2])
        else:
            try:
                weight = line_weight(0, fields[3].split(b"\t") if len(fields) > 3 else [], years)
            except LineFormatError as exc:
                number = line_number(line_start)
                tally.add_malformed(f"{name}:{number}", str(exc))
                continue
        tally.add_match(obj, loc, middle[0].lower(), weight)
    lines = base + count(b"\n", start, end)
    if end > start and data[end - 1] != 0x0A:
        lines += 1  # the last line of the file, without its newline
    return lines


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
    plurals = spec.admits_plurals
    for number, line in enumerate(lines, start=1):
        try:
            tokens, total, years = parse_line(line)
        except LineFormatError as exc:
            tally.add_malformed(f"{name}:{number}", str(exc))
            continue
        found = match_pattern(tokens, plurals=plurals)
        if found is None:
            continue
        first = [found.first, found.first_pos]
        third = [found.third, found.third_pos]
        obj, loc = _roles(first, third, spec.object_words, spec.location_words, spec, plurals)
        if obj is None and loc is None:
            continue
        try:
            weight = line_weight(total, years, spec.years)
        except LineFormatError as exc:
            tally.add_malformed(f"{name}:{number}", str(exc))
            continue
        tally.add_match(obj, loc, found.preposition, weight)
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
