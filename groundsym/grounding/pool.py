"""The linear opinion pool: P(symbol | cluster) from the members' P_L rows (paper Section IV).

For each cluster and each symbol s of the location set L,

    P(s | cluster) = Σ_o w_o · P_L(s | label_o) / Σ_o w_o

with P_L eq. 6 restricted to L and w_o the member's weight in memory. Members the
knowledge base knows nothing about (no row, or a row that sums to 0 over L) give no
opinion and are left out of both sums. Negative evidence falls out of the pool: a cluster
full of cups is unlikely to be the fridge.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Final

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import KnowledgeBaseError, UnknownNameError
from groundsym.gaussian import Cluster
from groundsym.ontology import Ontology

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase

#: Default function of a location the knowledge base has no preposition statistics for.
DEFAULT_FUNCTION: Final = "on"

#: P_L rows: object class -> {location: P_L(location | class)} over the location set L.
Rows = Mapping[str, Mapping[str, float]]


def opinion_pool(
    members: Mapping[str, float], rows: Rows, locations: Sequence[str]
) -> dict[str, float]:
    """Return P(s | cluster) for each s of locations: the members' weighted mean of P_L(s | o).

    Members without a row in rows, or whose row sums to 0 over locations, are left out;
    when no member gives an opinion every probability is 0.
    """
    total = 0.0
    pooled = np.zeros(len(locations))
    for label, weight in members.items():
        row = rows.get(label)
        if row is None or weight <= 0:
            continue
        values = np.array([float(row.get(s, 0.0)) for s in locations])
        mass = float(values.sum())
        if mass <= 0:
            continue
        pooled += weight * values / mass
        total += weight
    if total > 0:
        pooled /= total
    return {s: float(p) for s, p in zip(locations, pooled, strict=True)}


def probability_matrix(
    clusters: Sequence[Cluster], rows: Rows, locations: Sequence[str]
) -> NDArray[np.float64]:
    """Return the (clusters, locations) matrix of P(s | cluster) by the opinion pool."""
    matrix = np.zeros((len(clusters), len(locations)))
    for i, cluster in enumerate(clusters):
        pooled = opinion_pool(cluster.members, rows, locations)
        matrix[i] = [pooled[s] for s in locations]
    return matrix


def kb_rows(
    kb: KnowledgeBase,
    labels: Iterable[str],
    locations: Sequence[str],
    like: Mapping[str, str] | None = None,
    ontology: Ontology | None = None,
) -> Rows:
    """Return P_L rows over locations for each label the knowledge base can answer.

    A label the knowledge base has no row for is answered through the class ontology
    (default: the shipped kitchen ontology): a plate gets the pooled row of the known
    tableware. A location in ``like`` borrows the column of the location it maps to (eq. 6
    with that column counted once more); a location the knowledge base has no column for
    and no ``like`` for gets 0. Labels nothing can answer are left out.
    """
    tree = Ontology.default() if ontology is None else ontology
    like = dict(like or {})
    known = set(kb.location_names())
    base = [like.get(s, s) for s in locations]
    asked = sorted({b for b in base if b in known})
    rows: dict[str, dict[str, float]] = {}
    if not asked:
        return rows
    for label in sorted(set(labels)):
        try:
            probabilities = dict(kb.answer(label, asked, tree).probabilities)
        except (KnowledgeBaseError, UnknownNameError, KeyError):
            continue
        values = [float(probabilities.get(b, 0.0)) if b in known else 0.0 for b in base]
        total = sum(values)
        if total <= 0:
            continue
        rows[label] = {s: v / total for s, v in zip(locations, values, strict=True)}
    return rows


def kb_functions(
    kb: KnowledgeBase, locations: Sequence[str], like: Mapping[str, str] | None = None
) -> dict[str, str]:
    """Return the function ("in" | "on") of each location from the preposition statistics."""
    like = dict(like or {})
    known = set(kb.location_names())
    result: dict[str, str] = {}
    for s in locations:
        base = like.get(s, s)
        result[s] = kb.function(base) if base in known else DEFAULT_FUNCTION
    return result
