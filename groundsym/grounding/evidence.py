"""The evidence model: P(symbol | cluster) from what a cluster holds, how it was reached, and where.

The paper's linear opinion pool (:mod:`~groundsym.grounding.pool`) averages the members'
P_L(s | o). Every row of the knowledge base puts most of its mass on the table ("on the
table" is the commonest context of nearly every object), so the pool calls most surfaces
a table. The evidence model instead asks how likely the cluster's contents, its
containment, its height and what stands above it are under each symbol s of L, and
combines them by Bayes' rule under a uniform prior over L:

    log P(s | c) = m · Σ_o q_c(o) log P(o | s)                          (what it holds)
                 + n_c · [e_c log f_s + (1 − e_c) log(1 − f_s)]         (containment)
                 + h · log p(z_c | s)                                   (support height)
                 + k · log P(above_c | s)                               (stacking)
                 − log Z_c

* **What it holds (co-occurrence).** q_c(o) is class o's share of the cluster's weight.
  P(o | s) ∝ P_L(s | o) · π(o) turns the knowledge base's P_L(s | o) around by Bayes'
  rule, π(o) being o's share of all the clusters' weight: milk, juice and beer *together*
  say fridge, where the pool would add three votes for the table. m = :attr:`profile`
  counts the profile as that many observations (1 by default: the knowledge base speaks
  of households in general, not of this one).
* **Containment.** e_c is the share of the cluster's observations for which the robot had
  to open a door or a drawer (:attr:`groundsym.observation.Observation.enclosed`), n_c
  their weight, at most :attr:`containment`; f_s is the knowledge base's share of "in"
  among the "in" and "on" contexts of s ("in the fridge", "on the table"), clipped to
  [:data:`CONTAINMENT_CLIP`, 1 − :data:`CONTAINMENT_CLIP`]. A cluster with no known
  containment gets no term.
* **Support height.** z_c is the height (m) of the cluster's mean, the centre of what
  stands on the support. :data:`SUPPORT_HEIGHTS` gives the usual height of the support
  of the locations that have one (a dining table's top is 0.68-0.80 m high, a kitchen
  worktop's 0.84-0.96 m); p(z | s) is uniform over the heights of centres on such a top
  (:data:`CENTRE_ABOVE` above it) with soft edges, mixed with a floor
  (:attr:`height_floor`) of a uniform height in [0, :data:`ROOM_HEIGHT`]; a location
  without one (a shelf, a cupboard: boards at any height) gets the uniform height alone.
* **Stacking.** above_c says whether another cluster lies directly over this one: within
  :data:`STACK_REACH` m horizontally and :data:`STACK_BELOW` to :data:`STACK_ABOVE` m
  higher. :data:`STACKED` gives P(above | s): nothing stands over a table, a drawer is
  under its worktop, a board of a cabinet under the next.

The weights m, n_c's cap, h and k are :class:`EvidenceSettings`. The default model is
this one; ``model="pool"`` keeps the paper's pool and its one-to-one assignment.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
from numpy.typing import NDArray

from groundsym.gaussian import Cluster
from groundsym.grounding.pool import Rows
from groundsym.symbols import MODELS as MODELS

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase

#: The model :func:`groundsym.grounding.ground` uses unless told otherwise.
DEFAULT_MODEL: Final = "evidence"
#: Usual height (m) of the support of a location, from common furniture sizes: a dining
#: table's top, a kitchen worktop, the bottom of a drawer under a worktop. Locations not
#: listed have supports at any height.
SUPPORT_HEIGHTS: Final[Mapping[str, tuple[float, float]]] = {
    "table": (0.68, 0.80),
    "counter": (0.84, 0.96),
    "drawer": (0.40, 0.90),
}
#: How high (m) above its support the centre of an object stands: a knife lies flat, a
#: bottle of wine stands 0.29 m tall.
CENTRE_ABOVE: Final = (0.01, 0.15)
#: Softness (m) of the edges of a height band.
HEIGHT_EDGE: Final = 0.03
#: Heights (m) a support can have at all: p(z | s) of a location without a band.
ROOM_HEIGHT: Final = 2.2
#: P(another support directly above | s): nothing stands over a table, a wall cupboard
#: may hang over a worktop, a drawer lies under its worktop, boards are under boards.
STACKED: Final[Mapping[str, float]] = {
    "table": 0.05,
    "counter": 0.3,
    "drawer": 0.8,
    "shelf": 0.6,
    "cupboard": 0.6,
    "fridge": 0.6,
}
#: P(above | s) of a location not in :data:`STACKED`.
STACKED_DEFAULT: Final = 0.5
#: A cluster is over another when their components come this close horizontally (m)...
STACK_REACH: Final = 0.25
#: ... and its height is this much (m) above the other's, at least and at most.
STACK_BELOW: Final = 0.15
STACK_ABOVE: Final = 0.8
#: f_s is kept this far from 0 and 1: a fridge's door may have been open already.
CONTAINMENT_CLIP: Final = 0.05
#: Clusters stacked in one footprint may be one place (the boards of a cabinet or a
#: shelving unit) when at most this far apart in height (m).
JOIN_RISE: Final = 1.2
#: Clusters on one support side by side: heights within this (m), components this close.
SIDE_HEIGHT: Final = 0.05
SIDE_REACH: Final = 0.3
#: Floor of a class's P(o | s), so that one unexpected member is not a veto.
PROFILE_FLOOR: Final = 1e-3


@dataclass(frozen=True, slots=True)
class EvidenceSettings:
    """The weights of the evidence model (see the module's equation)."""

    #: m: how many observations the class profile counts as.
    profile: float = 1.0
    #: the most observations' containment counts as (n_c ≤ this).
    containment: float = 5.0
    #: h: weight of the support height.
    height: float = 1.0
    #: k: weight of the stacking.
    stacking: float = 1.0
    #: share of p(z | s) that is a uniform height (the rest is the band).
    height_floor: float = 0.05


def kb_containment(
    kb: KnowledgeBase, locations: Sequence[str], like: Mapping[str, str] | None = None
) -> dict[str, float]:
    """Return f_s, the share of "in" among the "in" and "on" contexts of each location.

    A location the knowledge base has no statistics for (and no ``like``) gets 0.5.
    """
    like = dict(like or {})
    known = set(kb.location_names())
    result = {}
    for s in locations:
        base = like.get(s, s)
        shares = kb.prepositions(base) if base in known else {}
        inside, on = float(shares.get("in", 0.0)), float(shares.get("on", 0.0))
        result[s] = inside / (inside + on) if inside + on > 0 else 0.5
    return result


def stacked(clusters: Sequence[Cluster]) -> list[bool]:
    """Return, per cluster, whether another cluster lies directly over it (see STACK_*)."""
    result = []
    for i, low in enumerate(clusters):
        over = False
        for j, high in enumerate(clusters):
            rise = float(high.mean[2] - low.mean[2])
            if i != j and STACK_BELOW <= rise <= STACK_ABOVE and _reach(low, high) < STACK_REACH:
                over = True
                break
        result.append(over)
    return result


def _reach(a: Cluster, b: Cluster) -> float:
    """Return the least horizontal distance (m) between a component of a and one of b."""
    d = a.means[:, None, :2] - b.means[None, :, :2]
    return float(np.sqrt(np.min(np.einsum("ijk,ijk->ij", d, d))))


def height_likelihood(z: float, location: str, floor: float) -> float:
    """Return p(z | s) (1/m) of a cluster at height z (m) under the location's support band."""
    uniform = 1.0 / ROOM_HEIGHT
    band = SUPPORT_HEIGHTS.get(location)
    if band is None:
        return uniform
    lo, hi = band[0] + CENTRE_ABOVE[0], band[1] + CENTRE_ABOVE[1]
    outside = max(lo - z, z - hi, 0.0)
    inside = np.exp(-0.5 * (outside / HEIGHT_EDGE) ** 2) / (hi - lo)
    return float((1.0 - floor) * inside + floor * uniform)


def log_evidence(
    clusters: Sequence[Cluster],
    rows: Rows,
    locations: Sequence[str],
    containment: Mapping[str, float],
    settings: EvidenceSettings | None = None,
) -> NDArray[np.float64]:
    """Return the (clusters, locations) matrix of log P(s | c) + log Z_c (the equation's terms).

    ``rows`` holds P_L(s | o) over locations (see :func:`~groundsym.grounding.kb_rows`);
    ``containment`` f_s per location (see :func:`kb_containment`).
    """
    config = EvidenceSettings() if settings is None else settings
    names = list(locations)
    scores = np.zeros((len(clusters), len(names)))
    if not names or not clusters:
        return scores
    # what it holds: P(o | s) from P_L(s | o) and the classes' shares of all clusters
    totals: dict[str, float] = {}
    for cluster in clusters:
        for label, weight in cluster.members.items():
            if label in rows:
                totals[label] = totals.get(label, 0.0) + float(weight)
    labels = sorted(totals)
    if labels:
        prior = np.array([totals[o] for o in labels])
        prior /= prior.sum()
        given = np.array([[float(rows[o].get(s, 0.0)) for s in names] for o in labels])
        joint = given * prior[:, None]
        mass = joint.sum(axis=0, keepdims=True)
        p_o_s = np.divide(joint, mass, out=np.zeros_like(joint), where=mass > 0)
        log_p = np.log(p_o_s + PROFILE_FLOOR)
        for i, cluster in enumerate(clusters):
            share = np.array([float(cluster.members.get(o, 0.0)) for o in labels])
            if share.sum() > 0:
                scores[i] += config.profile * (share / share.sum()) @ log_p
    # containment
    f = np.clip(
        np.array([float(containment.get(s, 0.5)) for s in names]),
        CONTAINMENT_CLIP,
        1.0 - CONTAINMENT_CLIP,
    )
    for i, cluster in enumerate(clusters):
        inside = cluster.enclosed_share
        if inside is None:
            continue
        n = min(cluster.known, config.containment)
        scores[i] += n * (inside * np.log(f) + (1.0 - inside) * np.log(1.0 - f))
    # support height and stacking
    above = stacked(clusters)
    p_above = np.array([STACKED.get(s, STACKED_DEFAULT) for s in names])
    for i, cluster in enumerate(clusters):
        z = float(cluster.mean[2])
        heights = [height_likelihood(z, s, config.height_floor) for s in names]
        scores[i] += config.height * np.log(np.array(heights))
        scores[i] += config.stacking * np.log(p_above if above[i] else 1.0 - p_above)
    return scores


def normalise(scores: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the rows of a log-score matrix as probabilities (a softmax per row)."""
    if scores.size == 0:
        return np.zeros_like(scores)
    top = scores.max(axis=1, keepdims=True)
    weights = np.exp(scores - top)
    return np.asarray(weights / weights.sum(axis=1, keepdims=True), dtype=np.float64)


def group_clusters(clusters: Sequence[Cluster], scores: NDArray[np.float64]) -> list[list[int]]:
    """Return the clusters (indices) that make one place each, in order of their first index.

    Two clusters are one place where the evidence agrees: they were reached the same way
    (both behind a door or drawer, or both not, or both unknown), and either they stand
    side by side on one support height (heights within :data:`SIDE_HEIGHT` m, components
    within :data:`SIDE_REACH` m: a long table, a worktop) or they are stacked within one
    footprint (within :data:`STACK_REACH` m, at most :data:`JOIN_RISE` m apart in height)
    and either both are open surfaces (the boards of a shelving unit: an open surface
    right over another is seldom another place) or their most probable symbol is the same
    (the boards of a fridge; a drawer under a cupboard stays apart). The relation is
    closed transitively.
    """
    n = len(clusters)
    parent = list(range(n))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def reached(c: Cluster) -> bool | None:
        share = c.enclosed_share
        return None if share is None else share > 0.5

    best = scores.argmax(axis=1) if scores.size else np.zeros(n, dtype=int)
    for i in range(n):
        for j in range(i + 1, n):
            a, b = clusters[i], clusters[j]
            if reached(a) != reached(b):
                continue
            rise = abs(float(a.mean[2] - b.mean[2]))
            reach = _reach(a, b)
            side = rise < SIDE_HEIGHT and reach < SIDE_REACH
            alike = best[i] == best[j] or reached(a) is False
            stack = reach < STACK_REACH and rise <= JOIN_RISE and alike
            if side or stack:
                parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values(), key=lambda g: g[0])
