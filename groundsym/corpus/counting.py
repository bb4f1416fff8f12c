"""Counting prepositional contexts of objects and locations in syntactic n-gram files.

For every line matching pattern (7) (see :mod:`groundsym.corpus.ngrams`) with weight w
(its total count, or the sum of its year entries inside a span of years):

- N_obj += w when the first word is one of obj's surface words (any NN third token);
- N_obj,loc += w when, in addition, the third word is one of loc's surface words;
- the preposition (middle word, lower case) of every matching line whose third word is a
  location's surface word is tallied for that location (whatever the first word), and for
  the object-location pair when the first word is an object.

Candidates: a line is a candidate when it holds a ``/prep/`` label and a surface word of
interest right before ``/NN/`` (``/NNS/`` for a plural, when plurals are admitted), ASCII
case-insensitive, where the word may end a longer one. The candidates are a superset of
the matching lines: any other line cannot match the pattern, so it is counted in
``lines`` but never reported. Malformed lines are detected (and counted, the first few
reported as ``file:line``) among the candidate lines; with ``CountSpec(every_line=True)``
(``--check-every-line``) every line is a candidate and every malformed line is counted.

The file is inflated in a second thread while the blocks before it are counted (ISA-L
lets go of the GIL), so on two cores a count takes about the time of its counting.

The fast path: every line of a block goes through compiled code
(:mod:`groundsym.corpus.compiled`, numba), which takes each well-formed line of the exact
pattern-(7) shape (markers interleaved anywhere, words without '/', a total count of at
most MAX_COUNT_DIGITS digits, trailing ``\r`` allowed), maps its first and third words to
an object and a location and sums its weight (the total count, or the year entries
inside a span, checked) per (object, location, preposition) over the whole file, exactly,
without creating a Python object per line. A candidate line it does not take (malformed,
another shape, a word holding '/', ...) gets the exact check, a split-and-parse of the
line as :func:`count_file_reference` does it. :func:`count_file_reference` parses every
line, the slow and plain version of the same count, and the tests hold them equal.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from groundsym.corpus import compiled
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
    """Return the Tally of one corpus file (gzip or plain), every line through the fast path.

    The file is read and inflated in a thread of its own, ahead of the counting
    (:func:`groundsym.corpus.reader.iter_blocks_ahead`); each block of lines goes through
    the compiled fast path (:mod:`groundsym.corpus.compiled`), and the candidate lines it
    does not take get the exact check.
    Raises CorpusError on an unreadable file or a truncated or corrupt gzip stream.
    """
    fast = _FastLines(spec)
    tally = Tally()
    name = str(path)
    lines = 0
    for block in iter_blocks_ahead(path, on_progress, read_size):
        _refuse_binary(block, name, lines)
        lines = fast.count_block(block, spec, tally, name, lines)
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


# -- the fast path: the compiled parse of every line ---------------------------------------

_BYTES = np.dtype(np.uint8)
_ID = np.dtype(np.int64)


def _word_table(words: Iterable[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """Return (bytes, offsets) of the words, in order, as the compiled lookups read them."""
    listed = list(words)
    chars = np.frombuffer(b"".join(listed), _BYTES).copy()
    offsets = np.zeros(len(listed) + 1, _ID)
    np.cumsum([len(w) for w in listed], out=offsets[1:])
    return chars, offsets


def _indexed_table(words: Iterable[bytes]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (bytes, offsets, hash index) of words in lower case, for compiled lookups."""
    chars, offsets = _word_table(words)
    return chars, offsets, compiled.index_words(chars, offsets)


