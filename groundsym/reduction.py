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

Support levels: with ``level_gap=G`` (metres) a cluster is finally cut wherever the
heights of its components' means, sorted, jump by more than G. Places stacked within one
footprint — a drawer under a counter top, the boards of a cabinet — are then separate
clusters, while objects of different heights on one support (their centres differ by
less than the tallest object's half height) stay together.

The fast implementations are vectorised and do O(n) work per merge where they can:
Runnalls computes the pair costs once and then only the merged row and column, with
row minima cached; West needs only the KL row of the lightest cluster, one vectorised
pass per step (no matrix); Williams caches per-pair terms of the squared difference and
updates them with the three components a merge changed (O(n²) per merge). Under a
maximum deviation they keep each cluster's exact mean, weight and radius, and compute a
merge's deviation only when the bounds these give (the triangle inequality above, the
distance of the farther cluster mean below) do not settle the check.
:func:`reference_reduction` recomputes every cost at every step; tests compare the two,
and ``benchmarks/reduction.py`` times them.
"""

from __future__ import annotations

import itertools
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
_NORM: Final = (2.0 * math.pi) ** -1.5
# Pairs per block of the vectorised Williams updates: temporaries stay in cache.
_CHUNK: Final = 4096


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
    """Return KL(N(mi, ci) ‖ N(mj, cj)) in nats for one Gaussian against one or many (…, 3)."""
    ci6 = to_sym6(np.asarray(ci, dtype=float))
    cj6 = np.asarray(to_sym6(np.asarray(cj, dtype=float))).reshape(-1, 6)
    xj = np.asarray(mj, dtype=float).reshape(-1, 3)
    inv, det = inverse6(cj6)
    D = np.ascontiguousarray((xj - np.asarray(mi, dtype=float)).T)
    out = _kl_terms(ci6, float(np.log(det6(ci6))), D, np.ascontiguousarray(inv.T), np.log(det))
    return out if np.ndim(mj) > 1 else out[0]


def _kl_terms(ci: Array, li: float, D: Array, INV: Array, ld: Array) -> Array:
    """Return KL(N_i ‖ N_j) for many j, column layout: D = μj − μi (3, n), INV = Σj⁻¹ (6, n).

    KL = ½[tr(Σj⁻¹Σi) + (μj−μi)ᵀΣj⁻¹(μj−μi) − 3 + ln det Σj − ln det Σi]; element-wise
    only, so the value of a pair does not depend on how many others are computed with it.
    """
    dx, dy, dz = D[0], D[1], D[2]
    quad = INV[0] * (dx * dx) + INV[1] * (dy * dy) + INV[2] * (dz * dz)
    quad += 2.0 * (INV[3] * (dx * dy) + INV[4] * (dx * dz) + INV[5] * (dy * dz))
    trace = ci[0] * INV[0] + ci[1] * INV[1] + ci[2] * INV[2]
    trace += 2.0 * (ci[3] * INV[3] + ci[4] * INV[4] + ci[5] * INV[5])
    return np.asarray(0.5 * ((trace + quad) - 3.0 + (ld - li)))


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
    level_gap: float | None = None,
    containment: Sequence[tuple[float, float]] | None = None,
) -> list[Cluster]:
    """Return the clusters of a greedy reduction of the mixture, ordered by lowest component.

    weights (n,) > 0, means (n, 3) in metres, covs (n, 3, 3) in m²; ``members`` gives
    each component's class labels with their weights (default: none). Each cluster holds
    its components with the weights given here (not normalised) and the summed members.
    ``level_gap`` (m) cuts a cluster where its components' heights jump by more than it.
    ``containment`` gives each component's (enclosed weight, known weight), summed into
    the cluster's ``enclosed`` and ``known`` (default: nothing known).
    """
    return _run(
        weights,
        means,
        covs,
        method,
        clusters,
        max_deviation,
        members,
        fast=True,
        level_gap=level_gap,
        containment=containment,
    )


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
    """The clusters of a reduction in progress: merged Gaussians and their components.

    With ``bound`` (the fast versions) each cluster also keeps its exact mean, weight and
    radius (the largest distance from that mean to one of its components' means), and
    :meth:`admissible` decides a merge from bounds on the merged deviation when they settle
    it, computing the deviation only otherwise; the decision is the same either way.
    """

    def __init__(
        self, w: Array, mu: Array, c6: Array, max_deviation: float | None, bound: bool = False
    ) -> None:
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
        self.bound = bound and max_deviation is not None
        if self.bound:
            self.centre: list[list[float]] = mu.tolist()
            self.mass: list[float] = w.tolist()
            self.radius: list[float] = [0.0] * len(w)
        self.checks = 0  # deviations computed (for the benchmark)

    def admissible(self, i: int, j: int) -> bool:
        """Return True if merging clusters i and j keeps the deviation within the limit."""
        if self.max_deviation is None:
            return True
        if self.bound:
            # The merged mean m lies on the segment between the two clusters' means, at
            # d_i = W_j/W * |m_i - m_j| from m_i (and d_j from m_j). Every component lies
            # within r_i of m_i, so the deviation is at most max(r_i + d_i, r_j + d_j); the
            # farthest component of a cluster is at least as far from m as the cluster's
            # mean is (distance is convex), and at least r_i - d_i, so the deviation is at
            # least max(d_i, d_j, r_i - d_i, r_j - d_j). A margin far above the rounding of
            # the exact computation (relative to the lengths and the coordinates) leaves
            # the near cases to it.
            limit = self.max_deviation
            (xi, yi, zi), (xj, yj, zj) = self.centre[i], self.centre[j]
            gap = math.sqrt((xi - xj) ** 2 + (yi - yj) ** 2 + (zi - zj) ** 2)
            wi, wj = self.mass[i], self.mass[j]
            di, dj = gap * wj / (wi + wj), gap * wi / (wi + wj)
            ri, rj = self.radius[i], self.radius[j]
            scale = max(abs(xi), abs(yi), abs(zi), abs(xj), abs(yj), abs(zj))
            slack = 1e-9 * (limit + gap + ri + rj + scale)
            if max(di, dj, ri - di, rj - dj) > limit + slack:
                return False
            if max(ri + di, rj + dj) < limit - slack:
                return True
        self.checks += 1
        idx = sorted(self.groups[i] + self.groups[j])
        w = self.orig_w[idx]
        means = self.orig_mu[idx]
        total = float(np.sum(w))
        mean = (w / total) @ means
        return bool(np.max(np.linalg.norm(means - mean, axis=1)) <= self.max_deviation)

    def _remember(self, slot: int) -> None:
        """Store the exact mean, weight and radius of the cluster in slot."""
        idx = sorted(self.groups[slot])
        w = self.orig_w[idx]
        means = self.orig_mu[idx]
        total = float(np.sum(w))
        mean = (w / total) @ means
        self.centre[slot] = mean.tolist()
        self.mass[slot] = total
        self.radius[slot] = float(np.max(np.linalg.norm(means - mean, axis=1)))

    def merge(self, i: int, j: int) -> int:
        """Merge clusters i and j into the lower slot; return that slot."""
        a, b = (i, j) if i < j else (j, i)
        # Plain floats: for one pair they are much faster than small-array arithmetic.
        wa, wb = float(self.w[a]), float(self.w[b])
        w = wa + wb
        sa, sb = wa / w, wb / w
        ma, mb = self.mu[a].tolist(), self.mu[b].tolist()
        dx, dy, dz = ma[0] - mb[0], ma[1] - mb[1], ma[2] - mb[2]
        ab = sa * sb
        outer = (dx * dx, dy * dy, dz * dz, dx * dy, dx * dz, dy * dz)
        ca, cb = self.c6[a].tolist(), self.c6[b].tolist()
        self.w[a] = w
        self.mu[a] = [sa * p + sb * q for p, q in zip(ma, mb, strict=True)]
        self.c6[a] = [sa * p + sb * q + ab * o for p, q, o in zip(ca, cb, outer, strict=True)]
        self.groups[a].extend(self.groups[b])
        self.groups[b] = []
        self.active[b] = False
        self.w[b] = 0.0
        self.count -= 1
        if self.bound:
            self._remember(a)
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
    bound: bool | None = None,
    checks: list[int] | None = None,
    level_gap: float | None = None,
    containment: Sequence[tuple[float, float]] | None = None,
) -> list[Cluster]:
    """Return the clusters; bound (default: fast) uses radius bounds, checks gets the count."""
    check_stop(method, clusters, max_deviation)
    w, mu, cov = _check(weights, means, covs, members)
    n = len(w)
    if containment is not None and len(containment) != n:
        raise ReductionError(f"expected containment for {n} components, got {len(containment)}")
    target = 1 if clusters is None else int(clusters)
    limit = None if max_deviation is None else float(max_deviation)
    state = _State(w, mu, to_sym6(cov), limit, bound=fast if bound is None else bound)
    if n > target:
        algorithms: dict[str, Callable[[_State, int], None]] = (
            {"runnalls": _runnalls_fast, "west": _west_fast, "williams": _williams_fast}
            if fast
            else {"runnalls": _runnalls_ref, "west": _west_ref, "williams": _williams_ref}
        )
        algorithms[method](state, target)
    if checks is not None:
        checks.append(state.checks)
    if level_gap is not None and not (math.isfinite(level_gap) and level_gap > 0):
        raise ValueError(f"level_gap must be a positive number of metres, got {level_gap}")
    result = []
    for slot in range(n):
        if not state.active[slot]:
            continue
        for idx in _levels(sorted(state.groups[slot]), mu, level_gap):
            merged: dict[str, float] = {}
            if members is not None:
                for k in idx:
                    for label, weight in members[k].items():
                        merged[label] = merged.get(label, 0.0) + float(weight)
            enclosed = known = 0.0
            if containment is not None:
                enclosed = float(sum(containment[k][0] for k in idx))
                known = float(sum(containment[k][1] for k in idx))
            result.append(
                Cluster.from_components(w[idx], mu[idx], cov[idx], merged, enclosed, known)
            )
    return result


def _levels(idx: list[int], mu: Array, gap: float | None) -> list[list[int]]:
    """Return the components idx cut where their heights, sorted, jump by more than gap."""
    if gap is None or len(idx) < 2:
        return [idx]
    order = sorted(idx, key=lambda k: (float(mu[k, 2]), k))
    levels: list[list[int]] = [[order[0]]]
    for before, k in itertools.pairwise(order):
        if float(mu[k, 2]) - float(mu[before, 2]) > gap:
            levels.append([])
        levels[-1].append(k)
    return [sorted(level) for level in levels]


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


def _runnalls_block(
    wi: Array, xi: Array, ci: Array, li: Array, wj: Array, xj: Array, cj: Array, lj: Array
) -> Array:
    """Return B between components i and j given column-wise: w, x (3, ...), c (6, ...), ld.

    Broadcasts like ``wi + wj``; written symmetrically so B(i,j) == B(j,i) exactly.
    """
    W = wi + wj
    a = wi / W
    b = wj / W
    ab = a * b
    dx = xi[0] - xj[0]
    dy = xi[1] - xj[1]
    dz = xi[2] - xj[2]
    sxx = a * ci[0] + b * cj[0] + ab * (dx * dx)
    syy = a * ci[1] + b * cj[1] + ab * (dy * dy)
    szz = a * ci[2] + b * cj[2] + ab * (dz * dz)
    sxy = a * ci[3] + b * cj[3] + ab * (dx * dy)
    sxz = a * ci[4] + b * cj[4] + ab * (dx * dz)
    syz = a * ci[5] + b * cj[5] + ab * (dy * dz)
    det = sxx * (syy * szz - syz * syz) - sxy * (sxy * szz - sxz * syz)
    det += sxz * (sxy * syz - syy * sxz)
    return np.asarray(0.5 * (W * np.log(det) - (wi * li + wj * lj)))


def _runnalls_row(
    wa: float, xa: Array, ca: Array, la: float, w: Array, X: Array, C: Array, ld: Array
) -> Array:
    """Return B between one component (w, x (3,), c (6,), ld) and all (w, X (3, n), C (6, n))."""
    W = wa + w
    a = wa / W
    b = w / W
    D = xa[:, None] - X
    S = a * ca[:, None] + b * C + (a * b) * (D[_P] * D[_Q])
    sxx, syy, szz, sxy, sxz, syz = S
    det = sxx * (syy * szz - syz * syz) - sxy * (sxy * szz - sxz * syz)
    det += sxz * (sxy * syz - syy * sxz)
    return np.asarray(0.5 * (W * np.log(det) - (wa * la + w * ld)))


def _runnalls_fast(s: _State, target: int) -> None:
    """Runnalls with the pair costs computed once, then only the merged row and column.

    The cost matrix is symmetric; row minima (and their columns) are cached, and a row
    is rescanned only when its minimum pointed at one of the two merged clusters. Dead
    rows and columns are compacted away whenever half of them are dead.
    """
    n = len(s.w)
    # Compact, column-wise copies of the live clusters; slots[k] is k's slot in s.
    slots = np.arange(n)
    w = s.w.copy()
    X = np.ascontiguousarray(s.mu.T)
    C = np.ascontiguousarray(s.c6.T)
    ld = np.log(det6(s.c6))
    B = np.empty((n, n))
    block = max(1, 32768 // n)
    for lo in range(0, n, block):
        hi = min(n, lo + block)
        part = _runnalls_block(
            w[lo:hi, None], X[:, lo:hi, None], C[:, lo:hi, None], ld[lo:hi, None],
            w[lo:], X[:, lo:], C[:, lo:], ld[lo:],
        )  # fmt: skip
        B[lo:hi, lo:] = part
        B[lo:, lo:hi] = part.T
    np.fill_diagonal(B, np.inf)
    rowarg = np.argmin(B, axis=1)
    rowmin = B[np.arange(n), rowarg]
    alive = np.ones(n, dtype=bool)
    size = n
    while s.count > target:
        if size > 64 and 4 * s.count <= 3 * size:
            # Compact the live clusters, keeping their order (ties: lowest slot).
            keep = np.flatnonzero(alive)
            remap = np.zeros(size, dtype=np.intp)
            remap[keep] = np.arange(len(keep))
            B = B[np.ix_(keep, keep)]
            w, X, C, ld = w[keep], X[:, keep], C[:, keep], ld[keep]
            slots, rowmin = slots[keep], rowmin[keep]
            rowarg = remap[rowarg[keep]]
            size = len(keep)
            alive = np.ones(size, dtype=bool)
        i = int(np.argmin(rowmin))
        if rowmin[i] == np.inf:
            return
        j = int(rowarg[i])
        if not s.admissible(int(slots[i]), int(slots[j])):
            B[i, j] = B[j, i] = np.inf
            for k in (i, j):
                rowarg[k] = np.argmin(B[k])
                rowmin[k] = B[k, rowarg[k]]
            continue
        a, b = (i, j) if i < j else (j, i)
        slot = s.merge(int(slots[a]), int(slots[b]))
        w[a] = s.w[slot]
        X[:, a] = s.mu[slot]
        C[:, a] = s.c6[slot]
        ld[a] = np.log(det6(s.c6[slot]))
        alive[b] = False
        B[:, b] = np.inf  # row b is never read again
        rowmin[b] = np.inf
        row = _runnalls_row(w[a], X[:, a], C[:, a], ld[a], w, X, C, ld)
        row[~alive] = np.inf
        row[a] = np.inf
        B[a, :] = row
        B[:, a] = row
        stale = (rowarg == a) | (rowarg == b)
        stale[a] = True
        stale &= alive
        better = (row < rowmin) | ((row == rowmin) & (a < rowarg))
        better &= ~stale
        rowmin[better] = row[better]
        rowarg[better] = a
        for k in np.flatnonzero(stale).tolist():
            rowarg[k] = np.argmin(B[k])
            rowmin[k] = B[k, rowarg[k]]


def _cheapest_pairs_ref(
    s: _State, target: int, cost: Callable[[list[int], int, int], float]
) -> None:
    """Merge the cheapest admissible pair of live clusters until target remain (reference).

    ``cost(alive, i, j)`` is the cost of merging clusters i < j given the live ones; it is
    recomputed for every pair at every step.
    """
    blocked: set[tuple[int, int]] = set()
    while s.count > target:
        alive = [int(k) for k in np.flatnonzero(s.active)]
        best: tuple[float, int, int] | None = None
        for x, i in enumerate(alive):
            for j in alive[x + 1 :]:
                if (i, j) in blocked:
                    continue
                value = cost(alive, i, j)
                if best is None or value < best[0]:
                    best = (value, i, j)
        if best is None:
            return
        _, i, j = best
        if not s.admissible(i, j):
            blocked.add((i, j))
            continue
        a = s.merge(i, j)
        blocked = {p for p in blocked if a not in p}


def _runnalls_ref(s: _State, target: int) -> None:
    def cost(alive: list[int], i: int, j: int) -> float:
        return float(
            runnalls_cost(s.w[i], s.mu[i], from_sym6(s.c6[i]), s.w[j], s.mu[j], from_sym6(s.c6[j]))
        )

    _cheapest_pairs_ref(s, target, cost)


# --------------------------------------------------------------------------- West


def _west_fast(s: _State, target: int) -> None:
    """West: each step one vectorised KL row, from the lightest live cluster to all others."""
    n = len(s.w)
    slots = np.arange(n)
    w = s.w.copy()
    X = np.ascontiguousarray(s.mu.T)
    inv, det = inverse6(s.c6)
    INV = np.ascontiguousarray(inv.T)
    ld = np.log(det)
    alive = np.ones(n, dtype=bool)
    passed = np.zeros(n, dtype=bool)
    size = n
    while s.count > target:
        if size > 64 and 4 * s.count <= 3 * size:
            keep = np.flatnonzero(alive)
            w, X, INV, ld = w[keep], X[:, keep], INV[:, keep], ld[keep]
            slots, passed = slots[keep], passed[keep]
            size = len(keep)
            alive = np.ones(size, dtype=bool)
        candidates = np.where(alive & ~passed, w, np.inf)
        i = int(np.argmin(candidates))
        if candidates[i] == np.inf:
            return
        # KL(N_i ‖ N_j) = ½[tr(Σj⁻¹Σi) + (μj−μi)ᵀΣj⁻¹(μj−μi) − 3 + ln det Σj − ln det Σi]
        row = _kl_terms(s.c6[slots[i]], float(ld[i]), X - X[:, i, None], INV, ld)
        row[~alive] = np.inf
        row[i] = np.inf
        while True:
            j = int(np.argmin(row))
            if row[j] == np.inf:
                passed[i] = True
                break
            if s.admissible(int(slots[i]), int(slots[j])):
                a, b = (i, j) if i < j else (j, i)
                slot = s.merge(int(slots[a]), int(slots[b]))
                w[a] = s.w[slot]
                X[:, a] = s.mu[slot]
                inv_a, det_a = inverse6(s.c6[slot])
                INV[:, a] = inv_a
                ld[a] = np.log(det_a)
                alive[b] = False
                passed[a] = passed[b] = False
                # A passed cluster may now have the new cluster as an admissible partner.
                for p in np.flatnonzero(passed & alive).tolist():
                    if s.admissible(int(slots[p]), slot):
                        passed[p] = False
                break
            row[j] = np.inf


def _west_cost(s: _State, i: int, j: int) -> float:
    """Return KL(N_i ‖ N_j) of two clusters, with the arithmetic of the fast version."""
    _, det_i = inverse6(s.c6[i])
    inv_j, det_j = inverse6(s.c6[j])
    D = (s.mu[j] - s.mu[i])[:, None]
    row = _kl_terms(s.c6[i], float(np.log(det_i)), D, inv_j[:, None], np.log(det_j)[None])
    return float(row[0])


def _west_ref(s: _State, target: int) -> None:
    passed: set[int] = set()
    while s.count > target:
        alive = [int(i) for i in np.flatnonzero(s.active)]
        candidates = [i for i in alive if i not in passed]
        if not candidates:
            return
        i = min(candidates, key=lambda k: (s.w[k], k))
        partners = sorted((_west_cost(s, i, j), j) for j in alive if j != i)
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

    def cost(alive: list[int], i: int, j: int) -> float:
        keep = np.array([k for k in alive if k != i and k != j], dtype=np.intp)
        wm, mm, cm = merge_pair6(s.w[i], s.mu[i], s.c6[i], s.w[j], s.mu[j], s.c6[j])
        g = (
            np.append(s.w[keep], wm),
            np.vstack([s.mu[keep], mm[None]]),
            np.vstack([s.c6[keep], cm[None]]),
        )
        return _isd6(*f, *g)

    _cheapest_pairs_ref(s, target, cost)


def _overlap(wa: Array, Xa: Array, Ca: Array, wb: Array, Xb: Array, Cb: Array) -> Array:
    """Return wa·wb·N(μa; μb, Σa+Σb), column layout (X (3, ...), C (6, ...)), broadcasting."""
    sxx = Ca[0] + Cb[0]
    syy = Ca[1] + Cb[1]
    szz = Ca[2] + Cb[2]
    sxy = Ca[3] + Cb[3]
    sxz = Ca[4] + Cb[4]
    syz = Ca[5] + Cb[5]
    A = syy * szz - syz * syz
    D = sxz * syz - sxy * szz
    E = sxy * syz - syy * sxz
    det = sxx * A + sxy * D + sxz * E
    dx = Xa[0] - Xb[0]
    dy = Xa[1] - Xb[1]
    dz = Xa[2] - Xb[2]
    q = A * (dx * dx)
    q += (sxx * szz - sxz * sxz) * (dy * dy)
    q += (sxx * syy - sxy * sxy) * (dz * dz)
    q += 2.0 * (D * (dx * dy) + E * (dx * dz) + (sxy * sxz - sxx * syz) * (dy * dz))
    q /= det
    return np.asarray((wa * wb * _NORM) * np.exp(-0.5 * q) / np.sqrt(det))


def _williams_fast(s: _State, target: int) -> None:
    """Williams with cached per-pair terms of the integral squared difference.

    With f the original and g the current mixture and ⟨a, b⟩ = ∫ab, merging the pair
    (i, j) into m changes ISD(f, g) by

        cost(i, j) = L(i, j) + 2·⟨m, g−f⟩ − 2·⟨i, g−f⟩ − 2·⟨j, g−f⟩,

    where L(i, j) = ISD(i + j, m) depends on the pair only and is computed once. After a
    merge replaced p and q by r, g − f changed by r − p − q, so each per-pair ⟨m, g−f⟩
    and per-cluster ⟨k, g−f⟩ is updated with three Gaussian overlaps; a new pair's
    ⟨m, g−f⟩ sums only over the merged clusters, where g − f is non-zero. O(n) memory per
    pair, O(n²) work per merge.
    """
    n = len(s.w)
    w = s.w.copy()
    X = np.ascontiguousarray(s.mu.T)
    C = np.ascontiguousarray(s.c6.T)
    f_w, f_X, f_C = w.copy(), X.copy(), C.copy()
    alive = np.ones(n, dtype=bool)
    self_ov = _overlap(w, X, C, w, X, C)
    G = np.zeros(n)  # ⟨k, g − f⟩ for each live cluster k

    def pair_terms(pi: NDArray[np.intp], pj: NDArray[np.intp]) -> tuple[Array, ...]:
        mw, mX, mC = merge_pair6(w[pi], X[:, pi].T, C[:, pi].T, w[pj], X[:, pj].T, C[:, pj].T)
        mX, mC = np.ascontiguousarray(mX.T), np.ascontiguousarray(mC.T)
        wi, Xi, Ci = w[pi], X[:, pi], C[:, pi]
        wj, Xj, Cj = w[pj], X[:, pj], C[:, pj]
        L = self_ov[pi] + self_ov[pj] + 2.0 * _overlap(wi, Xi, Ci, wj, Xj, Cj)
        L += _overlap(mw, mX, mC, mw, mX, mC)
        L -= 2.0 * (_overlap(mw, mX, mC, wi, Xi, Ci) + _overlap(mw, mX, mC, wj, Xj, Cj))
        return mw, mX, mC, L

    def residual_overlap(mw: Array, mX: Array, mC: Array) -> Array:
        """Return ⟨m, g − f⟩ for each m, summing only over merged clusters."""
        merged = [k for k in np.flatnonzero(alive).tolist() if len(s.groups[k]) > 1]
        if not merged:
            return np.zeros(len(mw))
        absorbed = np.array([o for k in merged for o in s.groups[k]], dtype=np.intp)
        rw = np.concatenate([w[merged], -f_w[absorbed]])
        rX = np.concatenate([X[:, merged], f_X[:, absorbed]], axis=1)
        rC = np.concatenate([C[:, merged], f_C[:, absorbed]], axis=1)
        out = np.empty(len(mw))
        step = max(1, 3 * _CHUNK // len(rw))
        for lo in range(0, len(mw), step):
            hi = lo + step
            block = _overlap(
                mw[lo:hi, None], mX[:, lo:hi, None], mC[:, lo:hi, None],
                rw[None], rX[:, None], rC[:, None],
            )  # fmt: skip
            out[lo:hi] = block.sum(axis=1)
        return out

    # Pair storage with a fixed capacity: dead pairs are swap-removed, new ones appended.
    pi, pj = np.triu_indices(n, 1)
    P = len(pi)
    mw, mX, mC, L = pair_terms(pi, pj)
    E = np.zeros(P)  # ⟨m, g − f⟩ per pair: 0 while g = f
    while s.count > target and P > 0:
        cost = L[:P] + 2.0 * (E[:P] - (G[pi[:P]] + G[pj[:P]]))
        best = float(np.min(cost))
        if best == np.inf:
            return
        ties = np.flatnonzero(cost == best)
        k = int(ties[np.argmin(pi[ties] * n + pj[ties])])
        i, j = int(pi[k]), int(pj[k])
        if not s.admissible(i, j):
            L[k] = np.inf
            continue
        old_w = np.array([w[i], w[j]])
        old_X, old_C = X[:, [i, j]], C[:, [i, j]]
        a = s.merge(i, j)
        b = j
        w[a], X[:, a], C[:, a] = s.w[a], s.mu[a], s.c6[a]
        w[b] = 0.0
        alive[b] = False
        gone = (pi[:P] == a) | (pj[:P] == a) | (pi[:P] == b) | (pj[:P] == b)
        # The merge replaced p and q by r: g − f changed by r − p − q.
        cw = np.concatenate([[w[a]], -old_w])
        cX = np.concatenate([X[:, [a]], old_X], axis=1)
        cC = np.concatenate([C[:, [a]], old_C], axis=1)
        for lo in range(0, P, _CHUNK):
            hi = min(P, lo + _CHUNK)
            E[lo:hi] += _overlap(
                mw[None, lo:hi], mX[:, None, lo:hi], mC[:, None, lo:hi],
                cw[:, None], cX[..., None], cC[..., None],
            ).sum(axis=0)  # fmt: skip
        live = np.flatnonzero(alive)
        G[live] += _overlap(w[None, live], X[:, None, live], C[:, None, live], cw[:, None],
                            cX[..., None], cC[..., None]).sum(axis=0)  # fmt: skip
        self_ov[a] = _overlap(w[a], X[:, a], C[:, a], w[a], X[:, a], C[:, a])
        G[a] = residual_overlap(w[a : a + 1], X[:, a : a + 1], C[:, a : a + 1])[0]
        # Swap-remove the dead pairs: fill holes below the new end from live pairs above it.
        dead = np.flatnonzero(gone)
        end = P - len(dead)
        holes = dead[dead < end]
        tail = np.arange(end, P)
        movers = tail[~gone[end:P]]
        for array in (pi, pj, mw, L, E):
            array[holes] = array[movers]
        mX[:, holes] = mX[:, movers]
        mC[:, holes] = mC[:, movers]
        P = end
        others = live[live != a]
        ni = np.minimum(others, a)
        nj = np.maximum(others, a)
        nw, nX, nC, nL = pair_terms(ni, nj)
        new = slice(P, P + len(ni))
        pi[new], pj[new], mw[new], L[new] = ni, nj, nw, nL
        mX[:, new], mC[:, new] = nX, nC
        E[new] = residual_overlap(nw, nX, nC)
        P += len(ni)
