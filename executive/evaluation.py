"""The ground truth's verdict on an episode: which true place a symbol stands for, goals met.

The executive judges its goals by its belief; an evaluator with the simulator's ground
truth (``place_at``, ``place_of``, ``open``, ``held``, ``places``) judges them by where
things really are (:func:`judge`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from groundsym.pddl.plan import Goal
from groundsym.region import Box, Symbol, Symbols


class Truth(Protocol):
    """What the judge reads of a world's ground truth (the simulator's ``GroundTruth``)."""

    @property
    def places(self) -> Mapping[str, Box]:
        """Each true place's volume."""
        ...

    @property
    def open(self) -> Mapping[str, bool]:
        """Each articulation's true state: open or not."""
        ...

    @property
    def held(self) -> str | None:
        """The object in the robot's hand, if any."""
        ...

    def place_of(self, name: str) -> str | None:
        """Return the true place an object is in, or None."""
        ...

    def place_at(self, point: ArrayLike) -> str | None:
        """Return the true place whose volume holds point, or None."""
        ...


@dataclass(frozen=True, slots=True)
class Verdict:
    """Whether the ground truth agrees that an episode reached its goals, and where not."""

    success: bool
    failures: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the verdict as a JSON object."""
        return {"success": self.success, "failures": list(self.failures)}


def true_place(truth: Truth, point: ArrayLike, slack: float = 0.15) -> str | None:
    """Return the true place whose volume holds point, else the one nearest it within slack m.

    A region's mean can fall in a gap between two volumes (between a drawer and the
    counter top above it); the nearest volume is then the place the symbol stands for.
    """
    place = truth.place_at(point)
    if place is not None:
        return str(place)
    q = np.asarray(point, dtype=np.float64)
    best, best_distance = None, slack
    for name, box in truth.places.items():
        gap = np.maximum(np.maximum(box.lo - q, q - box.hi), 0.0)
        distance = float(np.linalg.norm(gap))
        if distance <= best_distance:
            best, best_distance = str(name), distance
    return best


def symbol_place(truth: Truth, symbol: Symbol) -> str | None:
    """Return the true place a location symbol stands for.

    It is the place whose volume holds the symbol's region mean (:func:`true_place`)
    when the region lies in one place. A region over two places — a counter's that also
    took in the drawer below it — can have its mean inside the smaller one; the place
    then is the one holding most of the region's weight (its components' means, each
    located by :func:`true_place`). Ties go to the mean's place.
    """
    at_mean = true_place(truth, symbol.mean)
    weights = getattr(symbol, "weights", None)
    means = getattr(symbol, "means", None)
    if weights is None or means is None:
        return at_mean
    share: dict[str, float] = {}
    for weight, mean in zip(np.asarray(weights), np.asarray(means).reshape(-1, 3), strict=True):
        place = true_place(truth, mean)
        if place is not None:
            share[place] = share.get(place, 0.0) + float(weight)
    if not share:
        return at_mean
    return max(sorted(share), key=lambda p: (share[p], p == at_mean))


def judge(
    truth: Truth,
    symbols: Symbols,
    goals: Iterable[Goal],
    doors: Mapping[str, str] | None = None,
) -> Verdict:
    """Return the verdict of the ground truth on an episode's goals.

    ``truth`` is the simulator's ground truth (``place_at``, ``place_of``, ``open``):
    a goal ``(at x y)`` holds when x rests inside the true volume of the place symbol y
    stands for (:func:`symbol_place`: the place holding its region mean, or most of its
    region when that spans two places); ``(not (open c))`` when
    the door tied to c is closed (``doors``: symbol -> articulation). The executive's
    belief plays no part.
    """
    failures = []
    for goal in goals:
        fact, positive = goal.fact, goal.positive
        if fact[0] == "at" and len(fact) == 3 and positive:
            item, symbol = fact[1], fact[2]
            place = symbol_place(truth, symbols.get(symbol))
            if place is None:
                failures.append(f"no true place holds the region of {symbol}")
                continue
            found = truth.place_of(item)
            if found != place:
                failures.append(
                    f"{item} is {'held' if truth.held == item else f'in {found}'}, "
                    f"not in {place} ({symbol})"
                )
        elif fact[0] == "open" and len(fact) == 2 and not positive:
            door = (doors or {}).get(fact[1])
            if door is not None and truth.open.get(door, False):
                failures.append(f"{door} is open")
    return Verdict(not failures, tuple(failures))
