"""Per-class Gaussian mixtures of the spatial memory (paper eq. 1) and their provenance.

:class:`Mixture` is the frozen view a query or a caller sees: weights (n,), means (n, 3)
in metres, covariances (n, 3, 3) in m², and for each component the observations it
absorbed (observation id → weight; the weights of a component's sources sum to its
weight). :class:`ComponentBuffer` is the mutable, incrementally updated store behind a
mixture; :class:`groundsym.memory.SpatialMemory` owns one per class and kind.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.gaussian import frozen_array
from groundsym.reduction import from_sym6, inverse6, to_sym6

Array = NDArray[np.float64]

#: The two mixtures kept per class: support (pickup, putdown) and seen observations.
KINDS: Final = ("support", "seen")

# Below this, the lazy aging scale is folded into the stored weights (avoids underflow).
_RESCALE_BELOW: Final = 1e-120


@dataclass(frozen=True, slots=True, eq=False)
class Mixture:
    """A class's Gaussian mixture: aged weights (n,), means (n, 3) m, covs (n, 3, 3) m².

    ``sources[i]`` maps the id of each observation component i absorbed to its share of
    the component's weight (aged like the component). ``kind`` is "support" or "seen".
    """

    label: str
    kind: str
    weights: Array
    means: Array
    covs: Array
    sources: tuple[Mapping[int, float], ...]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        object.__setattr__(self, "weights", frozen_array(self.weights, (None,), "weights"))
        n = len(self.weights)
        object.__setattr__(self, "means", frozen_array(self.means, (n, 3), "means"))
        object.__setattr__(self, "covs", frozen_array(self.covs, (n, 3, 3), "covs"))
        if np.any(self.weights <= 0):
            raise ValueError("mixture weights must be > 0")
        if len(self.sources) != n:
            raise ValueError(f"expected sources for {n} components, got {len(self.sources)}")
        object.__setattr__(self, "sources", tuple(MappingProxyType(dict(s)) for s in self.sources))

    def __len__(self) -> int:
        return len(self.weights)

    @property
    def total_weight(self) -> float:
        """Return the sum of the component weights."""
        return float(np.sum(self.weights))

    def members(self) -> list[dict[str, float]]:
        """Return, per component, its member labels with their weights ({label: weight})."""
        return [{self.label: float(w)} for w in self.weights]

    def density(self, points: ArrayLike) -> Array:
        """Return the mixture's (unnormalised) density at points (m, 3) as (m,)."""
        x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(self) == 0:
            return np.zeros(len(x))
        inv, det = inverse6(to_sym6(np.asarray(self.covs)))
        d = x[:, None, :] - self.means[None]
        q = np.einsum("mnk,nkl,mnl->mn", d, from_sym6(inv), d)
        norm = self.weights / np.sqrt((2 * np.pi) ** 3 * det)
        return np.asarray(np.exp(-0.5 * q) @ norm)

    def same_as(self, other: Mixture) -> bool:
        """Return True when other holds exactly the same components and sources."""
        return (
            self.label == other.label
            and self.kind == other.kind
            and np.array_equal(self.weights, other.weights)
            and np.array_equal(self.means, other.means)
            and np.array_equal(self.covs, other.covs)
            and [dict(s) for s in self.sources] == [dict(s) for s in other.sources]
        )

    def to_json(self) -> dict[str, Any]:
        """Return the mixture as a JSON object."""
        return {
            "label": self.label,
            "kind": self.kind,
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covs": self.covs.tolist(),
            "sources": [{str(k): v for k, v in s.items()} for s in self.sources],
        }


