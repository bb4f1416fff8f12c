"""Regions of space: membership, putdown candidates, the location-symbol protocols, boxes.

A location symbol's *region* is the Gaussian mixture of the cluster it was bound to.
This module is the one definition of what a region is used for:

- **Membership.** A position belongs to a region when its squared Mahalanobis distance
  to the region's merged Gaussian (the moment-preserving merge of its components,
  widened by :data:`REGION_TOLERANCE`) is at most the χ² quantile
  :data:`MEMBERSHIP_QUANTILE` (3 degrees of freedom) — not against the centimetre-wide
  components: a putdown 20 cm from earlier ones on the same table is still on the
  table. :func:`locate` names the region holding a position (the nearest when several
  do), and :func:`locate_near` also takes the nearest region whose mean lies within a
  floor distance when none holds it (a region often covers only part of its place: the
  lower board of a fridge, the one spot of a drawer seen used), nearest by height first
  (:func:`floor_distance`). :func:`rests_at` is the putdown's acceptance: a resting
  position inside the region, or one the robot will perceive at this symbol at the
  region's own height.
- **Putdown candidates.** :func:`region_draws` draws from the region's components and
  from its widened merged Gaussian; :func:`region_grid` sweeps a grid over it, most
  typical spots first, and :func:`surface_grid` one over the surface around it.
- **Protocols.** :class:`Symbol` and :class:`Symbols` are what the rest of the code needs
  of a location symbol and of a symbol table (``groundsym.symbols`` implements both).
- **Boxes.** :class:`Box` is an axis-aligned volume (a place's true extent).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Final, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.gaussian import Cluster, frozen_array

#: Default χ² quantile of region membership: a position belongs to a region when its squared
#: Mahalanobis distance to the region's merged Gaussian is at most χ²₃(0.99) ≈ 11.34
#: (3.37 standard deviations).
MEMBERSHIP_QUANTILE: Final = 0.99
#: Standard deviation (m) added isotropically to a region's merged covariance before a
#: membership test: a floor on the region's spread, because a table top is flat (its height
#: varies by millimetres across putdowns) while the perceived centre of an object on it sits
#: a few centimetres higher or lower depending on the object's size.
REGION_TOLERANCE: Final = 0.03
#: Where :meth:`GaussianRegion.sample` draws from: the region's components or its merged Gaussian.
SPREADS: Final = ("components", "merged")
#: The name :func:`locate` returns for a position no region contains.
UNKNOWN: Final = "unknown"
#: Standard deviation (m) along the floor that :func:`locate_near` allows a place beyond
#: its region when no region holds a position: about half a drawer's or a shelf board's
#: width, for a region learned from a few spots of its place.
PLACE_SPREAD: Final = 0.2
#: Floor distance (m) from a region's mean within which :func:`locate_near` takes the
#: nearest region for a position no region contains.
NEAR: Final = 0.6
#: A region farther than ``NEAR`` is still a candidate for :func:`locate_near` when the
#: position is within this many of its widened standard deviations (:func:`floor_distance`):
#: the far end of a long counter whose region was learned along its middle.
NEAR_SIGMAS: Final = 3.0


def chi2_quantile(quantile: float, dof: int = 3) -> float:
    """Return the χ² quantile with dof degrees of freedom (χ²ₖ(q) = 2·P⁻¹(k/2, q))."""
    if not 0.0 < quantile < 1.0:
        raise ValueError(f"quantile must be in (0, 1), got {quantile}")
    return _chi2_quantile(float(quantile), int(dof))


@functools.lru_cache(maxsize=64)
def _chi2_quantile(quantile: float, dof: int) -> float:
    from scipy.special import gammaincinv  # lazy: keeps the CLI quick to start

    return float(2.0 * gammaincinv(dof / 2.0, quantile))


class Symbol(Protocol):
    """What the code needs of a location symbol (``groundsym.symbols.LocationSymbol``).

    ``mean`` (3,) is the region's merged mean (world frame, m). A symbol may also have
    the merged covariance ``cov`` (3, 3), its components' ``means`` (n, 3) and a
    ``mahalanobis(position)`` distance, as a :class:`GaussianRegion` does; without them
    (a symbol standing for a box, say) the candidate draws come from ``sample`` alone,
    no grid is swept, and distances are Euclidean.
    """

    @property
    def name(self) -> str:
        """The symbol's PDDL name."""
        ...

    @property
    def function(self) -> str:
        """'in' for a container, 'on' for a surface."""
        ...

    @property
    def mean(self) -> NDArray[np.float64]:
        """The region's merged mean (3,)."""
        ...

    def contains(self, position: NDArray[np.float64]) -> bool:
        """Return True when position lies inside the region."""
        ...

    def sample(self, rng: np.random.Generator, n: int = 1) -> NDArray[np.float64]:
        """Return n positions (n, 3) drawn from the region's components."""
        ...


