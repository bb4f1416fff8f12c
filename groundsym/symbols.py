"""Grounded location symbols: a name bound to a region of support locations.

A :class:`LocationSymbol` is a PDDL location constant (``fridge``) grounded in space: the
Gaussian components of the cluster it was bound to (its *region*), the probability of the
binding, and its *function* (``in`` — a container that must be open to put things in —
or ``on`` — a surface). A :class:`SymbolTable` holds every symbol, the clusters that stayed
unnamed, the full probability matrix and the teacher's answers; it is what
``symbols.json`` stores and what every later stage reads.

Region membership, putdown candidates and the protocols other stages use are defined in
:mod:`groundsym.region`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import SourceError, UnknownNameError
from groundsym.files import decode_text, parse_json, write_json_atomic
from groundsym.gaussian import Cluster, frozen_array, moment_merge
from groundsym.observation import NAME
from groundsym.region import (
    MEMBERSHIP_QUANTILE,
    REGION_TOLERANCE,
    UNKNOWN,
    GaussianRegion,
    containing,
    locate,
)

#: The functions a location can have: put things ``in`` it (a container) or ``on`` it.
FUNCTIONS: Final = ("in", "on")
#: The grounding models a table's matrix can come from (see :mod:`groundsym.grounding`).
MODELS: Final = ("evidence", "pool")


class SymbolFileError(SourceError):
    """A symbols file is not valid JSON or does not follow the symbols.json format."""


def _positive_weights(weights: NDArray[np.float64]) -> None:
    if np.any(weights <= 0):
        raise ValueError(f"region weights must be positive, got {weights.tolist()}")


def _frozen_members(members: Mapping[str, float]) -> Mapping[str, float]:
    clean: dict[str, float] = {}
    for label, weight in members.items():
        if not isinstance(label, str) or not label:
            raise ValueError(f"member labels must be non-empty strings, got {label!r}")
        value = float(weight)
        if not math.isfinite(value) or value < 0:
            raise ValueError(f"member weight of {label!r} must be >= 0, got {weight!r}")
        clean[label] = value
    return MappingProxyType(clean)


def _region_json(
    weights: NDArray[np.float64], means: NDArray[np.float64], covs: NDArray[np.float64]
) -> dict[str, Any]:
    return {"weights": weights.tolist(), "means": means.tolist(), "covs": covs.tolist()}


@dataclass(frozen=True, slots=True, eq=False)
class LocationSymbol(GaussianRegion):
    """A location constant grounded in space: name, binding probability, function, region.

    ``weights`` (n,), ``means`` (n, 3) and ``covs`` (n, 3, 3) are the Gaussian components
    of the bound cluster (world frame, metres, m²); ``mean`` and ``cov`` their
    moment-preserving merge. ``members`` maps each object class to its weight in the
    cluster. ``cluster`` is the cluster's id in the table's matrix; the ids of clusters
    merged into it are in the table's ``merged``. ``enclosed`` and ``known`` are the
    weights of its observations behind a door or in a drawer, and of those whose
    containment is known (see :class:`groundsym.gaussian.Cluster`).
    """

    name: str
    probability: float
    function: str
    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    members: Mapping[str, float] = field(default_factory=dict)
    cluster: str = ""
    enclosed: float = 0.0
    known: float = 0.0
    mean: NDArray[np.float64] = field(init=False)
    cov: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME.match(self.name):
            raise ValueError(f"a symbol name must be a lower-case PDDL name, got {self.name!r}")
        if self.name == UNKNOWN:
            raise ValueError(f"{UNKNOWN!r} is reserved for positions no symbol contains")
        if self.function not in FUNCTIONS:
            raise ValueError(
                f"function of {self.name!r} must be 'in' or 'on', got {self.function!r}"
            )
        _init_region(self)

    @classmethod
    def from_cluster(
        cls, name: str, cluster: Cluster, probability: float, function: str, cid: str = ""
    ) -> LocationSymbol:
        """Return the symbol name bound to cluster with this probability and function."""
        return cls(
            name,
            probability,
            function,
            cluster.weights,
            cluster.means,
            cluster.covs,
            cluster.members,
            cid,
            cluster.enclosed,
            cluster.known,
        )

    def to_json(self) -> dict[str, Any]:
        """Return the symbol as its entry of symbols.json."""
        return {
            "name": self.name,
            "cluster": self.cluster,
            "probability": self.probability,
            "function": self.function,
            "region": _region_json(self.weights, self.means, self.covs),
            "members": dict(self.members),
            **_containment_json(self),
        }

    def to_cluster(self, members: Mapping[str, float]) -> Cluster:
        """Return the region as a Cluster with these members and its containment."""
        return _cluster_of(self, members)


@dataclass(frozen=True, slots=True, eq=False)
class UnnamedCluster(GaussianRegion):
    """A cluster no symbol was bound to: its region, members and best pooled probability."""

    probability: float
    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    members: Mapping[str, float] = field(default_factory=dict)
    cluster: str = ""
    enclosed: float = 0.0
    known: float = 0.0
    mean: NDArray[np.float64] = field(init=False)
    cov: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        _init_region(self)

    @classmethod
    def from_cluster(cls, cluster: Cluster, probability: float, cid: str = "") -> UnnamedCluster:
        """Return the unnamed cluster with its best probability."""
        return cls(
            probability,
            cluster.weights,
            cluster.means,
            cluster.covs,
            cluster.members,
            cid,
            cluster.enclosed,
            cluster.known,
        )

    def to_json(self) -> dict[str, Any]:
        """Return the cluster as its entry of the ``unnamed`` list of symbols.json."""
        return {
            "cluster": self.cluster,
            "probability": self.probability,
            "region": _region_json(self.weights, self.means, self.covs),
            "members": dict(self.members),
            **_containment_json(self),
        }

    def to_cluster(self, members: Mapping[str, float]) -> Cluster:
        """Return the region as a Cluster with these members and its containment."""
        return _cluster_of(self, members)


Region = LocationSymbol | UnnamedCluster


def _containment_json(region: Region) -> dict[str, float]:
    return {"enclosed": region.enclosed, "known": region.known} if region.known > 0 else {}


def _cluster_of(region: Region, members: Mapping[str, float]) -> Cluster:
    return Cluster.from_components(
        region.weights, region.means, region.covs, members, region.enclosed, region.known
    )


def _init_region(region: LocationSymbol | UnnamedCluster) -> None:
    probability = float(region.probability)
    if not 0.0 <= probability <= 1.0 + 1e-9:
        raise ValueError(f"probability must be in [0, 1], got {region.probability!r}")
    object.__setattr__(region, "probability", probability)
    weights = frozen_array(region.weights, (None,), "region weights")
    n = weights.shape[0]
    if n == 0:
        raise ValueError("a region holds at least one component")
    _positive_weights(weights)
    means = frozen_array(region.means, (n, 3), "region means")
    covs = frozen_array(region.covs, (n, 3, 3), "region covs")
    try:
        np.linalg.cholesky(covs)
    except np.linalg.LinAlgError:
        raise ValueError("region covariances must be symmetric positive-definite") from None
    object.__setattr__(region, "weights", weights)
    object.__setattr__(region, "means", means)
    object.__setattr__(region, "covs", covs)
    object.__setattr__(region, "members", _frozen_members(region.members))
    if not isinstance(region.cluster, str):
        raise ValueError(f"cluster id must be a string, got {region.cluster!r}")
    for what in ("enclosed", "known"):
        value = getattr(region, what)
        if not _is_number(value) or not math.isfinite(value) or value < 0:
            raise ValueError(f"{what} weight must be a number >= 0, got {value!r}")
        object.__setattr__(region, what, float(value))
    if region.enclosed > region.known * (1 + 1e-9) + 1e-12:
        raise ValueError(
            f"enclosed weight {region.enclosed} exceeds the known weight {region.known}"
        )
    _, mean, cov = moment_merge(weights, means, covs)
    mean.setflags(write=False)
    cov.setflags(write=False)
    object.__setattr__(region, "mean", mean)
    object.__setattr__(region, "cov", cov)


@dataclass(frozen=True, slots=True)
class Answer:
    """A teacher's answer to "is this cluster the SYMBOL?"."""

    cluster: str
    symbol: str
    answer: bool

    def to_json(self) -> dict[str, Any]:
        """Return the answer as its entry of symbols.json's teacher record."""
        return {"cluster": self.cluster, "symbol": self.symbol, "answer": self.answer}


