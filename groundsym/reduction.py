"""Spatial generalization: greedy reduction of a Gaussian mixture (paper Section III-A.3).

Three greedy, deterministic algorithms merge pairs of components by the
moment-preserving merge until a stop condition holds:

* **Runnalls** (2007): merge the pair with the least upper bound on the KL
  discrimination, B(i,j) = ½[(wᵢ+wⱼ)·log det Σᵢⱼ − wᵢ·log det Σᵢ − wⱼ·log det Σⱼ],
  Σᵢⱼ the covariance of the merge.
* **West** (1993): take the component of least weight and merge it with the one that
  minimises KL(Nᵢ ‖ Nⱼ).
* **Williams** (Williams & Maybeck 2003): merge the pair whose merge gives the least
  integral squared difference (closed form) between the original and the reduced mixture.

Costs are computed on weights normalised to sum 1. Ties go to the lowest index (the
lexicographically least pair ``i < j``) and a merge keeps the lower slot, so a cluster
sits in the slot of its lowest component and the result is ordered by that index.

Stop conditions: ``clusters=K`` stops at K clusters; ``max_deviation=M`` (metres) admits
only merges after which the cluster's deviation — the largest distance from its merged
mean to the mean of any of its original components — is at most M. An inadmissible
merge is not made and the algorithm takes its next best admissible one (West: the next
partner; a component with none is passed over until a merge creates a new partner for
it); the reduction ends when no admissible merge remains. So every cluster has
deviation ≤ M and merging any two final clusters would exceed M. Both may be given:
the reduction then stops at whichever comes first.

The fast implementations compute the pairwise costs once, vectorised, and then update
only the row and column of the merged cluster, caching row minima (Runnalls) or
cached per-pair terms of the squared difference (Williams). :func:`reference_reduction`
recomputes every cost at every step; tests compare the two and the benchmark times both.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import InputError
from groundsym.gaussian import Cluster

Array = NDArray[np.float64]
Method = Literal["runnalls", "west", "williams"]
#: The reduction algorithms, by name.
METHODS: Final = ("runnalls", "west", "williams")

# Unique entries of a symmetric 3x3 matrix: xx, yy, zz, xy, xz, yz.
_P: Final = np.array([0, 1, 2, 0, 0, 1])
_Q: Final = np.array([0, 1, 2, 1, 2, 2])
# Weight of each unique entry in a Frobenius product of two symmetric matrices.
_TWICE: Final = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
_NORM: Final = (2.0 * math.pi) ** -1.5


class ReductionError(InputError, ValueError):
    """A mixture reduction was asked with a bad mixture, method or stop condition."""


# --------------------------------------------------------------------------- helpers


def to_sym6(covs: Array) -> Array:
    """Return the unique entries (xx, yy, zz, xy, xz, yz) of (..., 3, 3) matrices as (..., 6)."""
    return covs[..., _P, _Q]


def from_sym6(c6: Array) -> Array:
    """Return the (..., 3, 3) symmetric matrices of (..., 6) unique entries."""
    out = np.empty((*c6.shape[:-1], 3, 3))
    out[..., _P, _Q] = c6
    out[..., _Q, _P] = c6
    return out


def det6(s: Array) -> Array:
    """Return the determinants of symmetric 3x3 matrices given as (..., 6) unique entries."""
    a, b, c, d, e, f = s[..., 0], s[..., 1], s[..., 2], s[..., 3], s[..., 4], s[..., 5]
    return a * (b * c - f * f) - d * (d * c - e * f) + e * (d * f - b * e)


def inverse6(s: Array) -> tuple[Array, Array]:
    """Return (inverse as (..., 6), determinant) of symmetric matrices given as (..., 6)."""
    a, b, c, d, e, f = s[..., 0], s[..., 1], s[..., 2], s[..., 3], s[..., 4], s[..., 5]
    A = b * c - f * f
    D = e * f - d * c
    E = d * f - b * e
    det = a * A + d * D + e * E
    adj = np.stack([A, a * c - e * e, a * b - d * d, D, E, d * e - a * f], axis=-1)
    return adj / det[..., None], det


def _quad6(inv: Array, d: Array) -> Array:
    """Return dᵀ S⁻¹ d for S⁻¹ given as (..., 6) and d as (..., 3)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return (
        inv[..., 0] * x * x
        + inv[..., 1] * y * y
        + inv[..., 2] * z * z
        + 2.0 * (inv[..., 3] * x * y + inv[..., 4] * x * z + inv[..., 5] * y * z)
    )