def _symbol_table(
    words: Mapping[bytes, str], ids: Mapping[str, int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (bytes, offsets, hash index, symbol ids) of a surface-word table."""
    return *_indexed_table(words), np.array([ids[s] for s in words.values()], _ID)


class _FastLines:
    """The compiled fast path of a spec: its word tables and the weights summed so far.

    Weights are summed per (object, location, preposition) over the whole file, in the
    compiled code's table (``keys``, ``highs``, ``lows``) and, for what it hands back and
    what is drained from the table, in ``sums`` (Python integers); :meth:`flush` adds them
    to a tally.
    """

    __slots__ = ("highs", "keys", "locations", "lows", "objects", "prep_ids", "prep_table",
                 "preps", "sums", "tables", "used")  # fmt: skip

    def __init__(self, spec: CountSpec) -> None:
        self.objects = list(spec.objects)
        self.locations = list(spec.locations)
        if max(len(self.objects), len(self.locations)) > compiled.MAX_IDS:
            raise CountSpecError(f"expected at most {compiled.MAX_IDS:,} objects and locations")
        oid = {o: i for i, o in enumerate(self.objects)}
        lid = {loc: i for i, loc in enumerate(self.locations)}
        words = {*spec.object_words, *spec.location_words}
        plural_words = {*spec.plural_objects, *spec.plural_locations}
        self.tables = (
            *_symbol_table(spec.object_words, oid),
            *_symbol_table(spec.plural_objects, oid),
            *_symbol_table(spec.location_words, lid),
            *_symbol_table(spec.plural_locations, lid),
            *_word_table(sorted(words)),
            *_word_table(sorted(plural_words)),
            *_word_table(sorted(MARKER_LABELS)),
        )
        #: Prepositions (lower case) met so far, in the order met; their ids index this.
        self.preps: list[bytes] = []
        self.prep_ids: dict[bytes, int] = {}
        self.prep_table = _indexed_table([])
        self._new_table(_TABLE_SLOTS)
        self.used = np.zeros(1, _ID)
        #: (object id, location id, preposition id) -> weight; -1 for none
        self.sums: dict[tuple[int, int, int], int] = {}

    def _new_table(self, slots: int) -> None:
        """Start an empty compiled sums table of slots (a power of two) slots."""
        self.keys = np.full(slots, -1, _ID)
        self.highs = np.zeros(slots, _ID)
        self.lows = np.zeros(slots, _ID)

    def count_block(self, block: Block, spec: CountSpec, tally: Tally, name: str, base: int) -> int:
        """Count the lines of one block (line numbers after base); return base + its lines."""
        data, start, end = block.data, block.start, block.end
        if end == start:
            return base
        view = np.frombuffer(data, _BYTES)
        newlines = np.flatnonzero(view[start:end] == 0x0A)
        newlines += start
        n = newlines.size + (data[end - 1] != 0x0A)
        starts = np.empty(n, _ID)
        starts[0] = start
        starts[1:] = newlines[: n - 1] + 1
        ends = np.empty(n, _ID)
        ends[: newlines.size] = newlines
        if n > newlines.size:
            ends[-1] = end
        exact = np.empty(n, _ID)
        bad = np.empty(n, _ID)
        unknown = np.empty(n, _ID)
        unknown_what = np.empty((n, 6), _ID)
        if self.used[0] + n > self.keys.size // 2:
            # every line of the block may bring a key: keep the table at most half full
            self.drain()
            if n > self.keys.size // 2:
                self._new_table(1 << (2 * n - 1).bit_length())
        span = spec.years or (0, 0)
        _taken, n_exact, n_bad, n_unknown, overflow = compiled.count_lines(
            view, starts, ends, *self.tables, *self.prep_table, _PREP_LABEL,
            spec.admits_plurals, spec.every_line, spec.years is not None,
            min(span[0], _SPAN_CAP), min(span[1], _SPAN_CAP), MAX_COUNT_DIGITS,
            self.keys, self.highs, self.lows, self.used, exact, bad, unknown, unknown_what,
        )  # fmt: skip
        if n_exact or n_bad:
            # the exact check, in the order of the lines (for the malformed examples)
            for i in np.sort(np.concatenate((exact[:n_exact], bad[:n_bad]))).tolist():
                where = functools.partial("{}:{}".format, name, base + i + 1)
                _count_line(data[starts[i] : ends[i]], spec, tally, where)
        if n_unknown:
            self._add_unknown(data, unknown_what[:n_unknown].tolist())
        if overflow:
            self.drain()
        return base + n

    def _add_unknown(self, data: bytes, what: list[list[int]]) -> None:
        # Lines whose preposition the table did not hold yet: summed here, the words added.
        for obj, loc, ps, pe, hi, lo in what:
            prep = data[ps:pe].lower()
            pid = self.prep_ids.get(prep)
            if pid is None:
                pid = self.prep_ids[prep] = len(self.preps)
                self.preps.append(prep)
            key = (obj, loc, pid)
            self.sums[key] = self.sums.get(key, 0) + (hi << compiled.LOW_BITS) + lo
        # Past MAX_IDS prepositions, the further ones are summed here, line by line.
        self.prep_table = _indexed_table(self.preps[: compiled.MAX_IDS])

    def drain(self) -> None:
        """Move the compiled sums into Python integers (before a high half can overflow)."""
        sums = self.sums
        taken = np.flatnonzero(self.keys >= 0)
        for key, hi, lo in zip(
            self.keys[taken].tolist(),
            self.highs[taken].tolist(),
            self.lows[taken].tolist(),
            strict=True,
        ):
            k = compiled.unpack(key)
            sums[k] = sums.get(k, 0) + (hi << compiled.LOW_BITS) + lo
        self.keys[taken] = -1
        self.highs[taken] = 0
        self.lows[taken] = 0
        self.used[0] = 0

    def flush(self, spec: CountSpec, tally: Tally) -> None:
        """Add the weights summed so far to the tally, and start again from none."""
        self.drain()
        for (obj, loc, prep), weight in self.sums.items():
            tally.add_match(
                self.objects[obj] if obj >= 0 else None,
                self.locations[loc] if loc >= 0 else None,
                self.preps[prep] if prep >= 0 else b"",
                weight,
            )
        self.sums = {}


#: Slots of the compiled sums table (a power of two; distinct keys are few in practice).
_TABLE_SLOTS = 1 << 16
#: The middle token's label, slashes included (also what a candidate line must hold).
_PREP_LABEL = np.frombuffer(b"/" + PREP + b"/", _BYTES).copy()
#: Span bounds are handed to the compiled code capped to fit an int64 (years past 10^17
#: are summed in Python when the span reaches that far).
_SPAN_CAP = 1 << 62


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
