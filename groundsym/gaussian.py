"""Gaussian value types shared by the spatial memory, its queries and grounding.

Positions are in the world frame (z up, metres); covariances in m².
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def frozen_array(
    values: ArrayLike, shape: tuple[int | None, ...], what: str
) -> NDArray[np.float64]:
    """Return a read-only float64 copy of values; ValueError unless shape matches (None = any)."""
    array = np.array(values, dtype=np.float64)
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        raise ValueError(f"{what} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite")
    array.setflags(write=False)
    return array


def moment_merge(
    weights: NDArray[np.float64], means: NDArray[np.float64], covs: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Return (w, mean, cov) of the moment-preserving merge of n weighted Gaussians.

    Williams & Maybeck (2003): w = Σ wᵢ, μ = Σ wᵢμᵢ / w,
    Σ = Σ wᵢ (Σᵢ + (μᵢ − μ)(μᵢ − μ)ᵀ) / w. Shapes (n,), (n, 3), (n, 3, 3).
    """
    total = float(np.sum(weights))
    if total <= 0.0:
        raise ValueError("cannot merge components whose weights sum to 0")
    share = weights / total
    mean = share @ means
    diff = means - mean
    cov = np.einsum("i,ijk->jk", share, covs) + np.einsum("i,ij,ik->jk", share, diff, diff)
    cov = 0.5 * (cov + cov.T)
    return total, mean, cov


@dataclass(frozen=True, slots=True, eq=False)
class Cluster:
    """A cluster of a spatial generalization query: a merged Gaussian and what it holds.

    ``weight``, ``mean`` (3,) and ``cov`` (3, 3) are the moment-preserving merge of the
    components (``weights`` (n,), ``means`` (n, 3), ``covs`` (n, 3, 3)) it holds.
    Weights are the memory's own, aged weights (not normalised). ``members`` maps each
    class label to the total weight of its observations in this cluster. ``known`` is
    the weight of those whose containment is known (see
    :attr:`groundsym.observation.Observation.enclosed`), ``enclosed`` the weight of those
    the robot had to open a door or a drawer for.
    """

    weight: float
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    members: Mapping[str, float]
    enclosed: float = 0.0
    known: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", frozen_array(self.mean, (3,), "mean"))
        object.__setattr__(self, "cov", frozen_array(self.cov, (3, 3), "cov"))
        object.__setattr__(self, "weights", frozen_array(self.weights, (None,), "weights"))
        n = self.weights.shape[0]
        object.__setattr__(self, "means", frozen_array(self.means, (n, 3), "means"))
        object.__setattr__(self, "covs", frozen_array(self.covs, (n, 3, 3), "covs"))
        object.__setattr__(self, "members", MappingProxyType(dict(self.members)))
        if n == 0:
            raise ValueError("a cluster holds at least one component")
        if self.weight <= 0:
            raise ValueError(f"cluster weight must be positive, got {self.weight}")
        if not 0.0 <= self.enclosed <= self.known * (1 + 1e-9) + 1e-12:
            raise ValueError(
                f"enclosed weight {self.enclosed} must lie between 0 and the known weight "
                f"{self.known}"
            )

    @property
    def enclosed_share(self) -> float | None:
        """Return the share of the known weight the robot opened a door or drawer for."""
        return min(1.0, self.enclosed / self.known) if self.known > 0 else None

    @classmethod
    def from_components(
        cls,
        weights: ArrayLike,
        means: ArrayLike,
        covs: ArrayLike,
        members: Mapping[str, float],
        enclosed: float = 0.0,
        known: float = 0.0,
    ) -> Cluster:
        """Return the cluster of these components, its Gaussian their moment-preserving merge."""
        w = np.asarray(weights, dtype=np.float64)
        m = np.asarray(means, dtype=np.float64).reshape(-1, 3)
        c = np.asarray(covs, dtype=np.float64).reshape(-1, 3, 3)
        total, mean, cov = moment_merge(w, m, c)
        return cls(total, mean, cov, w, m, c, members, enclosed, known)

    @property
    def deviation(self) -> float:
        """Return the largest distance (m) from the merged mean to any component's mean."""
        return float(np.max(np.linalg.norm(self.means - self.mean, axis=1)))

    def to_json(self) -> dict[str, Any]:
        """Return the cluster as the JSON object of ``memory query --json``."""
        return {
            "weight": self.weight,
            "mean": self.mean.tolist(),
            "cov": self.cov.tolist(),
            "components": {
                "weights": self.weights.tolist(),
                "means": self.means.tolist(),
                "covs": self.covs.tolist(),
            },
            "members": dict(self.members),
            **({"enclosed": self.enclosed, "known": self.known} if self.known > 0 else {}),
        }