def root_of(merged: Mapping[str, str], cid: str) -> str:
    """Return the id cluster cid lives on as after the merges {merged id: kept id} (cid if none)."""
    seen = set()
    while cid in merged and cid not in seen:
        seen.add(cid)
        cid = merged[cid]
    return cid


def _frozen_matrix(matrix: Mapping[str, Mapping[str, float]]) -> Mapping[str, Mapping[str, float]]:
    return MappingProxyType(
        {
            str(cid): MappingProxyType({str(s): float(p) for s, p in row.items()})
            for cid, row in matrix.items()
        }
    )


@dataclass(frozen=True, slots=True, eq=False)
class SymbolTable:
    """The grounded location symbols, the unnamed clusters, the matrix and the teacher's answers.

    ``matrix`` maps each cluster id to P(symbol | cluster) for every symbol of
    ``locations`` (the set L the binding was made over; default: the symbols' names).
    ``functions`` gives the function of every location of L (default: the symbols' own).
    ``like`` maps a name the knowledge base has no column for to the symbol whose column it
    borrows. ``answers`` are the teacher's answers, in the order they were given;
    ``threshold`` the binding threshold. ``merged`` maps the id of a cluster that is part
    of a place made of several clusters (grouped by the evidence, or confirmed by the
    teacher) to the id of the cluster it was merged into. ``model`` is the grounding model
    the matrix comes from: "evidence" (P(s | c) of the evidence model, bound by the claim
    rule) or "pool" (the paper's opinion pool, bound by an optimal assignment).
    """

    symbols: tuple[LocationSymbol, ...]
    unnamed: tuple[UnnamedCluster, ...] = ()
    matrix: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    locations: tuple[str, ...] = ()
    like: Mapping[str, str] = field(default_factory=dict)
    answers: tuple[Answer, ...] = ()
    threshold: float = 0.1
    functions: Mapping[str, str] = field(default_factory=dict)
    merged: Mapping[str, str] = field(default_factory=dict)
    model: str = "pool"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")
        object.__setattr__(self, "symbols", tuple(self.symbols))
        object.__setattr__(self, "unnamed", tuple(self.unnamed))
        object.__setattr__(self, "locations", tuple(self.locations))
        object.__setattr__(self, "answers", tuple(self.answers))
        object.__setattr__(self, "matrix", _frozen_matrix(self.matrix))
        object.__setattr__(self, "like", MappingProxyType(dict(self.like)))
        object.__setattr__(self, "merged", MappingProxyType(dict(self.merged)))
        functions = {s.name: s.function for s in self.symbols} | dict(self.functions)
        object.__setattr__(self, "functions", MappingProxyType(functions))
        if not self.locations:  # a table built by hand: L is its symbols
            object.__setattr__(self, "locations", tuple(s.name for s in self.symbols))
        names = [s.name for s in self.symbols]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"symbol {twice[0]!r} is bound twice")
        ids = [r.cluster for r in self.regions() if r.cluster]
        if len(ids) != len(set(ids)):
            raise ValueError("cluster ids must be unique")
        for name, function in self.functions.items():
            if function not in FUNCTIONS:
                raise ValueError(f"function of {name!r} must be 'in' or 'on', got {function!r}")

    def root(self, cid: str) -> str:
        """Return the id of the cluster that cluster cid was merged into (cid if none)."""
        return root_of(self.merged, cid)

    def parts(self, cid: str) -> tuple[str, ...]:
        """Return the sorted ids of the clusters merged into region cid (not cid itself)."""
        return tuple(sorted(k for k in self.merged if self.root(k) == cid))

    def names(self) -> tuple[str, ...]:
        """Return the names of the bound symbols, in table order."""
        return tuple(s.name for s in self.symbols)

    def get(self, name: str) -> LocationSymbol:
        """Return the symbol called name; UnknownNameError (with did-you-mean) if none is."""
        for symbol in self.symbols:
            if symbol.name == name:
                return symbol
        raise UnknownNameError("location symbol", name, self.names())

    def __contains__(self, name: object) -> bool:
        return any(s.name == name for s in self.symbols)

    def __iter__(self) -> Any:
        return iter(self.symbols)

    def __len__(self) -> int:
        return len(self.symbols)

    def regions(self) -> tuple[Region, ...]:
        """Return every cluster of the table, named ones first."""
        return (*self.symbols, *self.unnamed)

    def region(self, cid: str) -> Region:
        """Return the named or unnamed cluster with id cid; UnknownNameError if none has it."""
        for region in self.regions():
            if region.cluster == cid:
                return region
        raise UnknownNameError("cluster", cid, [r.cluster for r in self.regions()])

    def containing(
        self,
        position: ArrayLike,
        quantile: float = MEMBERSHIP_QUANTILE,
        tolerance: float = REGION_TOLERANCE,
    ) -> list[str]:
        """Return the names of the symbols whose regions contain position, nearest first."""
        return containing(self.symbols, position, quantile, tolerance)

    def locate(
        self,
        position: ArrayLike,
        quantile: float = MEMBERSHIP_QUANTILE,
        tolerance: float = REGION_TOLERANCE,
    ) -> str:
        """Return the symbol whose region contains position (the nearest one), or "unknown"."""
        return locate(self.symbols, position, quantile, tolerance)

    def function(self, name: str) -> str:
        """Return the function ("in" | "on") of the symbol or location name."""
        if name in self:
            return self.get(name).function
        if name in self.functions:
            return self.functions[name]
        raise UnknownNameError("location symbol", name, self.names())

    def question_count(self) -> int:
        """Return how many questions the teacher has answered for this table."""
        return len(self.answers)

    def to_json(self) -> dict[str, Any]:
        """Return the table as the JSON object of symbols.json."""
        return {
            "symbols": [s.to_json() for s in self.symbols],
            "unnamed": [u.to_json() for u in self.unnamed],
            "matrix": {cid: dict(row) for cid, row in self.matrix.items()},
            "locations": list(self.locations),
            "functions": dict(self.functions),
            "like": dict(self.like),
            "merged": dict(self.merged),
            "model": self.model,
            "threshold": self.threshold,
            "teacher": {
                "questions": len(self.answers),
                "answers": [a.to_json() for a in self.answers],
            },
        }

    def save(self, path: str | Path) -> None:
        """Write the table to path as symbols.json, atomically (temp file, then rename)."""
        write_json_atomic(path, self.to_json())

    @classmethod
    def from_json(cls, data: Any, path: str | Path | None = None) -> SymbolTable:
        """Return the table of a symbols.json object; SymbolFileError if it is malformed."""
        return _table_from_json(data, path)

    @classmethod
    def load(cls, path: str | Path) -> SymbolTable:
        """Return the table stored in the symbols.json file at path."""
        file = Path(path)
        try:
            data = file.read_bytes()
        except FileNotFoundError:
            raise SymbolFileError(
                "no such symbols file; ground a memory into it first (`groundsym ground`)",
                file,
            ) from None
        except OSError as exc:
            raise SymbolFileError(f"cannot read the symbols file: {exc.strerror}", file) from None
        text = decode_text(data, file, SymbolFileError, "a JSON symbols file")
        return _table_from_json(parse_json(text, file, SymbolFileError), file)


