"""Binding symbols to clusters on P(symbol | cluster): the claim rule, the assignment, margins.

Two rules, one per grounding model (:func:`decide`):

* ``"evidence"`` (:func:`claim`): clusters take their most probable symbol, the strongest
  claim first, while it is at least :data:`CLAIM_PROBABILITY`; a symbol is one place, so
  once taken it is ruled out for the clusters too far away to be part of that place
  (:data:`PART_REACH`), whose rows are renormalised over the other symbols. A cluster
  with no claim that strong stays unnamed (the binding abstains rather than guess). A
  symbol nobody claimed then goes to the unnamed cluster for which it is the most
  probable of the symbols still free, if that probability is at least
  :data:`FILL_PROBABILITY` (every location of L is assumed to be somewhere).
* ``"pool"`` (:func:`assign`, the paper's): an optimal assignment on the matrix (one
  symbol per cluster, one cluster per symbol) maximising the summed probability
  (``scipy.optimize.linear_sum_assignment``), keeping only pairs whose probability is at
  least :data:`BIND_THRESHOLD`.

The binding is a prior: a bound symbol whose :func:`margins` value is below
:data:`CONFIRM_MARGIN` is worth a teacher's answer (``groundsym symbols confirm``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Final

import numpy as np
from numpy.typing import NDArray

#: Smallest pooled probability a binding may have. A cluster whose assigned symbol is less
#: likely than this stays unnamed; 0.1 is about chance level over Table I's eleven locations
#: (1/11 ≈ 0.09), so a binding below it carries no evidence.
BIND_THRESHOLD: Final = 0.1
#: The evidence model's claim rule: the probability a cluster's best symbol needs.
CLAIM_PROBABILITY: Final = 0.8
#: ... and the probability with which a symbol nobody claimed may still be given.
FILL_PROBABILITY: Final = 0.3
#: Clusters farther apart than this (m, horizontally) cannot be parts of one place.
PART_REACH: Final = 1.0
#: A bound symbol whose margin (see :func:`margins`) is below this value is uncertain, and
#: ``symbols confirm`` asks the teacher about it.
CONFIRM_MARGIN: Final = 0.15


def assign(
    matrix: NDArray[np.float64],
    threshold: float = BIND_THRESHOLD,
    yes: Iterable[tuple[int, int]] = (),
    no: Iterable[tuple[int, int]] = (),
) -> dict[int, int]:
    """Return the binding {cluster index: symbol index} of the optimal assignment on matrix.

    Maximises the summed probability with one symbol per cluster and one cluster per symbol;
    pairs below threshold are dropped. ``yes`` pairs (a teacher's confirmations) are always
    bound, ``no`` pairs never.
    """
    from scipy.optimize import linear_sum_assignment  # lazy: keeps the CLI quick to start

    probs = np.asarray(matrix, dtype=np.float64)
    if probs.ndim != 2:
        raise ValueError(f"matrix must be 2-D, got shape {probs.shape}")
    n_clusters, n_symbols = probs.shape
    if n_clusters == 0 or n_symbols == 0:
        return {}
    forced = {(int(c), int(s)) for c, s in yes}
    banned = {(int(c), int(s)) for c, s in no}
    allowed = probs >= threshold
    for c, s in banned:
        allowed[c, s] = False
    for c, s in forced:
        allowed[c, :] = False
        allowed[:, s] = False
    for c, s in forced:
        allowed[c, s] = True
    # A confirmed pair scores more than any sum of probabilities; a pair that is not allowed
    # scores far below anything allowed; one extra "unnamed" column per cluster scores 0, so
    # a cluster stays unnamed rather than take a pair that is not allowed.
    bonus = 2.0 + n_symbols
    score = np.where(allowed, probs, -bonus * (n_clusters + n_symbols))
    for c, s in forced:
        score[c, s] = bonus
    score = np.hstack([score, np.zeros((n_clusters, n_clusters))])
    rows, cols = linear_sum_assignment(score, maximize=True)
    binding = {}
    for c, s in zip(rows.tolist(), cols.tolist(), strict=True):
        if s < n_symbols and allowed[c, s]:
            binding[c] = s
    return binding


def margins(matrix: NDArray[np.float64], binding: Mapping[int, int]) -> dict[int, float]:
    """Return each bound cluster's margin: P(s|c) minus its runner-up's probability.

    The runner-up of a binding (c, s) is the strongest competitor either for the cluster
    (another symbol s' for c) or for the symbol (another cluster c' for s), so a small
    margin says that the teacher should be asked.
    """
    probs = np.asarray(matrix, dtype=np.float64)
    result = {}
    for c, s in binding.items():
        others = [probs[c, j] for j in range(probs.shape[1]) if j != s]
        others += [probs[i, s] for i in range(probs.shape[0]) if i != c]
        runner_up = max(others) if others else 0.0
        result[c] = float(probs[c, s] - runner_up)
    return result


def claim(
    matrix: NDArray[np.float64],
    threshold: float = CLAIM_PROBABILITY,
    yes: Iterable[tuple[int, int]] = (),
    no: Iterable[tuple[int, int]] = (),
    fill: float = FILL_PROBABILITY,
    positions: NDArray[np.float64] | None = None,
) -> dict[int, int]:
    """Return the binding {cluster index: symbol index} of the claim rule on matrix.

    ``yes`` pairs (a teacher's confirmations) are always bound and their symbols taken;
    ``no`` pairs are never bound: their probability is taken out of the row, and the rest
    of the row is renormalised. Then the clusters claim symbols, the strongest claim
    first, while one is at least ``threshold``. A symbol is one place: once a cluster has
    taken it, every cluster farther than :data:`PART_REACH` m from it (``positions``,
    (n, 2) horizontal centres) is conditioned on not being that symbol (its row is
    renormalised over the others); a nearer one keeps that share (it may be an unjoined
    part of the same place) and so claims less. Last, a symbol nobody took goes to the
    unbound cluster for which it is the most probable of the free symbols, if that
    probability is at least ``fill``.
    """
    probs = np.array(matrix, dtype=np.float64)
    if probs.ndim != 2:
        raise ValueError(f"matrix must be 2-D, got shape {probs.shape}")
    n_clusters, n_symbols = probs.shape
    binding: dict[int, int] = {}
    if n_clusters == 0 or n_symbols == 0:
        return binding
    for c, s in no:
        probs[int(c), int(s)] = 0.0
    total = probs.sum(axis=1, keepdims=True)
    probs = np.divide(probs, total, out=np.zeros_like(probs), where=total > 0)
    where = None if positions is None else np.asarray(positions, dtype=np.float64)
    owner: dict[int, int] = {}  # symbol -> the cluster that took it
    for c, s in yes:
        if int(c) not in binding:
            binding[int(c)] = int(s)
            owner.setdefault(int(s), int(c))
    while True:
        best: tuple[float, int, int] | None = None
        for c in range(n_clusters):
            if c in binding:
                continue
            row = probs[c].copy()
            for s, other in owner.items():
                if where is None or float(np.linalg.norm(where[c] - where[other])) >= PART_REACH:
                    row[s] = 0.0
            mass = float(row.sum())
            if mass <= 0:
                continue
            s = int(np.argmax(row))
            p = float(row[s]) / mass
            if s not in owner and (best is None or p > best[0]):
                best = (p, c, s)
        if best is None or best[0] < threshold:
            break
        _, c, s = best
        binding[c] = s
        owner[s] = c
    for s in range(n_symbols):
        if s in owner:
            continue
        free = [j for j in range(n_symbols) if j not in owner]
        candidates = [
            c
            for c in range(n_clusters)
            if c not in binding
            and probs[c, s] >= fill
            and probs[c, s] >= max(float(probs[c, j]) for j in free)
        ]
        if candidates:
            c = max(candidates, key=lambda k: (float(probs[k, s]), -k))
            binding[c] = s
            owner[s] = c
    return binding


def decide(
    model: str,
    matrix: NDArray[np.float64],
    threshold: float,
    yes: Iterable[tuple[int, int]] = (),
    no: Iterable[tuple[int, int]] = (),
    positions: NDArray[np.float64] | None = None,
) -> dict[int, int]:
    """Return the binding of a model's rule: :func:`claim` ("evidence") or :func:`assign`.

    ``positions`` (n, 2) are the clusters' horizontal centres, which the claim rule uses.
    """
    if model == "evidence":
        return claim(matrix, threshold, yes, no, positions=positions)
    if model == "pool":
        return assign(matrix, threshold, yes, no)
    raise ValueError(f"model must be 'evidence' or 'pool', got {model!r}")