def _overlap6(wa: Array, ma: Array, ca: Array, wb: Array, mb: Array, cb: Array) -> Array:
    """Return wa·wb·N(ma; mb, Σa+Σb), broadcasting; covariances as (..., 6)."""
    inv, det = inverse6(ca + cb)
    q = _quad6(inv, ma - mb)
    return wa * wb * _NORM * np.exp(-0.5 * q) / np.sqrt(det)


def merge_pair6(
    wi: Array, mi: Array, ci: Array, wj: Array, mj: Array, cj: Array
) -> tuple[Array, Array, Array]:
    """Return (w, mean, cov6) of the moment-preserving merges of pairs, broadcasting."""
    w = wi + wj
    a = wi / w
    b = wj / w
    d = mi - mj
    mean = a[..., None] * mi + b[..., None] * mj
    cov = a[..., None] * ci + b[..., None] * cj + (a * b)[..., None] * (d[..., _P] * d[..., _Q])
    return w, mean, cov


def runnalls_cost(
    wi: ArrayLike, mi: ArrayLike, ci: ArrayLike, wj: ArrayLike, mj: ArrayLike, cj: ArrayLike
) -> Array:
    """Return Runnalls' B(i,j) for components (w, mean (...,3), cov (...,3,3)), broadcasting.

    The formula is written symmetrically, so B(i,j) == B(j,i) exactly.
    """
    wi_, wj_ = np.asarray(wi, dtype=float), np.asarray(wj, dtype=float)
    ci6 = to_sym6(np.asarray(ci, dtype=float))
    cj6 = to_sym6(np.asarray(cj, dtype=float))
    return _runnalls6(
        wi_, np.asarray(mi, dtype=float), ci6, np.log(det6(ci6)),
        wj_, np.asarray(mj, dtype=float), cj6, np.log(det6(cj6)),
    )  # fmt: skip


def _runnalls6(
    wi: Array, mi: Array, ci: Array, li: Array, wj: Array, mj: Array, cj: Array, lj: Array
) -> Array:
    w, _, cov = merge_pair6(wi, mi, ci, wj, mj, cj)
    return 0.5 * (w * np.log(det6(cov)) - (wi * li + wj * lj))


def kl_divergence(mi: ArrayLike, ci: ArrayLike, mj: ArrayLike, cj: ArrayLike) -> Array:
    """Return KL(N(mi, ci) ‖ N(mj, cj)) in nats, broadcasting over leading dimensions."""
    ci6 = to_sym6(np.asarray(ci, dtype=float))
    cj6 = to_sym6(np.asarray(cj, dtype=float))
    inv, det = inverse6(cj6)
    return _kl6(np.asarray(mi, dtype=float), ci6, np.log(det6(ci6)),
                np.asarray(mj, dtype=float), inv, np.log(det))  # fmt: skip


def _kl6(mi: Array, ci: Array, li: Array, mj: Array, invj: Array, lj: Array) -> Array:
    trace = np.sum(invj * ci * _TWICE, axis=-1)
    return 0.5 * (trace + _quad6(invj, mj - mi) - 3.0 + lj - li)


def integral_squared_difference(
    w1: ArrayLike, m1: ArrayLike, c1: ArrayLike, w2: ArrayLike, m2: ArrayLike, c2: ArrayLike
) -> float:
    """Return ∫(f₁ − f₂)² dx, closed form, for two mixtures (weights, means, covs)."""
    wa, ma, ca = np.asarray(w1, float), np.asarray(m1, float), to_sym6(np.asarray(c1, float))
    wb, mb, cb = np.asarray(w2, float), np.asarray(m2, float), to_sym6(np.asarray(c2, float))
    return _isd6(wa, ma, ca, wb, mb, cb)


def _cross(wa: Array, ma: Array, ca: Array, wb: Array, mb: Array, cb: Array) -> float:
    return float(
        np.sum(_overlap6(wa[:, None], ma[:, None], ca[:, None], wb[None], mb[None], cb[None]))
    )


def _isd6(wa: Array, ma: Array, ca: Array, wb: Array, mb: Array, cb: Array) -> float:
    value = (
        _cross(wa, ma, ca, wa, ma, ca)
        - 2.0 * _cross(wa, ma, ca, wb, mb, cb)
        + _cross(wb, mb, cb, wb, mb, cb)
    )
    return max(value, 0.0)