def _expect(condition: bool, message: str, path: str | Path | None) -> None:
    if not condition:
        raise SymbolFileError(message, path)


def _region_from_json(entry: Any, what: str, path: str | Path | None) -> dict[str, Any]:
    _expect(isinstance(entry, dict), f"expected {what} to be a JSON object", path)
    region = entry.get("region")
    _expect(
        isinstance(region, dict) and {"weights", "means", "covs"} <= set(region),
        f'expected {what} to have a "region" with "weights", "means" and "covs"',
        path,
    )
    members = entry.get("members", {})
    _expect(isinstance(members, dict), f'expected the "members" of {what} to be an object', path)
    return {
        "probability": entry.get("probability", 0.0),
        "weights": region["weights"],
        "means": region["means"],
        "covs": region["covs"],
        "members": members,
        "cluster": str(entry.get("cluster", "")),
        "enclosed": entry.get("enclosed", 0.0),
        "known": entry.get("known", 0.0),
    }


def _shown(value: Any) -> str:
    """Return a short JSON rendering of value for a message."""
    text = json.dumps(value) if not isinstance(value, str | int | float) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _list_of(value: Any, what: str, path: str | Path | None) -> list[Any]:
    _expect(isinstance(value, list), f"expected {what} to be a list, got {_shown(value)}", path)
    result: list[Any] = value
    return result


