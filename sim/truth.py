"""The ground truth of the kitchen, for tests and evaluators only (never for the executive).

A :class:`GroundTruth` is a snapshot: every object's pose and class, every place's true
volume (an axis-aligned box in the world frame), which doors and drawers are open, and
what the hand holds. :meth:`GroundTruth.place_of` says which place an object is in.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import UnknownNameError
from groundsym.gaussian import frozen_array
from groundsym.region import Box


@dataclass(frozen=True, slots=True, eq=False)
class ObjectTruth:
    """An object's true state: instance name, class label, centre (3,), quaternion (4,)."""

    name: str
    label: str
    position: NDArray[np.float64]
    orientation: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))
        object.__setattr__(self, "orientation", frozen_array(self.orientation, (4,), "orientation"))


@dataclass(frozen=True, slots=True, eq=False)
class GroundTruth:
    """A snapshot of the world: objects, places' volumes, open articulations, held object."""

    objects: Mapping[str, ObjectTruth]
    places: Mapping[str, Box]
    open: Mapping[str, bool]
    held: str | None
    time: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", MappingProxyType(dict(self.objects)))
        object.__setattr__(self, "places", MappingProxyType(dict(self.places)))
        object.__setattr__(self, "open", MappingProxyType(dict(self.open)))

    def position(self, name: str) -> NDArray[np.float64]:
        """Return the centre (3,) of the named object."""
        return self._object(name).position

    def place_of(self, name: str) -> str | None:
        """Return the place whose volume holds the named object's centre, or None.

        The held object is in no place. Where volumes touch, the smallest wins.
        """
        obj = self._object(name)
        if name == self.held:
            return None
        return self.place_at(obj.position)

    def place_at(self, point: ArrayLike) -> str | None:
        """Return the place whose volume holds point (3,), or None (smallest volume wins)."""
        inside = [
            (float(np.prod(box.hi - box.lo)), place)
            for place, box in self.places.items()
            if box.contains(point, 0.005)
        ]
        return min(inside)[1] if inside else None

    def at(self, place: str) -> tuple[str, ...]:
        """Return the names of the objects in place, sorted."""
        if place not in self.places:
            raise UnknownNameError("place", place, self.places)
        return tuple(sorted(n for n in self.objects if self.place_of(n) == place))

    def _object(self, name: str) -> ObjectTruth:
        try:
            return self.objects[name]
        except KeyError:
            raise UnknownNameError("object", name, self.objects) from None
