"""The world state the executive plans from: where each object is, what is open, what is held.

A :class:`WorldState` is the ``world.json`` file between the memory and the problem
generator::

    {"objects": [{"name": "cup-1", "class": "cup", "at": "table", "position": [x, y, z]}],
     "open": {"fridge": false}, "holding": {"hand": null}}

``at`` names the location symbol whose region holds the object (``null`` when no
region holds it); ``position`` is the object's latest position in the world frame
(metres) or ``null``. :func:`snapshot` makes one from the spatial memory and the
symbol table: each object's latest observation goes to the symbol whose region holds
it, every container is closed and every hand empty unless the caller says otherwise.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError, SourceError, UnknownNameError
from groundsym.files import parse_json, write_text_atomic
from groundsym.observation import NAME, Observation
from groundsym.region import Symbols

#: The name of the hand when the caller names none.
DEFAULT_HANDS = ("hand",)


class WorldStateError(InputError, ValueError):
    """A world state is inconsistent: a bad name, an object twice, a held object placed, ..."""


class WorldFileError(SourceError):
    """A world.json file cannot be read: bad JSON, or a field of the wrong kind."""


def check_name(name: object, what: str) -> str:
    """Return name if it is a legal lower-case PDDL name; raise WorldStateError otherwise."""
    if not isinstance(name, str) or not NAME.match(name):
        raise WorldStateError(
            f"{what} must be a lower-case PDDL name (a letter, then letters, digits, '-' or '_'), "
            f"got {name!r}"
        )
    return name


@dataclass(frozen=True, slots=True, eq=False)
class ObjectState:
    """One object: name, class, the symbol it is at (None: unknown), position (3,) or None."""

    name: str
    cls: str
    at: str | None = None
    position: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        check_name(self.name, "an object's name")
        check_name(self.cls, f"the class of {self.name!r}")
        if self.at is not None:
            check_name(self.at, f"the location of {self.name!r}")
        if self.position is not None:
            try:
                array = np.array(self.position, dtype=np.float64)
            except (TypeError, ValueError):
                raise WorldStateError(
                    f"the position of {self.name!r} must be 3 numbers (m), got {self.position!r}"
                ) from None
            if array.shape != (3,) or not np.all(np.isfinite(array)):
                raise WorldStateError(
                    f"the position of {self.name!r} must be 3 finite numbers (m), "
                    f"got {array.tolist()}"
                )
            array.setflags(write=False)
            object.__setattr__(self, "position", array)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ObjectState):
            return NotImplemented
        same_position = (self.position is None and other.position is None) or (
            self.position is not None
            and other.position is not None
            and bool(np.array_equal(self.position, other.position))
        )
        return (self.name, self.cls, self.at) == (other.name, other.cls, other.at) and same_position

    __hash__ = None  # type: ignore[assignment]

    def to_json(self) -> dict[str, Any]:
        """Return the world.json record of this object."""
        return {
            "name": self.name,
            "class": self.cls,
            "at": self.at,
            "position": None if self.position is None else self.position.tolist(),
        }


@dataclass(frozen=True, slots=True)
class WorldState:
    """Objects and where they are, which containers are open, what each hand holds."""

    objects: tuple[ObjectState, ...]
    open: Mapping[str, bool]
    holding: Mapping[str, str | None]

    def __post_init__(self) -> None:
        objects = tuple(self.objects)
        for obj in objects:
            if not isinstance(obj, ObjectState):
                raise WorldStateError(f"objects must be ObjectState, got {type(obj).__name__}")
        names = [obj.name for obj in objects]
        for name in names:
            if names.count(name) > 1:
                raise WorldStateError(f"object {name!r} is listed twice; each object once")
        opened: dict[str, bool] = {}
        for place, value in dict(self.open).items():
            check_name(place, "a container's name")
            if not isinstance(value, bool):
                raise WorldStateError(f"open[{place!r}] must be true or false, got {value!r}")
            opened[place] = value
        holding: dict[str, str | None] = {}
        held_by: dict[str, str] = {}
        by_name = {obj.name: obj for obj in objects}
        for hand, item in dict(self.holding).items():
            check_name(hand, "a hand's name")
            if item is not None:
                if item not in by_name:
                    raise WorldStateError(
                        f"hand {hand!r} holds {item!r}, which is not among the objects "
                        f"({', '.join(sorted(by_name)) or 'none'}); add it to objects"
                    )
                if item in held_by:
                    raise WorldStateError(
                        f"{item!r} is held by both {held_by[item]!r} and {hand!r}; one hand only"
                    )
                if by_name[item].at is not None:
                    raise WorldStateError(
                        f"{item!r} is held by {hand!r} but also at {by_name[item].at!r}; "
                        "a held object has no location (set its 'at' to null)"
                    )
                held_by[item] = hand
            holding[hand] = item
        if not holding:
            raise WorldStateError('a world state needs at least one hand, e.g. {"hand": null}')
        object.__setattr__(self, "objects", objects)
        object.__setattr__(self, "open", MappingProxyType(opened))
        object.__setattr__(self, "holding", MappingProxyType(holding))

    def get(self, name: str) -> ObjectState:
        """Return the object called name; raise UnknownNameError if there is none."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise UnknownNameError("object", name, (obj.name for obj in self.objects))

    def at(self, place: str) -> tuple[ObjectState, ...]:
        """Return the objects at place, in the order of the state."""
        return tuple(obj for obj in self.objects if obj.at == place)

    def held(self) -> frozenset[str]:
        """Return the names of the objects held in a hand."""
        return frozenset(item for item in self.holding.values() if item is not None)

    def to_json(self) -> dict[str, Any]:
        """Return the world.json document of this state."""
        return {
            "objects": [obj.to_json() for obj in self.objects],
            "open": dict(self.open),
            "holding": dict(self.holding),
        }

    @classmethod
    def from_json(cls, document: Any) -> WorldState:
        """Return the state of a world.json document; raise WorldStateError if it is bad."""
        if not isinstance(document, dict):
            raise WorldStateError(f"expected a JSON object, got {type(document).__name__}")
        extra = sorted(set(document) - {"objects", "open", "holding"})
        if extra:
            raise WorldStateError(f"unknown field {extra[0]!r} (known: holding, objects, open)")
        records = document.get("objects", [])
        if not isinstance(records, list):
            raise WorldStateError(f"'objects' must be a list, got {type(records).__name__}")
        objects = []
        for index, record in enumerate(records):
            if not isinstance(record, dict):
                raise WorldStateError(
                    f"objects[{index}] must be a JSON object, got {type(record).__name__}"
                )
            missing = [key for key in ("name", "class") if key not in record]
            if missing:
                raise WorldStateError(f"objects[{index}] lacks {missing[0]!r}")
            unknown = sorted(set(record) - {"name", "class", "at", "position"})
            if unknown:
                raise WorldStateError(
                    f"objects[{index}] has unknown field {unknown[0]!r} "
                    "(known: at, class, name, position)"
                )
            objects.append(
                ObjectState(
                    record["name"], record["class"], record.get("at"), record.get("position")
                )
            )
        opened = document.get("open", {})
        holding = document.get("holding", {"hand": None})
        for key, value in (("open", opened), ("holding", holding)):
            if not isinstance(value, dict):
                raise WorldStateError(f"{key!r} must be a JSON object, got {type(value).__name__}")
        return cls(tuple(objects), opened, holding)

    @classmethod
    def load(cls, path: str | Path) -> WorldState:
        """Return the state in a world.json file; raise WorldFileError if it cannot be read."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise WorldFileError(
                "no such world state file; make one with `groundsym world snapshot`", path
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise WorldFileError(f"cannot read the world state: {exc}", path) from None
        document = parse_json(text, path, WorldFileError, _expected_world_state)
        try:
            return cls.from_json(document)
        except WorldStateError as exc:
            raise WorldFileError(str(exc), path) from None

    def save(self, path: str | Path) -> None:
        """Write this state to path as world.json, atomically."""
        write_text_atomic(path, json.dumps(self.to_json(), indent=2) + "\n")


def _expected_world_state(reason: str) -> str:
    return f"expected a JSON world state, {reason[0].lower()}{reason[1:]}"


class LatestObservations(Protocol):
    """What :func:`snapshot` needs of a spatial memory."""

    def latest_observations(self) -> Mapping[str, Observation]:
        """Return each object's most recent observation."""
        ...