class ComponentBuffer:
    """The mutable components of one mixture, updated in place by :meth:`add` (eq. 2–4).

    Aging is lazy: the actual weight of component i is ``raw[i] * scale``, and aging
    multiplies ``scale`` by γ, so it costs O(1) whatever the number of components. Source
    weights (observation id → raw weight) share the same scale.
    """

    __slots__ = ("c6", "mu", "n", "raw", "scale", "sources", "trace")

    def __init__(self, capacity: int = 16) -> None:
        self.n = 0
        self.scale = 1.0
        self.raw = np.empty(capacity)
        self.mu = np.empty((capacity, 3))
        self.c6 = np.empty((capacity, 6))
        self.trace = np.empty(capacity)
        self.sources: list[dict[int, float]] = []

    @classmethod
    def from_arrays(
        cls,
        scale: float,
        raw: Array,
        mu: Array,
        c6: Array,
        sources: list[dict[int, float]],
    ) -> ComponentBuffer:
        """Return a buffer holding exactly these raw weights, means, covs (as 6) and sources."""
        n = len(raw)
        buffer = cls(max(16, 2 * n))
        buffer.n = n
        buffer.scale = float(scale)
        buffer.raw[:n] = raw
        buffer.mu[:n] = mu
        buffer.c6[:n] = c6
        buffer.trace[:n] = c6[:, 0] + c6[:, 1] + c6[:, 2]
        buffer.sources = sources
        return buffer

    def copy(self) -> ComponentBuffer:
        """Return an independent copy of this buffer."""
        n = self.n
        return ComponentBuffer.from_arrays(
            self.scale,
            self.raw[:n].copy(),
            self.mu[:n].copy(),
            self.c6[:n].copy(),
            [dict(s) for s in self.sources],
        )

    def _grow(self) -> None:
        cap = 2 * len(self.raw)
        for name in ("raw", "mu", "c6", "trace"):
            old = getattr(self, name)
            new = np.empty((cap, *old.shape[1:]))
            new[: self.n] = old[: self.n]
            setattr(self, name, new)

    def _remove(self, keep: NDArray[np.bool_]) -> None:
        n = self.n
        m = int(np.count_nonzero(keep))
        self.raw[:m] = self.raw[:n][keep]
        self.mu[:m] = self.mu[:n][keep]
        self.c6[:m] = self.c6[:n][keep]
        self.trace[:m] = self.trace[:n][keep]
        self.sources = [s for s, k in zip(self.sources, keep.tolist(), strict=True) if k]
        self.n = m

    def _delete(self, b: int) -> None:
        n = self.n
        if b < n - 1:
            self.raw[b : n - 1] = self.raw[b + 1 : n]
            self.mu[b : n - 1] = self.mu[b + 1 : n]
            self.c6[b : n - 1] = self.c6[b + 1 : n]
            self.trace[b : n - 1] = self.trace[b + 1 : n]
        del self.sources[b]
        self.n = n - 1

    def add(
        self,
        obs_id: int,
        mean: Array,
        cov6: Array,
        gamma: float,
        prune_below: float,
        merge_below: float,
    ) -> None:
        """Age, prune, append the observation with weight 1, then merge (eq. 2, 3, 1, 4)."""
        # 1. Aging (eq. 2): w <- gamma * w for every component, via the shared scale.
        if gamma != 1.0:
            self.scale *= gamma
            if self.scale < _RESCALE_BELOW:
                self._rescale()
        n = self.n
        # 2. Pruning (eq. 3): drop components whose weight is below W_prune (or underflowed).
        if n:
            weights = self.raw[:n] * self.scale
            drop = weights < prune_below if prune_below > 0.0 else ~(weights > 0.0)
            if drop.any():
                self._remove(~drop)
                n = self.n
        # 3. The observation becomes a component of weight 1.
        if n == len(self.raw):
            self._grow()
        w = 1.0 / self.scale
        self.raw[n] = w
        self.mu[n] = mean
        self.c6[n] = cov6
        self.trace[n] = cov6[0] + cov6[1] + cov6[2]
        self.sources.append({obs_id: w})
        self.n = n + 1
        # 4. Merging (eq. 4): merge while some pair is closer than D_min. Before this add,
        # no pair was (aging and pruning move no mean), so only pairs with the newest or
        # the latest merged component can be; take the closest, ties to the lowest index.
        if merge_below > 0.0:
            k = n
            while self.n > 1:
                j = self._closest(k, merge_below)
                if j < 0:
                    break
                k = self._merge(k, j)

    def _closest(self, k: int, limit: float) -> int:
        """Return the component nearest to k with Mahalanobis distance < limit, or -1."""
        n = self.n
        diff = self.mu[:n] - self.mu[k]
        dist2 = np.einsum("ij,ij->i", diff, diff)
        # d² = diffᵀ S⁻¹ diff ≥ |diff|² / tr(S): only these can be closer than the limit.
        near = dist2 < (limit * limit) * (self.trace[:n] + self.trace[k])
        near[k] = False
        idx = np.flatnonzero(near).tolist()
        if not idx:
            return -1
        # Few candidates (the usual case): plain float arithmetic beats array overhead.
        ck = self.c6[k].tolist()
        best, best_q = -1, limit * limit
        for j in idx:
            a, b, c, d, e, f = (x + y for x, y in zip(self.c6[j].tolist(), ck, strict=True))
            x, y, z = diff[j].tolist()
            A = b * c - f * f
            D = e * f - d * c
            E = d * f - b * e
            det = a * A + d * D + e * E
            if not det > 0.0:
                continue  # a numerically singular pair: no distance to trust, no merge
            q = (
                A * x * x
                + (a * c - e * e) * y * y
                + (a * b - d * d) * z * z
                + 2.0 * (D * x * y + E * x * z + (d * e - a * f) * y * z)
            ) / det
            if q < best_q:
                best, best_q = j, q
        return best

    def _merge(self, i: int, j: int) -> int:
        """Merge components i and j (moment-preserving) into the lower slot; return it."""
        a, b = (i, j) if i < j else (j, i)
        wa, wb = float(self.raw[a]), float(self.raw[b])
        w = wa + wb
        sa, sb = wa / w, wb / w
        ma, mb = self.mu[a].tolist(), self.mu[b].tolist()
        d = [p - q for p, q in zip(ma, mb, strict=True)]
        ab = sa * sb
        outer = [d[0] * d[0], d[1] * d[1], d[2] * d[2], d[0] * d[1], d[0] * d[2], d[1] * d[2]]
        c6 = [
            sa * p + sb * q + ab * o
            for p, q, o in zip(self.c6[a].tolist(), self.c6[b].tolist(), outer, strict=True)
        ]
        self.raw[a] = w
        self.mu[a] = [sa * p + sb * q for p, q in zip(ma, mb, strict=True)]
        self.c6[a] = c6
        self.trace[a] = c6[0] + c6[1] + c6[2]
        big, small = self.sources[a], self.sources[b]
        if len(small) > len(big):
            big, small = small, big
        for obs_id, weight in small.items():
            big[obs_id] = big.get(obs_id, 0.0) + weight
        self.sources[a] = big
        self._delete(b)
        return a

    def _rescale(self) -> None:
        n = self.n
        self.raw[:n] *= self.scale
        for source in self.sources:
            for key in source:
                source[key] *= self.scale
        self.scale = 1.0
        keep = self.raw[:n] > 0.0
        if not keep.all():
            self._remove(keep)

    def snapshot(self, label: str, kind: str) -> Mixture:
        """Return the frozen Mixture of the current components (actual, aged weights)."""
        n = self.n
        s = self.scale
        return Mixture(
            label,
            kind,
            self.raw[:n] * s,
            self.mu[:n].copy(),
            from_sym6(self.c6[:n]),
            tuple({k: v * s for k, v in src.items()} for src in self.sources),
        )