# --------------------------------------------------------------------------- public entry


def reduce_mixture(
    weights: ArrayLike,
    means: ArrayLike,
    covs: ArrayLike,
    method: str = "runnalls",
    *,
    clusters: int | None = None,
    max_deviation: float | None = None,
    members: Sequence[Mapping[str, float]] | None = None,
) -> list[Cluster]:
    """Return the clusters of a greedy reduction of the mixture, ordered by lowest component.

    weights (n,) > 0, means (n, 3) in metres, covs (n, 3, 3) in m²; ``members`` gives
    each component's class labels with their weights (default: none). Each cluster holds
    its components with the weights given here (not normalised) and the summed members.
    """
    return _run(weights, means, covs, method, clusters, max_deviation, members, fast=True)


def reference_reduction(
    weights: ArrayLike,
    means: ArrayLike,
    covs: ArrayLike,
    method: str = "runnalls",
    *,
    clusters: int | None = None,
    max_deviation: float | None = None,
    members: Sequence[Mapping[str, float]] | None = None,
) -> list[Cluster]:
    """Return the same clusters as reduce_mixture, recomputing every pair cost at every step."""
    return _run(weights, means, covs, method, clusters, max_deviation, members, fast=False)


class _State:
    """The clusters of a reduction in progress: merged Gaussians and their components."""

    def __init__(self, w: Array, mu: Array, c6: Array, max_deviation: float | None) -> None:
        self.orig_w = w
        self.orig_mu = mu
        total = float(np.sum(w))
        self.w = w / total
        self.mu = mu.copy()
        self.c6 = c6.copy()
        self.groups: list[list[int]] = [[i] for i in range(len(w))]
        self.active = np.ones(len(w), dtype=bool)
        self.count = len(w)
        self.max_deviation = max_deviation

    def admissible(self, i: int, j: int) -> bool:
        if self.max_deviation is None:
            return True
        idx = sorted(self.groups[i] + self.groups[j])
        w = self.orig_w[idx]
        means = self.orig_mu[idx]
        total = float(np.sum(w))
        mean = (w / total) @ means
        return bool(np.max(np.linalg.norm(means - mean, axis=1)) <= self.max_deviation)

    def merge(self, i: int, j: int) -> int:
        """Merge clusters i and j into the lower slot; return that slot."""
        a, b = (i, j) if i < j else (j, i)
        w, mu, c6 = merge_pair6(
            self.w[a], self.mu[a], self.c6[a], self.w[b], self.mu[b], self.c6[b]
        )
        self.w[a], self.mu[a], self.c6[a] = w, mu, c6
        self.groups[a].extend(self.groups[b])
        self.groups[b] = []
        self.active[b] = False
        self.w[b] = 0.0
        self.count -= 1
        return a


def _run(
    weights: ArrayLike,
    means: ArrayLike,
    covs: ArrayLike,
    method: str,
    clusters: int | None,
    max_deviation: float | None,
    members: Sequence[Mapping[str, float]] | None,
    *,
    fast: bool,
) -> list[Cluster]:
    check_stop(method, clusters, max_deviation)
    w, mu, cov = _check(weights, means, covs, members)
    n = len(w)
    target = 1 if clusters is None else int(clusters)
    state = _State(w, mu, to_sym6(cov), None if max_deviation is None else float(max_deviation))
    if n > target:
        algorithms: dict[str, Callable[[_State, int], None]] = (
            {"runnalls": _runnalls_fast, "west": _west_fast, "williams": _williams_fast}
            if fast
            else {"runnalls": _runnalls_ref, "west": _west_ref, "williams": _williams_ref}
        )
        algorithms[method](state, target)
    result = []
    for slot in range(n):
        if not state.active[slot]:
            continue
        idx = sorted(state.groups[slot])
        merged: dict[str, float] = {}
        if members is not None:
            for k in idx:
                for label, weight in members[k].items():
                    merged[label] = merged.get(label, 0.0) + float(weight)
        result.append(Cluster.from_components(w[idx], mu[idx], cov[idx], merged))
    return result