def snapshot(
    memory: LatestObservations,
    symbols: Symbols,
    *,
    hands: Iterable[str] = DEFAULT_HANDS,
    open: Mapping[str, bool] | None = None,
    holding: Mapping[str, str | None] | None = None,
) -> WorldState:
    """Return the world state of memory: each object at the symbol whose region holds it.

    Every container symbol (function "in") is closed and every hand empty unless
    ``open`` / ``holding`` say otherwise; an object no region holds gets ``at=None``.
    Objects are sorted by name so the same memory gives the same file.
    """
    latest = memory.latest_observations()
    held = {item for item in (holding or {}).values() if item is not None}
    objects = []
    for name in sorted(latest):
        observation = latest[name]
        place = None if name in held else symbols.locate(observation.mean)
        objects.append(
            ObjectState(
                name,
                observation.label,
                None if place in (None, "unknown") else place,
                observation.mean,
            )
        )
    opened = {symbol: False for symbol in symbols.names() if symbols.get(symbol).function == "in"}
    for place, value in (open or {}).items():
        if place not in opened:
            raise UnknownNameError("container", place, opened)
        opened[place] = value
    hands_state: dict[str, str | None] = dict.fromkeys(hands)
    hands_state.update(holding or {})
    return WorldState(tuple(objects), opened, hands_state)


def positions(state: WorldState) -> dict[str, NDArray[np.float64]]:
    """Return each object's position (objects without one left out)."""
    return {obj.name: obj.position for obj in state.objects if obj.position is not None}
