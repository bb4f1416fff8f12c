"""Common-sense knowledge of where objects are kept, mined from text (paper Section III-B).

A :class:`KnowledgeBase` answers the restricted conditional probability of eq. 6,

    P_L(loc | obj) = N_obj,loc / sum_{l in L} N_obj,l     (0 for every loc when the sum is 0),

over any set L of its locations, the preposition shares of each location (Table II), and the
function of a location in a PDDL domain (a container one puts things *in*, or a surface one
puts things *on*). A knowledge base counted from a corpus (``groundsym corpus count``) keeps
its counts, so eq. 6 is exact over every L; the default knowledge base shipped with the
project is the paper's Table I and Table II, which have no counts, and restricting it to a
smaller L renormalises the stored row.

The file is JSON::

    {"objects": [...], "locations": {"fridge": ["fridge", "refrigerator"], ...},
     "counts": {obj: {loc: n}} | null, "object_totals": {obj: n} | null,
     "p_loc_given_obj": {obj: {loc: p}} | null, "p_restricted": {obj: {loc: p}},
     "prepositions": {loc: {prep: share}}, "lines_read": n, "malformed_lines": n,
     "malformed_checked": "candidate lines" | "every line",
     "sources": [{"path": ..., "lines": n}]}

``malformed_lines`` counts the malformed lines among the lines that were checked, and
``malformed_checked`` says which those were: ``"candidate lines"`` (the default of
``groundsym corpus count``: only lines that name a word of interest before ``/NN/`` and hold
a ``/prep/`` label are parsed, so a malformed line elsewhere is not seen) or ``"every line"``
(``--check-every-line``: every malformed line of the files). A file without the key was
counted the default way.

with two optional keys: ``"object_words"`` (object -> its surface words, default the object
name itself) and ``"pair_prepositions"`` (obj -> loc -> prep -> share).
``counts``, ``object_totals`` and ``p_loc_given_obj`` (eq. 5) are ``null`` in a knowledge
base without counts. When counts are present they are the truth and the probabilities in
the file are derived from them.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, Protocol

from groundsym.errors import KnowledgeBaseError, SourceError, UnknownNameError
from groundsym.files import load_json, write_text_atomic

__all__ = [
    "CHECKED_CANDIDATES",
    "CHECKED_EVERY_LINE",
    "DEFAULT_KB_NAME",
    "MALFORMED_CHECKED",
    "ClassHierarchy",
    "KnowledgeAnswer",
    "KnowledgeBase",
    "KnowledgeFileError",
    "KnowledgeValueError",
    "Source",
    "read_tables",
]

#: File name of the default knowledge base inside the ``groundsym.data`` package directory.
DEFAULT_KB_NAME = "default_kb.json"

#: Which lines ``malformed_lines`` counts among: the candidate lines (the default count) or
#: every line (``groundsym corpus count --check-every-line``).
CHECKED_CANDIDATES = "candidate lines"
CHECKED_EVERY_LINE = "every line"
MALFORMED_CHECKED = (CHECKED_CANDIDATES, CHECKED_EVERY_LINE)

#: Source of an answer read straight from the knowledge base.
DIRECT_SOURCE = "knowledge base"


class KnowledgeValueError(KnowledgeBaseError, ValueError):
    """A knowledge base is inconsistent (unknown names, negative counts, bad shares)."""


class KnowledgeFileError(KnowledgeBaseError, SourceError):
    """A knowledge base file is not valid JSON or does not follow the schema."""


class ClassHierarchy(Protocol):
    """The part of the class ontology that the knowledge base's fallback needs."""

    def parent(self, cls: str) -> str | None:
        """Return the parent class of cls, or None at the root."""
        ...

    def descendants(self, cls: str) -> tuple[str, ...]:
        """Return every class below cls (excluding cls itself)."""
        ...

    def __contains__(self, cls: object) -> bool:
        """Return whether cls is a class of the ontology."""
        ...


#: The most digits a count has (in a knowledge base and on a corpus line): counts are
#: below 10^18, beyond any corpus (Google's syntactic n-grams hold about 10^11 words) and
#: inside a 64-bit integer.
MAX_COUNT_DIGITS = 18