def check_stop(method: str, clusters: int | None, max_deviation: float | None) -> None:
    """Raise ReductionError unless method is known and the stop condition is valid."""
    if method not in METHODS:
        raise ReductionError(f"unknown reduction method {method!r} (known: {', '.join(METHODS)})")
    if clusters is None and max_deviation is None:
        raise ReductionError(
            "a reduction needs a stop condition: give clusters (a number of clusters) "
            "or max_deviation (metres)"
        )
    if clusters is not None and (
        isinstance(clusters, bool) or not isinstance(clusters, int | np.integer) or clusters < 1
    ):
        raise ReductionError(f"clusters must be a whole number ≥ 1, got {clusters!r}")
    if max_deviation is not None and (
        isinstance(max_deviation, bool)
        or not isinstance(max_deviation, int | float | np.floating)
        or not math.isfinite(max_deviation)
        or max_deviation < 0
    ):
        raise ReductionError(
            f"max_deviation must be a finite number of metres ≥ 0, got {max_deviation!r}"
        )


def _check(
    weights: ArrayLike,
    means: ArrayLike,
    covs: ArrayLike,
    members: Sequence[Mapping[str, float]] | None,
) -> tuple[Array, Array, Array]:
    try:
        w = np.array(weights, dtype=np.float64).reshape(-1)
        mu = np.array(means, dtype=np.float64)
        cov = np.array(covs, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ReductionError(f"a mixture must be arrays of numbers: {exc}") from None
    n = len(w)
    if n == 0:
        raise ReductionError("cannot reduce an empty mixture (no components)")
    if mu.shape != (n, 3) or cov.shape != (n, 3, 3):
        raise ReductionError(
            f"expected weights (n,), means (n, 3) and covs (n, 3, 3) with n = {n}, "
            f"got means {mu.shape} and covs {cov.shape}"
        )
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(mu)) and np.all(np.isfinite(cov))):
        raise ReductionError("weights, means and covs must be finite")
    if np.any(w <= 0):
        raise ReductionError(f"weights must be > 0, got {float(np.min(w))}")
    if not np.allclose(cov, np.swapaxes(cov, 1, 2), rtol=1e-9, atol=1e-12):
        raise ReductionError("covariances must be symmetric")
    cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    minors = (cov[:, 0, 0], cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] ** 2, det6(to_sym6(cov)))
    bad = ~((minors[0] > 0) & (minors[1] > 0) & (minors[2] > 0))
    if np.any(bad):
        raise ReductionError(f"covariance {int(np.flatnonzero(bad)[0])} is not positive-definite")
    if members is not None and len(members) != n:
        raise ReductionError(f"expected members for {n} components, got {len(members)}")
    return w, mu, cov


# --------------------------------------------------------------------------- Runnalls


def _runnalls_rows(s: _State, rows: Array | slice, ld: Array) -> Array:
    """Return B of the given rows against every slot (inf on the diagonal and dead slots)."""
    r = np.arange(len(s.w))[rows]
    cost = _runnalls6(
        s.w[r, None], s.mu[r, None], s.c6[r, None], ld[r, None],
        s.w[None], s.mu[None], s.c6[None], ld[None],
    )  # fmt: skip
    cost[:, ~s.active] = np.inf
    cost[np.arange(len(r)), r] = np.inf
    return np.asarray(cost)