class GaussianSymbol(Symbol, Protocol):
    """A location symbol whose region is a Gaussian mixture (a :class:`GaussianRegion`)."""

    @property
    def cov(self) -> NDArray[np.float64]:
        """The region's merged covariance (3, 3)."""
        ...

    @property
    def means(self) -> NDArray[np.float64]:
        """The means (n, 3) of the region's components."""
        ...

    def mahalanobis(self, position: ArrayLike, tolerance: float = REGION_TOLERANCE) -> float:
        """Return the Mahalanobis distance of position to the region's merged Gaussian."""
        ...


class Symbols(Protocol):
    """What the code needs of a symbol table (``groundsym.symbols.SymbolTable``)."""

    def names(self) -> tuple[str, ...]:
        """Return the symbols' names."""
        ...

    def get(self, name: str) -> Symbol:
        """Return the symbol called name."""
        ...

    def function(self, name: str) -> str:
        """Return 'in' (container) or 'on' (surface)."""
        ...

    def locate(self, position: ArrayLike) -> str:
        """Return the symbol whose region holds position, or :data:`UNKNOWN`."""
        ...


class GaussianRegion:
    """Membership, distance and sampling of a region given by its Gaussian components.

    A class that mixes this in has ``weights`` (n,), ``means`` (n, 3), ``covs``
    (n, 3, 3) and their moment-preserving merge ``mean`` (3,), ``cov`` (3, 3).
    """

    __slots__ = ()
    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]

    @property
    def region(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return the region's components as (weights (n,), means (n, 3), covs (n, 3, 3))."""
        return self.weights, self.means, self.covs

    @property
    def weight(self) -> float:
        """Return the total memory weight of the region's components."""
        return float(np.sum(self.weights))

    def mahalanobis(self, position: ArrayLike, tolerance: float = REGION_TOLERANCE) -> float:
        """Return the Mahalanobis distance of position (3,) to the region's merged Gaussian.

        The merged covariance is widened by ``tolerance``² · I (m²), see
        :data:`REGION_TOLERANCE`.
        """
        point = np.asarray(position, dtype=np.float64)
        if point.shape != (3,):
            raise ValueError(f"position must have shape (3,), got {point.shape}")
        cov = self.cov + (tolerance**2) * np.eye(3)
        diff = point - self.mean
        return float(math.sqrt(max(float(diff @ np.linalg.solve(cov, diff)), 0.0)))

    def contains(
        self,
        position: ArrayLike,
        quantile: float = MEMBERSHIP_QUANTILE,
        tolerance: float = REGION_TOLERANCE,
    ) -> bool:
        """Return True when position lies inside the region at the χ² quantile (3 dof)."""
        return self.mahalanobis(position, tolerance) ** 2 <= chi2_quantile(quantile)

    def sample(
        self, rng: np.random.Generator, n: int = 1, spread: str = "components"
    ) -> NDArray[np.float64]:
        """Return n positions (n, 3) drawn from the region.

        ``spread="components"`` draws from the mixture of the region's components: near the
        spots where objects rested before, which are known to support them.
        ``spread="merged"`` draws from the merged Gaussian: anywhere in the region, also
        between and around earlier spots (a caller's filter must then check support).
        """
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        if spread not in SPREADS:
            raise ValueError(f"spread must be one of {', '.join(SPREADS)}, got {spread!r}")
        if spread == "merged":
            return rng.multivariate_normal(self.mean, self.cov, size=n, method="cholesky")
        share = self.weights / np.sum(self.weights)
        picks = rng.choice(len(share), size=n, p=share)
        chol = np.linalg.cholesky(self.covs)
        noise = rng.standard_normal((n, 3))
        return self.means[picks] + np.einsum("nij,nj->ni", chol[picks], noise)

    def to_cluster(self, members: Mapping[str, float]) -> Cluster:
        """Return the region as a :class:`groundsym.gaussian.Cluster` with these members."""
        return Cluster.from_components(self.weights, self.means, self.covs, members)


def containing(
    symbols: Iterable[GaussianSymbol],
    position: ArrayLike,
    quantile: float = MEMBERSHIP_QUANTILE,
    tolerance: float = REGION_TOLERANCE,
) -> list[str]:
    """Return the names of the symbols whose regions contain position, nearest first."""
    limit = chi2_quantile(quantile)
    hits = []
    for symbol in symbols:
        distance = symbol.mahalanobis(position, tolerance)
        if distance**2 <= limit:
            hits.append((distance, symbol.name))
    return [name for _, name in sorted(hits)]


def locate(
    symbols: Iterable[GaussianSymbol],
    position: ArrayLike,
    quantile: float = MEMBERSHIP_QUANTILE,
    tolerance: float = REGION_TOLERANCE,
) -> str:
    """Return the symbol whose region contains position (the nearest one), or :data:`UNKNOWN`."""
    hits = containing(symbols, position, quantile, tolerance)
    return hits[0] if hits else UNKNOWN


def locate_near(
    symbols: Symbols, position: ArrayLike, near: float = NEAR, sigmas: float = NEAR_SIGMAS
) -> str:
    """Return the symbol whose region holds position, else the nearest one, else UNKNOWN.

    The nearest of the symbols whose region mean lies within ``near`` m of position in
    the floor plane, or whose :func:`floor_distance` is at most ``sigmas``, by
    :func:`floor_distance`: a height off the region's counts as in membership, while an
    offset along the floor is allowed :data:`PLACE_SPREAD` more, since a place is wider
    than the spots seen on it. A knife 0.3 m to the side of the one spot a drawer was
    seen used at is in the drawer, not on the worktop 0.3 m above; a pot at the far end
    of a counter, 0.7 m from its region's mean and 0.26 m above the drawer's, is on the
    counter, not in the drawer below.
    """
    point = np.asarray(position, dtype=np.float64)
    found = str(symbols.locate(point))
    if found != UNKNOWN:
        return found
    best, best_distance = UNKNOWN, math.inf
    for name in symbols.names():
        symbol = symbols.get(name)
        mean = np.asarray(symbol.mean, dtype=np.float64)
        measured = floor_distance(symbol, point)
        if float(np.linalg.norm(point[:2] - mean[:2])) > near and measured > sigmas:
            continue
        if measured < best_distance:
            best, best_distance = name, measured
    return best


def floor_distance(symbol: Symbol, position: NDArray[np.float64]) -> float:
    """Return the Mahalanobis distance of position to a symbol, widened along the floor.

    The region's merged covariance gets :data:`PLACE_SPREAD`² on the floor axes and
    :data:`REGION_TOLERANCE`² on the height; a symbol without a covariance gives the
    Euclidean distance to its mean.
    """
    cov = getattr(symbol, "cov", None)
    diff = position - np.asarray(symbol.mean, dtype=np.float64)
    if cov is None:
        return float(np.linalg.norm(diff))
    widened = np.asarray(cov, dtype=np.float64) + np.diag(
        [PLACE_SPREAD**2, PLACE_SPREAD**2, REGION_TOLERANCE**2]
    )
    return float(math.sqrt(max(float(diff @ np.linalg.solve(widened, diff)), 0.0)))


def rests_at(
    symbol: Symbol,
    name: str,
    symbols: Symbols,
    rest: NDArray[np.float64],
    height_tolerance: float,
) -> bool:
    """Return True when an object resting at rest (3,) is at the symbol (called name).

    Inside its region, or where the robot will perceive it at this symbol (a spot of
    its place no other region holds, as ``symbols.locate`` tells) within
    ``height_tolerance`` m of the region's own height: never on another board, or down
    in an open drawer below it.
    """
    if symbol.contains(rest):
        return True
    return (
        symbols.locate(rest) == name
        and abs(float(rest[2]) - float(symbol.mean[2])) <= height_tolerance
    )


def region_draws(
    symbol: Symbol, rng: np.random.Generator, n: int, spread: float
) -> NDArray[np.float64]:
    """Return n candidate positions (n, 3) from a symbol's region, alternating two draws.

    Even draws come from the region's components (where things were put before), odd
    draws from the region's merged Gaussian widened ``spread`` times in the floor plane
    (the region as a whole: room beside earlier putdowns, which a few centimetre-wide
    components lack), at the height of a component draw: a region spanning several
    boards is tall, and its widened height would lie between boards, above the place
    or under the floor.
    """
    from_components = np.asarray(symbol.sample(rng, n), dtype=np.float64).reshape(n, 3)
    cov = getattr(symbol, "cov", None)
    if cov is None or spread <= 0:
        return from_components
    wide = rng.multivariate_normal(
        np.asarray(symbol.mean, dtype=np.float64), spread**2 * np.asarray(cov), size=n
    )
    out = from_components.copy()
    out[1::2, :2] = wide[1::2, :2]
    return out


def _put_heights(symbol: Symbol) -> list[float]:
    """Return the heights of a region's components, 5 cm apart or more (lowest first)."""
    mean = np.asarray(symbol.mean, dtype=np.float64)
    means = np.asarray(getattr(symbol, "means", mean[None, :]), dtype=np.float64).reshape(-1, 3)
    heights: list[float] = []
    for z in sorted(means[:, 2]):
        if not heights or z - heights[-1] >= 0.05:
            heights.append(float(z))
    return heights


def region_grid(
    symbol: Symbol, step: float = 0.03, limit: int = 600, extent: float = 2.5
) -> NDArray[np.float64]:
    """Return candidate positions (n, 3) on a grid over a symbol's region, most typical first.

    The grid covers the region's mean ± ``extent`` standard deviations in the floor
    plane, ``step`` m apart (wider when that would give more than ``limit`` points), at
    each height where things were put down before (the heights of the region's
    components, 5 cm apart or more). Points are ordered by their Mahalanobis distance
    in the floor plane (the heights of one spot one after another).
    """
    mean = np.asarray(symbol.mean, dtype=np.float64)
    cov = getattr(symbol, "cov", None)
    if cov is None:
        return np.empty((0, 3))
    plane = np.asarray(cov, dtype=np.float64)[:2, :2]
    sx, sy = (float(np.sqrt(max(plane[i, i], 1e-8))) for i in (0, 1))
    heights = _put_heights(symbol)
    per_height = max(1, limit // len(heights))
    area = (2 * extent * sx) * (2 * extent * sy)
    step = max(step, float(np.sqrt(area / per_height)))
    xs = np.arange(mean[0] - extent * sx, mean[0] + extent * sx + 1e-9, step)
    ys = np.arange(mean[1] - extent * sy, mean[1] + extent * sy + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys)
    flat = np.column_stack([gx.ravel(), gy.ravel()])
    offset = flat - mean[:2]
    distance = np.einsum("ni,ij,nj->n", offset, np.linalg.inv(plane), offset)
    points = np.concatenate([np.column_stack([flat, np.full(len(flat), z)]) for z in heights])
    order = np.argsort(np.tile(distance, len(heights)), kind="stable")
    return np.asarray(points[order][:limit])


def surface_grid(
    symbol: Symbol,
    radius: float,
    step: float = 0.03,
    limit: int = 600,
    extent: float = 2.5,
) -> NDArray[np.float64]:
    """Return candidate positions (n, 3) on a disc around a region, nearest its mean first.

    The rest of the place's surface that a narrow region (things always put at one
    spot) leaves out: a grid ``step`` m apart (wider when that would give more than
    ``limit`` points) on the disc of ``radius`` m around the region's mean in the floor
    plane, at the heights of :func:`region_grid`, without the points :func:`region_grid`
    with the same ``extent`` already covers. Ordered by distance from the mean.
    """
    mean = np.asarray(symbol.mean, dtype=np.float64)
    cov = getattr(symbol, "cov", None)
    if cov is None or radius <= 0:
        return np.empty((0, 3))
    plane = np.asarray(cov, dtype=np.float64)[:2, :2]
    half = extent * np.sqrt(np.maximum(np.diag(plane), 1e-8))
    heights = _put_heights(symbol)
    per_height = max(1, limit // len(heights))
    step = max(step, float(np.sqrt(np.pi * radius**2 / per_height)))
    ticks = np.arange(-radius, radius + 1e-9, step)
    gx, gy = np.meshgrid(ticks, ticks)
    offset = np.column_stack([gx.ravel(), gy.ravel()])
    keep = (np.hypot(offset[:, 0], offset[:, 1]) <= radius) & np.any(np.abs(offset) > half, axis=1)
    offset = offset[keep]
    flat = offset + mean[:2]
    distance = np.hypot(offset[:, 0], offset[:, 1])
    points = np.concatenate([np.column_stack([flat, np.full(len(flat), z)]) for z in heights])
    order = np.argsort(np.tile(distance, len(heights)), kind="stable")
    return np.asarray(points[order][:limit])


@dataclass(frozen=True, slots=True, eq=False)
class Box:
    """An axis-aligned box in the world frame: lower and upper corners (3,) in m."""

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", frozen_array(self.lo, (3,), "box low corner"))
        object.__setattr__(self, "hi", frozen_array(self.hi, (3,), "box high corner"))
        if np.any(self.hi < self.lo):
            raise ValueError(
                f"box high corner {self.hi.tolist()} must be >= low corner {self.lo.tolist()}"
            )

    def contains(self, point: ArrayLike, margin: float = 0.0) -> bool:
        """Return True when point (3,) lies inside the box grown by margin (m)."""
        q = np.asarray(point, dtype=np.float64)
        return bool(np.all(q >= self.lo - margin) and np.all(q <= self.hi + margin))

    def inside(self, points: ArrayLike, slack: float = 0.0) -> NDArray[np.bool_]:
        """Return which of points (n, 3) lie in the box grown by slack (m)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.all((p >= self.lo - slack) & (p <= self.hi + slack), axis=1)

    @property
    def centre(self) -> NDArray[np.float64]:
        """Return the centre (3,) of the box."""
        return (self.lo + self.hi) / 2