def _is_count(n: Any) -> bool:
    return isinstance(n, int) and not isinstance(n, bool) and 0 <= n < 10**MAX_COUNT_DIGITS


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass(frozen=True, slots=True)
class Source:
    """A corpus file that was counted into a knowledge base, and how many lines it had."""

    path: str
    lines: int

    def __post_init__(self) -> None:
        if not isinstance(self.lines, int) or self.lines < 0:
            raise KnowledgeValueError(
                f"source {self.path!r}: expected a non-negative line count, got {self.lines!r}"
            )


@dataclass(frozen=True, slots=True)
class KnowledgeAnswer:
    """P_L(loc | obj) for one object, and where it came from.

    ``source`` is ``"knowledge base"`` when the object itself is in the knowledge base, and
    ``"ontology: class 'C' above 'obj', pooled over a, b"`` when it was answered through the
    class ontology; ``pooled`` names the objects whose knowledge was pooled.
    """

    probabilities: dict[str, float]
    source: str
    pooled: tuple[str, ...] = ()
    via: str | None = None


def _freeze_nested(table: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Mapping[str, Any]]:
    return MappingProxyType({k: MappingProxyType(dict(v)) for k, v in table.items()})


@dataclass(frozen=True, slots=True, eq=False)
class KnowledgeBase:
    """Counts or probabilities of objects at locations, and the prepositions of each location.

    ``objects`` and ``locations`` (symbol -> its surface words) are in file order; ``counts``
    (N_obj,loc) and ``object_totals`` (N_obj over the whole vocabulary) are None when the
    knowledge base only stores a table of P_L(loc|obj) (``table``, over all its locations).
    """

    objects: tuple[str, ...]
    locations: Mapping[str, tuple[str, ...]]
    counts: Mapping[str, Mapping[str, int]] | None = None
    object_totals: Mapping[str, int] | None = None
    table: Mapping[str, Mapping[str, float]] | None = None
    preposition_shares: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    pair_preposition_shares: Mapping[str, Mapping[str, Mapping[str, float]]] = field(
        default_factory=dict
    )
    object_words: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    lines_read: int = 0
    malformed_lines: int = 0
    malformed_checked: str = CHECKED_CANDIDATES
    sources: tuple[Source, ...] = ()

    def __post_init__(self) -> None:
        objects = tuple(self.objects)
        if not objects:
            raise KnowledgeValueError("a knowledge base needs at least one object, got none")
        _check_names("object", objects)
        locations = {str(k): tuple(v) for k, v in self.locations.items()}
        if not locations:
            raise KnowledgeValueError("a knowledge base needs at least one location, got none")
        _check_names("location", tuple(locations))
        for loc, words in locations.items():
            if not words or any(not isinstance(w, str) or not w for w in words):
                raise KnowledgeValueError(
                    f"location {loc!r}: expected one or more non-empty surface words, "
                    f"got {list(words)!r}"
                )
        if self.counts is None and self.table is None:
            raise KnowledgeValueError(
                "a knowledge base needs counts or a table of P_L(loc|obj), got neither"
            )
        object_set, location_set = set(objects), set(locations)
        object.__setattr__(self, "objects", objects)
        object.__setattr__(self, "locations", MappingProxyType(locations))

        if self.counts is not None:
            counts = {o: {loc: 0 for loc in locations} for o in objects}
            for obj, row in self.counts.items():
                _check_known("object", obj, object_set, "counts")
                for loc, n in row.items():
                    _check_known("location", loc, location_set, f"counts[{obj!r}]")
                    if not _is_count(n):
                        raise KnowledgeValueError(
                            f"counts[{obj!r}][{loc!r}]: expected a non-negative integer below "
                            f"10^{MAX_COUNT_DIGITS}, got {_short(n)}"
                        )
                    counts[obj][loc] = n
            totals_in = self.object_totals
            if totals_in is None:
                totals = {o: sum(counts[o].values()) for o in objects}
            else:
                totals = {}
                for obj in objects:
                    n = totals_in.get(obj, 0)
                    if not _is_count(n):
                        raise KnowledgeValueError(
                            f"object_totals[{obj!r}]: expected a non-negative integer below "
                            f"10^{MAX_COUNT_DIGITS}, got {_short(n)}"
                        )
                    if n < sum(counts[obj].values()):
                        raise KnowledgeValueError(
                            f"object_totals[{obj!r}] = {n} is smaller than the sum of its "
                            f"location counts ({sum(counts[obj].values())}): N_obj counts every "
                            f"location of the vocabulary, so it can only be larger"
                        )
                    totals[obj] = n
                for obj in totals_in:
                    _check_known("object", obj, object_set, "object_totals")
            object.__setattr__(self, "counts", _freeze_nested(counts))
            object.__setattr__(self, "object_totals", MappingProxyType(totals))
        elif self.object_totals is not None:
            raise KnowledgeValueError(
                "object_totals given without counts: give both, or neither with a table"
            )

        if self.table is not None:
            table: dict[str, dict[str, float]] = {}
            for obj in objects:
                if obj not in self.table:
                    raise KnowledgeValueError(
                        f"table: expected a row for every object, object {obj!r} has none"
                    )
            for obj, prow in self.table.items():
                _check_known("object", obj, object_set, "table")
                table[obj] = {loc: 0.0 for loc in locations}
                for loc, p in prow.items():
                    _check_known("location", loc, location_set, f"table[{obj!r}]")
                    table[obj][loc] = _probability(p, f"table[{obj!r}][{loc!r}]")
            object.__setattr__(self, "table", _freeze_nested(table))

        shares: dict[str, dict[str, float]] = {}
        for loc, srow in self.preposition_shares.items():
            _check_known("location", loc, location_set, "prepositions")
            shares[loc] = {
                str(prep): _probability(s, f"prepositions[{loc!r}][{prep!r}]")
                for prep, s in srow.items()
            }
        object.__setattr__(self, "preposition_shares", _freeze_nested(shares))

        pairs: dict[str, Mapping[str, Mapping[str, float]]] = {}
        for obj, by_loc in self.pair_preposition_shares.items():
            _check_known("object", obj, object_set, "pair_prepositions")
            rows: dict[str, dict[str, float]] = {}
            for loc, srow in by_loc.items():
                _check_known("location", loc, location_set, f"pair_prepositions[{obj!r}]")
                rows[loc] = {
                    str(prep): _probability(s, f"pair_prepositions[{obj!r}][{loc!r}][{prep!r}]")
                    for prep, s in srow.items()
                }
            pairs[obj] = _freeze_nested(rows)
        object.__setattr__(self, "pair_preposition_shares", MappingProxyType(pairs))

        surface: dict[str, tuple[str, ...]] = {o: (o,) for o in objects}
        for obj, ws in self.object_words.items():
            _check_known("object", obj, object_set, "object_words")
            ws = tuple(ws)
            if not ws or any(not isinstance(w, str) or not w for w in ws):
                raise KnowledgeValueError(
                    f"object {obj!r}: expected one or more non-empty surface words, "
                    f"got {list(ws)!r}"
                )
            surface[obj] = ws
        object.__setattr__(self, "object_words", MappingProxyType(surface))

        for name in ("lines_read", "malformed_lines"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                raise KnowledgeValueError(f"{name}: expected a non-negative integer, got {n!r}")
        if self.malformed_checked not in MALFORMED_CHECKED:
            raise KnowledgeValueError(
                f"malformed_checked: expected one of {', '.join(map(repr, MALFORMED_CHECKED))}, "
                f"got {self.malformed_checked!r}"
            )
        object.__setattr__(self, "sources", tuple(self.sources))

    # -- construction -----------------------------------------------------------------------

    @classmethod
    def default(cls) -> KnowledgeBase:
        """Return the knowledge base shipped with groundsym: the paper's Table I and II."""
        ref = resources.files("groundsym") / "data" / DEFAULT_KB_NAME
        text = ref.read_text(encoding="utf-8")
        return cls.from_json_text(text, path=f"groundsym/data/{DEFAULT_KB_NAME}")

    @classmethod
    def load(cls, path: str | Path) -> KnowledgeBase:
        """Return the knowledge base stored in the JSON file at path."""
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise KnowledgeBaseError(
                f"{p}: no such knowledge base file; count one with `groundsym corpus count` "
                f"or leave the option out to use the default knowledge base"
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise KnowledgeBaseError(f"{p}: cannot read the knowledge base: {exc}") from None
        return cls.from_json_text(text, path=str(p))

    @classmethod
    def from_json_text(cls, text: str, path: str | None = None) -> KnowledgeBase:
        """Return the knowledge base in the JSON text (path names it in error messages)."""
        try:
            data = load_json(text)
        except json.JSONDecodeError as exc:
            lines = text.splitlines()
            line = lines[exc.lineno - 1] if 0 < exc.lineno <= len(lines) else None
            raise KnowledgeFileError(
                f"expected a JSON knowledge base, {exc.msg.lower()}",
                path,
                exc.lineno,
                exc.colno,
                line,
            ) from None
        return cls.from_json(data, path=path)

    @classmethod
    def from_json(cls, data: Any, path: str | None = None) -> KnowledgeBase:
        """Return the knowledge base of a decoded JSON object (the schema in the module doc)."""

        def need(key: str, kind: type | tuple[type, ...], optional: bool = False) -> Any:
            if key not in data:
                if optional:
                    return None
                raise KnowledgeFileError(
                    f"expected the key {key!r} of a groundsym knowledge base, found none; "
                    f"regenerate the file with `groundsym corpus count`",
                    path,
                )
            value = data[key]
            if value is None and optional:
                return None
            if not isinstance(value, kind):
                raise KnowledgeFileError(
                    f"expected {key!r} to be {_kind_name(kind)}, got {type(value).__name__}",
                    path,
                )
            return value

        if not isinstance(data, dict):
            raise KnowledgeFileError(
                f"expected a JSON object at the top, got {type(data).__name__}", path
            )
        objects = need("objects", list)
        locations = need("locations", dict)
        counts = need("counts", dict, optional=True)
        totals = need("object_totals", dict, optional=True)
        restricted = need("p_restricted", dict, optional=counts is not None)
        prepositions = need("prepositions", dict, optional=True) or {}
        pairs = need("pair_prepositions", dict, optional=True) or {}
        words = need("object_words", dict, optional=True) or {}
        sources_raw = need("sources", list, optional=True) or []
        try:
            sources = tuple(Source(str(s["path"]), s["lines"]) for s in sources_raw)
            return cls(
                objects=tuple(str(o) for o in objects),
                locations={str(k): tuple(v) for k, v in locations.items()},
                counts=counts,
                object_totals=totals,
                table=None if counts is not None else restricted,
                preposition_shares=prepositions,
                pair_preposition_shares=pairs,
                object_words={str(k): tuple(v) for k, v in words.items()},
                lines_read=data.get("lines_read", 0),
                malformed_lines=data.get("malformed_lines", 0),
                malformed_checked=data.get("malformed_checked", CHECKED_CANDIDATES),
                sources=sources,
            )
        except (KnowledgeValueError, UnknownNameError) as exc:
            raise KnowledgeFileError(str(exc), path) from None
        except (TypeError, KeyError, AttributeError) as exc:
            raise KnowledgeFileError(
                f"expected a groundsym knowledge base, found a malformed entry ({exc}); "
                f"regenerate the file with `groundsym corpus count`",
                path,
            ) from None

    def to_json(self) -> dict[str, Any]:
        """Return the knowledge base as a JSON-ready dict (the schema in the module doc)."""
        data: dict[str, Any] = {
            "objects": list(self.objects),
            "locations": {k: list(v) for k, v in self.locations.items()},
            "counts": None,
            "object_totals": None,
            "p_loc_given_obj": None,
            "p_restricted": {o: self.p_restricted(o) for o in self.objects},
            "prepositions": {k: dict(v) for k, v in self.preposition_shares.items()},
            "lines_read": self.lines_read,
            "malformed_lines": self.malformed_lines,
            "malformed_checked": self.malformed_checked,
            "sources": [{"path": s.path, "lines": s.lines} for s in self.sources],
        }
        if self.counts is not None and self.object_totals is not None:
            data["counts"] = {o: dict(r) for o, r in self.counts.items()}
            data["object_totals"] = dict(self.object_totals)
            data["p_loc_given_obj"] = {o: self.p_loc_given_obj(o) for o in self.objects}
        if self.pair_preposition_shares:
            data["pair_prepositions"] = {
                o: {loc: dict(s) for loc, s in by_loc.items()}
                for o, by_loc in self.pair_preposition_shares.items()
            }
        if any(ws != (o,) for o, ws in self.object_words.items()):
            data["object_words"] = {o: list(ws) for o, ws in self.object_words.items()}
        return data

    def save(self, path: str | Path) -> Path:
        """Write the knowledge base to path atomically (temp file + rename); return the path."""
        p = Path(path)
        text = json.dumps(self.to_json(), indent=1, sort_keys=False) + "\n"
        try:
            write_text_atomic(p, text)
        except OSError as exc:
            raise KnowledgeBaseError(
                f"{p}: cannot write the knowledge base: {exc.strerror or exc}; check that the "
                f"directory exists and is writable"
            ) from None
        return p

    # -- queries ----------------------------------------------------------------------------

    @property
    def has_counts(self) -> bool:
        """Return whether the knowledge base keeps corpus counts (else only a table)."""
        return self.counts is not None

    def location_names(self) -> tuple[str, ...]:
        """Return the location symbols in file order."""
        return tuple(self.locations)

    def p_loc_given_obj(self, obj: str) -> dict[str, float]:
        """Return eq. 5, N_obj,loc / N_obj over the whole vocabulary, for every location.

        Needs counts: a knowledge base without counts raises KnowledgeBaseError.
        """
        self._check_object(obj)
        if self.counts is None or self.object_totals is None:
            raise KnowledgeBaseError(
                "P(loc|obj) (eq. 5) needs corpus counts, and this knowledge base has only a "
                "table of P_L(loc|obj); count a corpus with `groundsym corpus count`"
            )
        total = self.object_totals[obj]
        row = self.counts[obj]
        return {loc: (row[loc] / total if total else 0.0) for loc in self.locations}

    def p_restricted(self, obj: str, locations: Sequence[str] | None = None) -> dict[str, float]:
        """Return eq. 6, P_L(loc|obj) for every loc of L (default: all locations), in L's order.

        From counts: N_obj,loc / sum over L of N_obj,l. Without counts the stored row (eq. 6
        over all locations) is returned as stored when L is all of them, and renormalised over
        L otherwise. Every value is 0 when the sum over L is 0.
        """
        self._check_object(obj)
        chosen = self._check_locations(locations)
        if self.counts is not None:
            row: Mapping[str, float] = self.counts[obj]
        else:
            assert self.table is not None  # guaranteed by __post_init__
            row = self.table[obj]
            if set(chosen) == set(self.locations):
                return {loc: float(row[loc]) for loc in chosen}
        return _normalise({loc: row[loc] for loc in chosen})

    def prepositions(self, loc: str) -> dict[str, float]:
        """Return the preposition shares of location loc, largest first (Table II)."""
        self._check_location(loc)
        row = self.preposition_shares.get(loc, {})
        return dict(sorted(row.items(), key=lambda kv: (-kv[1], kv[0])))

    def pair_prepositions(self, obj: str, loc: str) -> dict[str, float]:
        """Return the preposition shares of obj at loc, largest first ({} when not counted)."""
        self._check_object(obj)
        self._check_location(loc)
        row = self.pair_preposition_shares.get(obj, {}).get(loc, {})
        return dict(sorted(row.items(), key=lambda kv: (-kv[1], kv[0])))

    def function(self, loc: str) -> Literal["in", "on"]:
        """Return "in" when loc is a container and "on" when it is a surface.

        The rule: a location is a container ("in") when the share of the preposition "in"
        among its prepositional contexts is larger than the share of "on"; otherwise
        (more "on", a tie, or neither seen) it is a surface ("on"), the weaker claim since a
        surface has no door to open. With the default knowledge base this makes counter,
        shelf and table surfaces and the other eight locations containers.
        """
        shares = self.prepositions(loc)
        return "in" if shares.get("in", 0.0) > shares.get("on", 0.0) else "on"

    def answer(
        self,
        obj: str,
        locations: Sequence[str] | None = None,
        ontology: ClassHierarchy | None = None,
    ) -> KnowledgeAnswer:
        """Return P_L(loc|obj) for obj, through the class ontology when obj is not known.

        A missing object is answered by the nearest class at or above it in the ontology
        (itself when it is a class, then its parent, grandparent, ...) that has known objects
        below it: their counts are pooled and eq. 6 taken over the pool (without counts, the
        mean of their distributions, renormalised over L). Raises UnknownNameError when obj
        is not known and no such class exists.
        """
        chosen = self._check_locations(locations)
        if obj in self.objects:
            return KnowledgeAnswer(self.p_restricted(obj, chosen), DIRECT_SOURCE)
        if ontology is None or obj not in ontology:
            raise UnknownNameError("object", obj, self.objects)
        cls: str | None = obj
        while cls is not None:
            below = set(ontology.descendants(cls)) | {cls}
            pooled = tuple(o for o in self.objects if o in below)
            if pooled:
                probs = self._pool(pooled, chosen)
                where = f"class {cls!r}" if cls == obj else f"class {cls!r} above {obj!r}"
                text = f"ontology: {where}, pooled over {', '.join(pooled)}"
                return KnowledgeAnswer(probs, text, pooled, cls)
            cls = ontology.parent(cls)
        raise UnknownNameError("object", obj, self.objects)

    # -- helpers ----------------------------------------------------------------------------

    def _pool(self, pooled: Sequence[str], chosen: Sequence[str]) -> dict[str, float]:
        if self.counts is not None:
            sums = {loc: float(sum(self.counts[o][loc] for o in pooled)) for loc in chosen}
            return _normalise(sums)
        rows = [self.p_restricted(o, chosen) for o in pooled]
        return _normalise({loc: sum(r[loc] for r in rows) / len(rows) for loc in chosen})

    def _check_object(self, obj: str) -> None:
        if obj not in self.objects:
            raise UnknownNameError("object", obj, self.objects)

    def _check_location(self, loc: str) -> None:
        if loc not in self.locations:
            raise UnknownNameError("location", loc, self.locations)

    def _check_locations(self, locations: Sequence[str] | None) -> tuple[str, ...]:
        if locations is None:
            return tuple(self.locations)
        if isinstance(locations, str):
            raise KnowledgeValueError(
                f"expected a sequence of location names, got the string {locations!r}"
            )
        chosen = tuple(dict.fromkeys(locations))
        for loc in chosen:
            self._check_location(loc)
        return chosen


# -- module helpers -------------------------------------------------------------------------


def read_tables(probabilities_csv: str | Path, prepositions_csv: str | Path) -> KnowledgeBase:
    """Return a knowledge base (no counts) from a Table I CSV and a Table II CSV.

    Table I: ``object,loc1,loc2,...`` rows of P_L(loc|obj); Table II:
    ``location,first_preposition,first_share,second_preposition,second_share`` (blank cells
    are absent prepositions). The location ``fridge`` gets the surface words fridge and
    refrigerator, every other location its own name.
    """
    p1, p2 = Path(probabilities_csv), Path(prepositions_csv)
    table: dict[str, dict[str, float]] = {}
    with p1.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        locations = [h.strip() for h in header[1:]]
        rows = 1
        for row in reader:
            rows += 1
            if not row:
                continue
            table[row[0].strip()] = {
                loc: float(v) if v.strip() else 0.0
                for loc, v in zip(locations, row[1:], strict=True)
            }
    shares: dict[str, dict[str, float]] = {}
    with p2.open(newline="", encoding="utf-8") as fh:
        rows2 = 0
        for record in csv.DictReader(fh):
            rows2 += 1
            loc = record["location"].strip()
            shares[loc] = {}
            for rank in ("first", "second"):
                prep = (record.get(f"{rank}_preposition") or "").strip()
                if prep:
                    shares[loc][prep] = float(record[f"{rank}_share"])
        rows2 += 1
    words = {loc: (("fridge", "refrigerator") if loc == "fridge" else (loc,)) for loc in locations}
    return KnowledgeBase(
        objects=tuple(table),
        locations=words,
        table=table,
        preposition_shares=shares,
        sources=(Source(p1.name, rows), Source(p2.name, rows2)),
    )


def _normalise(values: Mapping[str, float]) -> dict[str, float]:
    total = math.fsum(values.values())
    if total <= 0:
        return {k: 0.0 for k in values}
    return {k: v / total for k, v in values.items()}


def _probability(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise KnowledgeValueError(f"{where}: expected a number in [0, 1], got {value!r}")
    v = float(value)
    if not 0.0 <= v <= 1.0 or math.isnan(v):
        raise KnowledgeValueError(f"{where}: expected a number in [0, 1], got {value!r}")
    return v


def _check_names(kind: str, names: Iterable[str]) -> None:
    seen: set[str] = set()
    for name in names:
        if not isinstance(name, str) or not name:
            raise KnowledgeValueError(f"expected a non-empty {kind} name, got {name!r}")
        if name in seen:
            raise KnowledgeValueError(f"{kind} {name!r} is listed twice; list each {kind} once")
        seen.add(name)


def _check_known(kind: str, name: str, known: set[str], where: str) -> None:
    if name not in known:
        raise KnowledgeValueError(f"{where}: {UnknownNameError(kind, name, known)}")


def _kind_name(kind: type | tuple[type, ...]) -> str:
    names = {list: "a list", dict: "an object", str: "a string", int: "an integer"}
    if isinstance(kind, tuple):
        return " or ".join(names.get(k, k.__name__) for k in kind)
    return names.get(kind, kind.__name__)