def _runnalls_fast(s: _State, target: int) -> None:
    n = len(s.w)
    ld = np.log(det6(s.c6))
    B = np.empty((n, n))
    block = max(1, 65536 // n)
    for start in range(0, n, block):
        B[start : start + block] = _runnalls_rows(s, slice(start, start + block), ld)
    # Exact symmetry: the formula is symmetric, but keep one value per pair regardless.
    B = np.minimum(B, B.T)
    rowarg = np.argmin(B, axis=1)
    rowmin = B[np.arange(n), rowarg]
    while s.count > target:
        i = int(np.argmin(rowmin))
        if rowmin[i] == np.inf:
            return
        j = int(rowarg[i])
        if not s.admissible(i, j):
            B[i, j] = B[j, i] = np.inf
            for k in (i, j):
                rowarg[k] = np.argmin(B[k])
                rowmin[k] = B[k, rowarg[k]]
            continue
        a = s.merge(i, j)
        b = j if a == i else i
        ld[a] = np.log(det6(s.c6[a]))
        B[b, :] = np.inf
        B[:, b] = np.inf
        rowmin[b] = np.inf
        row = _runnalls_rows(s, np.array([a]), ld)[0]
        B[a, :] = row
        B[:, a] = row
        stale = (rowarg == a) | (rowarg == b)
        stale[a] = True
        stale &= s.active
        better = (row < rowmin) | ((row == rowmin) & (a < rowarg))
        better &= ~stale
        rowmin[better] = row[better]
        rowarg[better] = a
        for k in np.flatnonzero(stale).tolist():
            rowarg[k] = np.argmin(B[k])
            rowmin[k] = B[k, rowarg[k]]


def _runnalls_ref(s: _State, target: int) -> None:
    blocked: set[tuple[int, int]] = set()
    while s.count > target:
        alive = [int(k) for k in np.flatnonzero(s.active)]
        best: tuple[float, int, int] | None = None
        for x, i in enumerate(alive):
            for j in alive[x + 1 :]:
                if (i, j) in blocked:
                    continue
                cost = float(
                    runnalls_cost(
                        s.w[i], s.mu[i], from_sym6(s.c6[i]), s.w[j], s.mu[j], from_sym6(s.c6[j])
                    )
                )
                if best is None or cost < best[0]:
                    best = (cost, i, j)
        if best is None:
            return
        _, i, j = best
        if not s.admissible(i, j):
            blocked.add((i, j))
            continue
        a = s.merge(i, j)
        blocked = {p for p in blocked if a not in p}


# --------------------------------------------------------------------------- West


def _west_fast(s: _State, target: int) -> None:
    n = len(s.w)
    inv, det = inverse6(s.c6)
    ld = np.log(det)
    passed = np.zeros(n, dtype=bool)
    while s.count > target:
        candidates = np.where(s.active & ~passed, s.w, np.inf)
        i = int(np.argmin(candidates))
        if candidates[i] == np.inf:
            return
        row = _kl6(s.mu[i], s.c6[i], ld[i], s.mu, inv, ld)
        row[~s.active] = np.inf
        row[i] = np.inf
        while True:
            j = int(np.argmin(row))
            if row[j] == np.inf:
                passed[i] = True
                break
            if s.admissible(i, j):
                a = s.merge(i, j)
                b = j if a == i else i
                inv[a], det_a = inverse6(s.c6[a])
                ld[a] = np.log(det_a)
                passed[a] = passed[b] = False
                for p in np.flatnonzero(passed & s.active):
                    if s.admissible(int(p), a):
                        passed[p] = False
                break
            row[j] = np.inf


def _west_ref(s: _State, target: int) -> None:
    passed: set[int] = set()
    while s.count > target:
        alive = [int(i) for i in np.flatnonzero(s.active)]
        candidates = [i for i in alive if i not in passed]
        if not candidates:
            return
        i = min(candidates, key=lambda k: (s.w[k], k))
        partners = sorted(
            (
                float(kl_divergence(s.mu[i], from_sym6(s.c6[i]), s.mu[j], from_sym6(s.c6[j]))),
                j,
            )
            for j in alive
            if j != i
        )
        for _, j in partners:
            if s.admissible(i, j):
                a = s.merge(i, j)
                passed.discard(i)
                passed.discard(j)
                passed = {p for p in passed if not s.admissible(p, a)}
                break
        else:
            passed.add(i)


# --------------------------------------------------------------------------- Williams


def _williams_ref(s: _State, target: int) -> None:
    f = (s.w.copy(), s.mu.copy(), s.c6.copy())
    blocked: set[tuple[int, int]] = set()
    while s.count > target:
        alive = [int(k) for k in np.flatnonzero(s.active)]
        best: tuple[float, int, int] | None = None
        for x, i in enumerate(alive):
            for j in alive[x + 1 :]:
                if (i, j) in blocked:
                    continue
                keep = np.array([k for k in alive if k != i and k != j], dtype=np.intp)
                wm, mm, cm = merge_pair6(s.w[i], s.mu[i], s.c6[i], s.w[j], s.mu[j], s.c6[j])
                g = (
                    np.append(s.w[keep], wm),
                    np.vstack([s.mu[keep], mm[None]]),
                    np.vstack([s.c6[keep], cm[None]]),
                )
                cost = _isd6(*f, *g)
                if best is None or cost < best[0]:
                    best = (cost, i, j)
        if best is None:
            return
        _, i, j = best
        if not s.admissible(i, j):
            blocked.add((i, j))
            continue
        a = s.merge(i, j)
        blocked = {p for p in blocked if a not in p}


def _williams_fast(s: _State, target: int) -> None:
    _williams_ref(s, target)