def _names_map(value: Any, what: str, example: str, path: str | Path | None) -> dict[str, str]:
    _expect(
        isinstance(value, dict) and all(isinstance(v, str) for v in value.values()),
        f"expected {what} to be an object of names {example}, got {_shown(value)}",
        path,
    )
    result: dict[str, str] = value
    return result


def _answer_from_json(entry: Any, index: int, path: str | Path | None) -> Answer:
    _expect(
        isinstance(entry, dict)
        and isinstance(entry.get("cluster"), str)
        and isinstance(entry.get("symbol"), str)
        and isinstance(entry.get("answer"), bool),
        f"expected the teacher's answer {index + 1} to be "
        f'{{"cluster": "c0", "symbol": "fridge", "answer": true}}, got {_shown(entry)}',
        path,
    )
    return Answer(entry["cluster"], entry["symbol"], entry["answer"])


def _model_of(value: Any, path: str | Path | None) -> str:
    _expect(
        value in MODELS,
        f'expected "model" to be one of {", ".join(MODELS)}, got {_shown(value)}',
        path,
    )
    return str(value)


def _table_from_json(data: Any, path: str | Path | None) -> SymbolTable:
    _expect(
        isinstance(data, dict) and "symbols" in data,
        'expected a JSON object with a "symbols" list (the symbols.json format)',
        path,
    )
    _expect(isinstance(data["symbols"], list), 'expected "symbols" to be a list', path)
    unnamed_data = data.get("unnamed", [])
    _expect(isinstance(unnamed_data, list), 'expected "unnamed" to be a list', path)
    try:
        symbols = []
        for i, entry in enumerate(data["symbols"]):
            fields = _region_from_json(entry, f"symbol {i + 1}", path)
            _expect("name" in entry, f'expected symbol {i + 1} to have a "name"', path)
            fields["cluster"] = fields["cluster"] or f"c{i}"
            symbols.append(
                LocationSymbol(name=entry["name"], function=entry.get("function", "on"), **fields)
            )
        unnamed = []
        for j, entry in enumerate(unnamed_data):
            fields = _region_from_json(entry, f"unnamed cluster {j + 1}", path)
            fields["cluster"] = fields["cluster"] or f"c{len(symbols) + j}"
            unnamed.append(UnnamedCluster(**fields))
        teacher = data.get("teacher", {})
        _expect(isinstance(teacher, dict), 'expected "teacher" to be an object', path)
        answers = tuple(
            _answer_from_json(a, k, path)
            for k, a in enumerate(
                _list_of(teacher.get("answers", []), '"answers" of "teacher"', path)
            )
        )
        matrix = data.get("matrix", {})
        _expect(isinstance(matrix, dict), 'expected "matrix" to be an object', path)
        for cid, row in matrix.items():
            _expect(
                isinstance(row, dict) and all(_is_number(p) for p in row.values()),
                f"expected matrix row {cid!r} to be an object of probabilities "
                f'{{"fridge": 0.7, ...}}, got {_shown(row)}',
                path,
            )
        locations = data.get("locations")
        if locations is None:
            locations = sorted(
                {s for row in matrix.values() for s in row} | {s.name for s in symbols}
            )
        _expect(
            isinstance(locations, list) and all(isinstance(n, str) for n in locations),
            f'expected "locations" to be a list of names ["fridge", ...], got {_shown(locations)}',
            path,
        )
        threshold = data.get("threshold", 0.1)
        _expect(
            _is_number(threshold),
            f'expected "threshold" to be a number, got {_shown(threshold)}',
            path,
        )
        return SymbolTable(
            tuple(symbols),
            tuple(unnamed),
            matrix,
            tuple(locations),
            _names_map(data.get("like", {}), '"like"', '{"shelf2": "shelf", ...}', path),
            answers,
            float(threshold),
            _names_map(data.get("functions", {}), '"functions"', '{"fridge": "in", ...}', path),
            _names_map(data.get("merged", {}), '"merged"', '{"c3": "c0", ...}', path),
            _model_of(data.get("model", "pool"), path),
        )
    except SymbolFileError:
        raise
    except KeyError as exc:
        raise SymbolFileError(
            f"invalid symbols file: missing field {exc.args[0]!r}", path
        ) from None
    except (ValueError, TypeError) as exc:
        raise SymbolFileError(f"invalid symbols file: {exc}", path) from None


def table_of(
    symbols: Iterable[LocationSymbol], unnamed: Sequence[UnnamedCluster] = ()
) -> SymbolTable:
    """Return a table of these symbols (ids c0, c1, ... where missing), matrix from their P."""
    named = [s if s.cluster else replace(s, cluster=f"c{i}") for i, s in enumerate(symbols)]
    matrix = {s.cluster: {s.name: s.probability} for s in named}
    return SymbolTable(tuple(named), tuple(unnamed), matrix, tuple(s.name for s in named))
