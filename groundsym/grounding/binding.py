"""Binding: the symbol table of a model's binding rule, with the teacher's answers respected.

The rule is the evidence model's claim rule or the pool's optimal assignment
(:func:`~groundsym.grounding.assignment.decide`). Clusters the teacher confirmed as one
place are merged first (:func:`merge_confirmed`); confirmed pairs are always bound and
denied ones never.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError
from groundsym.gaussian import Cluster
from groundsym.grounding.assignment import (
    BIND_THRESHOLD,
    CLAIM_PROBABILITY,
    CONFIRM_MARGIN,
    decide,
    margins,
)
from groundsym.grounding.evidence import EvidenceSettings, log_evidence, normalise
from groundsym.grounding.pool import DEFAULT_FUNCTION, Rows, probability_matrix
from groundsym.symbols import (
    NAME,
    Answer,
    LocationSymbol,
    SymbolTable,
    UnnamedCluster,
    root_of,
)


class GroundingError(InputError):
    """The grounding cannot be computed from the inputs given (no clusters, empty L, ...)."""


def check_locations(locations: Sequence[str]) -> tuple[str, ...]:
    """Return locations as a tuple; GroundingError if empty, duplicated or not lower-case."""
    names = tuple(locations)
    if not names:
        raise GroundingError("expected at least one location to ground, got none")
    for name in names:
        if not isinstance(name, str) or not NAME.match(name):
            raise GroundingError(
                f"expected lower-case PDDL location names, got {name!r}; "
                "write names like 'fridge' or 'shelf-2'"
            )
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise GroundingError(f"location {twice[0]!r} is given twice")
    return names


def cluster_ids(n: int) -> list[str]:
    """Return the ids c0, c1, ... of n clusters."""
    return [f"c{i}" for i in range(n)]


def bind(
    clusters: Sequence[Cluster],
    locations: Sequence[str],
    rows: Rows,
    functions: Mapping[str, str] | None = None,
    *,
    threshold: float | None = None,
    ids: Sequence[str] | None = None,
    answers: Sequence[Answer] = (),
    like: Mapping[str, str] | None = None,
    merged: Mapping[str, str] | None = None,
    model: str = "pool",
    containment: Mapping[str, float] | None = None,
    settings: EvidenceSettings | None = None,
) -> SymbolTable:
    """Return the symbol table binding locations to clusters by a grounding model.

    ``rows`` holds P_L(s | class) for the member classes over ``locations``; ``functions``
    the function of each location ("in" | "on", default :data:`DEFAULT_FUNCTION`);
    ``answers`` earlier teacher answers the binding must respect (clusters confirmed as
    the same place are merged first, see :func:`merge_confirmed`). ``model`` "pool" (the
    default here: the paper's pool and assignment) or "evidence" (the evidence model with
    ``containment`` f_s, see :mod:`~groundsym.grounding.evidence`, and the claim rule);
    ``threshold`` defaults to the model's (:func:`default_threshold`).
    """
    names = check_locations(locations)
    ids = list(ids) if ids is not None else cluster_ids(len(clusters))
    if len(ids) != len(clusters):
        raise ValueError(f"expected {len(clusters)} cluster ids, got {len(ids)}")
    joined, ids, alias, _ = merge_confirmed(clusters, ids, answers, merged)
    if model == "evidence":
        matrix = normalise(log_evidence(joined, rows, names, containment or {}, settings))
    else:
        matrix = probability_matrix(joined, rows, names)
    return bind_matrix(
        joined,
        matrix,
        names,
        functions,
        threshold=threshold,
        ids=ids,
        answers=answers,
        like=like,
        merged=alias,
        model=model,
    )


def default_threshold(model: str) -> float:
    """Return a model's binding threshold: CLAIM_PROBABILITY or the pool's BIND_THRESHOLD."""
    return CLAIM_PROBABILITY if model == "evidence" else BIND_THRESHOLD


def merge_clusters(parts: Sequence[Cluster]) -> Cluster:
    """Return one cluster holding every component, member and observation of parts."""
    if len(parts) == 1:
        return parts[0]
    members: dict[str, float] = {}
    for part in parts:
        for label, weight in part.members.items():
            members[label] = members.get(label, 0.0) + weight
    return Cluster.from_components(
        np.concatenate([p.weights for p in parts]),
        np.concatenate([p.means for p in parts]),
        np.concatenate([p.covs for p in parts]),
        members,
        sum(p.enclosed for p in parts),
        sum(p.known for p in parts),
    )


def merge_confirmed(
    clusters: Sequence[Cluster],
    ids: Sequence[str],
    answers: Sequence[Answer],
    merged: Mapping[str, str] | None = None,
) -> tuple[list[Cluster], list[str], dict[str, str], dict[str, list[str]]]:
    """Return the clusters with those the teacher confirmed as one place merged into one.

    When the teacher says yes to "is this cluster the fridge?" for a second cluster, both
    are parts of the fridge (a tall fridge's shelves can fall into separate clusters): the
    later one is merged into the first (its id is kept). A cluster is one place, so only
    its first yes counts. ``merged`` holds earlier merges {merged id: kept id}. Returns
    (clusters, ids, all merges, {kept id: ids merged into it now, itself first}).
    """
    alias = dict(merged or {})

    present = set(ids)
    primary_of: dict[str, str] = {}
    symbol_of: dict[str, str] = {}
    groups: dict[str, list[str]] = {}
    for answer in answers:
        if not answer.answer:
            continue
        cid = root_of(alias, answer.cluster)
        if cid not in present or cid in symbol_of:
            continue
        symbol_of[cid] = answer.symbol
        primary = primary_of.setdefault(answer.symbol, cid)
        if primary != cid:
            alias[cid] = primary
            groups.setdefault(primary, [primary]).append(cid)
    if not groups:
        return list(clusters), list(ids), alias, {}
    by_id = dict(zip(ids, clusters, strict=True))
    result: list[Cluster] = []
    kept: list[str] = []
    for cid in ids:
        if root_of(alias, cid) != cid:
            continue
        if cid in groups:
            result.append(merge_clusters([by_id[k] for k in groups[cid]]))
        else:
            result.append(by_id[cid])
        kept.append(cid)
    return result, kept, alias, groups


def bind_matrix(
    clusters: Sequence[Cluster],
    matrix: NDArray[np.float64],
    locations: Sequence[str],
    functions: Mapping[str, str] | None = None,
    *,
    threshold: float | None = None,
    ids: Sequence[str] | None = None,
    answers: Sequence[Answer] = (),
    like: Mapping[str, str] | None = None,
    merged: Mapping[str, str] | None = None,
    model: str = "pool",
) -> SymbolTable:
    """Return the symbol table of a model's binding rule on a given probability matrix.

    Clusters the answers confirm as one place are merged first (:func:`merge_confirmed`).
    The row of a merged cluster is, under the pool, the weight-weighted mean of its parts'
    rows (the pool is linear in the members); under the evidence model the normalised
    product of its parts' rows (their evidence adds up).
    """
    if threshold is None:
        threshold = default_threshold(model)
    names = tuple(locations)
    ids = list(ids) if ids is not None else cluster_ids(len(clusters))
    functions = dict(functions or {})
    weight_of = {cid: c.weight for cid, c in zip(ids, clusters, strict=True)}
    row_of = {cid: np.asarray(matrix[i], dtype=np.float64) for i, cid in enumerate(ids)}
    clusters, ids, alias, groups = merge_confirmed(clusters, ids, answers, merged)
    rows_now = []
    for cid in ids:
        parts = groups.get(cid, [cid])
        if model == "evidence" and len(parts) > 1:
            logs = sum(np.log(np.clip(row_of[k], 1e-300, None)) for k in parts)
            rows_now.append(normalise(np.atleast_2d(logs))[0])
            continue
        total = sum(weight_of[k] for k in parts)
        rows_now.append(sum(weight_of[k] * row_of[k] for k in parts) / total)
    matrix = np.array(rows_now).reshape(len(ids), len(names))

    index_of_cluster = {cid: i for i, cid in enumerate(ids)}
    index_of_symbol = {s: j for j, s in enumerate(names)}
    yes: list[tuple[int, int]] = []
    no: list[tuple[int, int]] = []
    for answer in answers:
        ci = index_of_cluster.get(root_of(alias, answer.cluster))
        si = index_of_symbol.get(answer.symbol)
        if ci is None or si is None:
            continue  # about a cluster or symbol that is no longer in the table
        if answer.answer and any(c == ci for c, _ in yes):
            continue  # a cluster is one place: its first yes counts
        (yes if answer.answer else no).append((ci, si))
    positions = np.array([c.mean[:2] for c in clusters]).reshape(len(clusters), 2)
    binding = decide(model, matrix, threshold, yes, no, positions)
    symbols = []
    unnamed = []
    for i, cluster in enumerate(clusters):
        if i in binding:
            s = names[binding[i]]
            symbols.append(
                LocationSymbol.from_cluster(
                    s,
                    cluster,
                    float(np.clip(matrix[i, binding[i]], 0.0, 1.0)),
                    functions.get(s, DEFAULT_FUNCTION),
                    ids[i],
                )
            )
        else:
            best = float(np.clip(matrix[i].max(), 0.0, 1.0)) if names else 0.0
            unnamed.append(UnnamedCluster.from_cluster(cluster, best, ids[i]))
    table_matrix = {
        ids[i]: {s: float(matrix[i, j]) for j, s in enumerate(names)} for i in range(len(clusters))
    }
    return SymbolTable(
        tuple(symbols),
        tuple(unnamed),
        table_matrix,
        names,
        dict(like or {}),
        tuple(answers),
        threshold,
        {s: functions.get(s, DEFAULT_FUNCTION) for s in names},
        alias,
        model,
    )


def table_matrix(table: SymbolTable) -> tuple[list[str], NDArray[np.float64]]:
    """Return (cluster ids, matrix (clusters, table.locations)) of the table's probabilities."""
    ids = [r.cluster for r in table.regions()]
    matrix = np.array(
        [[table.matrix.get(cid, {}).get(s, 0.0) for s in table.locations] for cid in ids]
    ).reshape(len(ids), len(table.locations))
    return ids, matrix


def table_binding(table: SymbolTable) -> tuple[list[str], NDArray[np.float64], dict[int, int]]:
    """Return (cluster ids, matrix, binding {cluster index: symbol index}) of the table."""
    ids, matrix = table_matrix(table)
    index = {cid: i for i, cid in enumerate(ids)}
    where = {s: j for j, s in enumerate(table.locations)}
    binding = {index[s.cluster]: where[s.name] for s in table.symbols if s.name in where}
    return ids, matrix, binding


def uncertain(table: SymbolTable, margin: float = CONFIRM_MARGIN) -> list[str]:
    """Return the ids of the bound clusters whose margin is below margin and unconfirmed."""
    ids, matrix, binding = table_binding(table)
    confirmed = {(a.cluster, a.symbol) for a in table.answers if a.answer}
    result = []
    for c, value in margins(matrix, binding).items():
        name = table.locations[binding[c]]
        if value < margin and (ids[c], name) not in confirmed:
            result.append(ids[c])
    return result


def table_clusters(table: SymbolTable) -> list[Cluster]:
    """Return the table's clusters (named first, then unnamed) as Cluster values."""
    return [r.to_cluster(r.members) for r in table.regions()]
