"""A small scripted World for testing the executive without physics.

Places are axis-aligned boxes (a container has a door), each with a stand in front of
it; the robot must stand at a place's stand to act there and sees only that place (its
objects, and its door open or closed). Objects sit at positions; a pick grasps the
object of the class asked for nearest the position given, within
:data:`groundsym.world.GRASP_TOLERANCE`; a place puts the held one down at a position
(snapped onto the place's floor), refused when the place is full or another object is
in the way. Like a real robot's, the world's answers tell only what was sensed: the map
(:meth:`ScriptedWorld.check_on_map`) knows the boxes and no objects, and no message
names an object the robot has not perceived. Deterministic failures are injected by
script: an action fails with a reason, an action reports success but its effect is
different (the object ends elsewhere), a person moves an object or opens or closes a
door after step k. The camera is real enough for :meth:`groundsym.world.View.covers`: a
look-at view, a perspective projection and a depth image, which stops at a closed door.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from groundsym.observation import Observation
from groundsym.world import (
    GRASP_TOLERANCE,
    Articulation,
    ArticulationSeen,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
    View,
)

CAMERA_HEIGHT = 1.3
STAND_OFFSET = 0.9
#: The full size (m) of every class's shape model unless ScriptedWorld.sizes says otherwise.
DEFAULT_SIZE = (0.08, 0.08, 0.1)
#: Two objects' centres closer than this (m) collide at a put-down.
TOUCHING = 0.06


@dataclass(frozen=True, slots=True, eq=False)
class Place:
    """A place: name, box corners lo (3,) and hi (3,) (z: lo is the floor), door or not."""

    name: str
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    door: str | None = None

    @property
    def centre(self) -> NDArray[np.float64]:
        """Return the centre of the box."""
        return np.asarray((self.lo + self.hi) / 2)

    @property
    def stand(self) -> str:
        """Return the name of the stand in front of the place."""
        return f"{self.name}-stand"

    @property
    def stand_position(self) -> NDArray[np.float64]:
        """Return the base position of the stand (in front: smaller y)."""
        c = self.centre
        return np.array([c[0], self.lo[1] - STAND_OFFSET, 0.0])

    def holds(self, position: NDArray[np.float64]) -> bool:
        """Return True when position is inside the box (with 1 cm slack)."""
        p = np.asarray(position)
        return bool(np.all(p >= self.lo - 0.01) and np.all(p <= self.hi + 0.01))


def place(name: str, x: float, *, door: bool = False, z: float = 0.75) -> Place:
    """Return a 0.6 × 0.4 × 0.3 m place centred at x (y from 0 to 0.4), floor at height z."""
    return Place(
        name,
        np.array([x - 0.3, 0.0, z]),
        np.array([x + 0.3, 0.4, z + 0.3]),
        f"{name}-door" if door else None,
    )


def kitchen_places() -> tuple[Place, ...]:
    """Return five places 2 m apart: a fridge and a cupboard with doors, table, counter, shelf."""
    return (
        place("fridge", 0.0, door=True, z=0.5),
        place("table", 2.0),
        place("counter", 4.0, z=0.9),
        place("cupboard", 6.0, door=True, z=1.2),
        place("shelf", 8.0, z=1.0),
    )


def look_at(eye: NDArray[np.float64], target: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the OpenGL view matrix of a camera at eye looking at target (z up)."""
    f = target - eye
    f = f / np.linalg.norm(f)
    up = np.array([0.0, 0.0, 1.0])
    s = np.cross(f, up)
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(
    fov_deg: float = 70.0, near: float = 0.05, far: float = 10.0
) -> NDArray[np.float64]:
    """Return an OpenGL perspective projection matrix (square image)."""
    t = 1.0 / np.tan(np.radians(fov_deg) / 2)
    p = np.zeros((4, 4))
    p[0, 0] = p[1, 1] = t
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


@dataclass(slots=True)
class Failure:
    """A scripted failure: the n-th call (1-based) of an action fails with a reason.

    With ``silent`` the action reports success but the object comes to rest at
    ``position`` instead (a missing effect only perception can tell).
    """

    action: str  # "pick", "place", "open", "close", "move_to"
    reason: FailureReason
    call: int = 1
    silent: bool = False
    position: NDArray[np.float64] | None = None
    every: bool = False  # fail on every call from the n-th on


@dataclass(slots=True)
class Displacement:
    """A person moves an object to position right after the robot's n-th action (1-based)."""

    after: int
    object: str
    position: NDArray[np.float64]


@dataclass(slots=True)
class DoorMove:
    """A person opens or closes a door right after the robot's n-th action (1-based)."""

    after: int
    door: str
    open: bool = False


@dataclass(slots=True)
class ScriptedWorld:
    """A deterministic World: places, objects at positions, doors, scripted failures."""

    places: tuple[Place, ...]
    positions: dict[str, NDArray[np.float64]]
    labels: dict[str, str] = field(default_factory=dict)
    failures: list[Failure] = field(default_factory=list)
    displacements: list[Displacement] = field(default_factory=list)
    doors_open: dict[str, bool] = field(default_factory=dict)
    stand: str | None = None
    hand: str | None = None
    clock: float = 0.0
    actions: int = 0
    calls: dict[str, int] = field(default_factory=dict)
    trace: list[str] = field(default_factory=list)
    full: frozenset[str] = frozenset()  # places with no room left for a putdown
    capacity: dict[str, int] = field(default_factory=dict)  # place -> objects it holds at most
    blocked_by: dict[str, str] = field(default_factory=dict)  # item -> neighbour in the way
    door_moves: list[DoorMove] = field(default_factory=list)
    sizes: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # by class
    perceived: set[str] = field(default_factory=set)  # objects the robot has seen or held
    dark: bool = False  # the camera sees nothing (no views, no objects, no doors)
    sight: float | None = None  # a look sees only objects this near (m) where it looks
    picked_at: list[tuple[str, NDArray[np.float64]]] = field(default_factory=list)

    def __post_init__(self) -> None:
        for p in self.places:
            if p.door is not None:
                self.doors_open.setdefault(p.door, False)
        for name in self.positions:
            self.labels.setdefault(name, name.rsplit("-", 1)[0])
            self.positions[name] = np.asarray(self.positions[name], dtype=np.float64)

    # -- helpers -------------------------------------------------------------------------

    def place_named(self, name: str) -> Place:
        """Return the place of that name."""
        return next(p for p in self.places if p.name == name)

    def where(self, position: NDArray[np.float64]) -> Place | None:
        """Return the place whose box holds position, or None."""
        return next((p for p in self.places if p.holds(position)), None)

    def truth(self) -> dict[str, str | None]:
        """Return the place each object is truly in (None: held or nowhere)."""
        return {
            n: (
                None
                if n == self.hand
                else (lambda p: None if p is None else p.name)(self.where(pos))
            )
            for n, pos in self.positions.items()
        }

    def _is_closed(self, p: Place) -> bool:
        return p.door is not None and not self.doors_open[p.door]

    def _tick(self, action: str) -> Failure | None:
        self.clock += 1.0
        self.calls[action] = self.calls.get(action, 0) + 1
        n = self.calls[action]
        for f in self.failures:
            if f.action == action and (n == f.call or (f.every and n >= f.call)):
                return f
        return None

    def _after_action(self) -> None:
        self.actions += 1
        for d in self.displacements:
            if d.after == self.actions and d.object != self.hand:
                self.positions[d.object] = np.asarray(d.position, dtype=np.float64)
                self.trace.append(f"displaced {d.object}")
        for m in self.door_moves:
            if m.after == self.actions:
                self.doors_open[m.door] = m.open
                self.trace.append(f"person {'opened' if m.open else 'closed'} {m.door}")

    def _here(self) -> Place | None:
        return next((p for p in self.places if p.stand == self.stand), None)

    # -- the World protocol --------------------------------------------------------------

    def stands(self) -> tuple[StandPose, ...]:
        """Return one stand per place."""
        return tuple(StandPose(p.stand, p.stand_position, np.pi / 2) for p in self.places)

    def articulations(self) -> tuple[Articulation, ...]:
        """Return the doors of the map (handle at the front face of the box; no state)."""
        out = []
        for p in self.places:
            if p.door is not None:
                handle = np.array([p.hi[0], p.lo[1], (p.lo[2] + p.hi[2]) / 2])
                out.append(Articulation(p.door, "door", handle, p.stand))
        return tuple(out)

    def current_stand(self) -> str | None:
        """Return the stand the robot is at."""
        return self.stand

    def holding(self) -> str | None:
        """Return the held object."""
        return self.hand

    def time(self) -> float:
        """Return the clock."""
        return self.clock

    def move_to(self, stand: str) -> Outcome:
        """Move to a stand."""
        failure = self._tick("move_to")
        self.trace.append(f"move_to {stand}")
        if failure is not None:
            return Outcome.fail(failure.reason, "scripted failure")
        if stand not in {p.stand for p in self.places}:
            return Outcome.fail(FailureReason.NOT_FOUND, f"no stand {stand!r}")
        self.stand = stand
        return Outcome.ok(duration=1.0)

    def view(self) -> View | None:
        """Return the camera view of the current place, or None away from every stand."""
        here = self._here()
        if here is None:
            return None
        eye = here.stand_position + np.array([0.0, 0.0, CAMERA_HEIGHT])
        target = here.centre
        depth = np.full((16, 16), 50.0)
        if self._is_closed(here):
            # The door is the front face of the box: everything behind it is hidden.
            depth[:] = float(np.linalg.norm(np.array([target[0], here.lo[1], target[2]]) - eye))
        return View(look_at(eye, target), perspective(), depth)

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        """Report the objects inside the current place (none behind a closed door) and its door.

        With ``sight``, only the objects that near the looked-at target are seen.
        """
        self.trace.append("perceive")
        view = self.view()
        here = self._here()
        if view is None or here is None or self.dark:
            return Perception(())
        seen = []
        if not self._is_closed(here):
            for name, pos in sorted(self.positions.items()):
                near = (
                    self.sight is None
                    or target is None
                    or float(np.linalg.norm(pos - np.asarray(target))) <= self.sight
                )
                if name != self.hand and here.holds(pos) and near:
                    self.perceived.add(name)
                    seen.append(
                        Observation.isotropic(
                            self.labels[name], pos, 0.01, "seen", time=self.clock, object=name
                        )
                    )
        doors = (
            () if here.door is None else (ArticulationSeen(here.door, not self._is_closed(here)),)
        )
        return Perception(tuple(seen), (view,), doors)

    def _known(self, name: str) -> str:
        """Return the object's name if the robot has perceived it, else "an object"."""
        return name if name in self.perceived else "an object"

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        """Grasp the object nearest position (within the tolerance) at the current place."""
        failure = self._tick("pick")
        position = np.asarray(position, dtype=np.float64)
        self.picked_at.append((label, position.copy()))
        try:
            if self.hand is not None:
                self.trace.append(f"pick {label}")
                return Outcome.fail(FailureReason.HAND_FULL, f"holding {self.hand}")
            here = self._here()
            if here is None or not here.holds(position):
                self.trace.append(f"pick {label}")
                return Outcome.fail(
                    FailureReason.UNREACHABLE, "the position is not at the place the robot is at"
                )
            if self._is_closed(here):
                self.trace.append(f"pick {label}")
                return Outcome.fail(FailureReason.CLOSED, f"{here.name} is closed")
            near = sorted(
                (float(np.linalg.norm(q - position)), n)
                for n, q in self.positions.items()
                if n != self.hand and float(np.linalg.norm(q - position)) <= GRASP_TOLERANCE
            )
            if not near:
                self.trace.append(f"pick {label}")
                return Outcome.fail(FailureReason.NOT_FOUND, f"no {label} there")
            name = near[0][1]
            self.trace.append(f"pick {name}")
            pos = self.positions[name]
            if self.labels[name] != label:
                return Outcome.fail(FailureReason.GRASP_FAILED, f"something else than a {label}")
            if failure is not None and not failure.silent:
                return Outcome.fail(failure.reason, "scripted failure")
            other = self.blocked_by.get(name)
            if other is not None and np.linalg.norm(self.positions[other] - pos) < 0.15:
                known = other if other in self.perceived else None
                return Outcome.fail(
                    FailureReason.COLLISION,
                    f"the arm would collide with {self._known(other)}",
                    obstacle=known,
                )
            self.perceived.add(name)
            self.hand = name
            obs = Observation.isotropic(
                self.labels[name], pos, 0.01, "pickup", object=name, time=self.clock
            )
            return Outcome.ok(observations=(obs,), duration=2.0)
        finally:
            self._after_action()

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down at position (snapped onto the place's floor)."""
        failure = self._tick("place")
        self.trace.append("place")
        try:
            if self.hand is None:
                return Outcome.fail(FailureReason.HAND_EMPTY, "holding nothing")
            target = self.where(np.asarray(position))
            here = self._here()
            if target is None:
                return Outcome.fail(FailureReason.NOT_SUPPORTED, "nothing below")
            if here is None or here.name != target.name:
                return Outcome.fail(FailureReason.UNREACHABLE, "not at the place's stand")
            if self._is_closed(target):
                return Outcome.fail(FailureReason.CLOSED, f"{target.name} is closed")
            name = self.hand
            rest = np.array([position[0], position[1], target.lo[2] + 0.05])
            holding = sum(
                1 for n, q in self.positions.items() if n != self.hand and target.holds(q)
            )
            if target.name in self.full or holding >= self.capacity.get(target.name, 99):
                return Outcome.fail(FailureReason.OCCUPIED, f"{target.name} has no room left")
            touching = sorted(
                n
                for n, q in self.positions.items()
                if n != self.hand and float(np.linalg.norm(rest - q)) <= TOUCHING
            )
            if touching:
                return Outcome.fail(
                    FailureReason.OCCUPIED, f"{self._known(touching[0])} is in the way"
                )
            if failure is not None and not failure.silent:
                if failure.reason is FailureReason.SLIPPED:
                    # It drops onto failure.position, else the place in front of the robot.
                    where = target.centre if failure.position is None else failure.position
                    self.positions[name] = np.asarray(where, dtype=np.float64).copy()
                    self.hand = None
                return Outcome.fail(failure.reason, "scripted failure")
            if failure is not None and failure.silent and failure.position is not None:
                rest = np.asarray(failure.position, dtype=np.float64)
            self.positions[name] = rest
            self.hand = None
            obs = Observation.isotropic(
                self.labels[name], rest, 0.01, "putdown", object=name, time=self.clock
            )
            return Outcome.ok(observations=(obs,), position=rest, duration=2.0)
        finally:
            self._after_action()

    def _articulate(self, articulation: str, value: bool) -> Outcome:
        action = "open" if value else "close"
        failure = self._tick(action)
        self.trace.append(f"{action} {articulation}")
        try:
            owner = next((p for p in self.places if p.door == articulation), None)
            if owner is None:
                return Outcome.fail(FailureReason.UNKNOWN, f"no articulation {articulation!r}")
            if self.stand != owner.stand:
                return Outcome.fail(FailureReason.NOT_AT_STAND, f"stand at {owner.stand}")
            if self.hand is not None:
                return Outcome.fail(FailureReason.HAND_FULL, "the hand must be free")
            if failure is not None:
                return Outcome.fail(failure.reason, "scripted failure")
            self.doors_open[articulation] = value
            return Outcome.ok(duration=3.0)
        finally:
            self._after_action()

    def open(self, articulation: str) -> Outcome:
        """Open a door."""
        return self._articulate(articulation, True)

    def close(self, articulation: str) -> Outcome:
        """Close a door."""
        return self._articulate(articulation, False)

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether position is over a place (snapped to its floor): the boxes only.

        Every place has a stand that reaches it; objects, fullness and doors are not on
        the map.
        """
        del label
        p = np.asarray(position, dtype=np.float64)
        target = next(
            (q for q in self.places if np.all(p[:2] >= q.lo[:2]) and np.all(p[:2] <= q.hi[:2])),
            None,
        )
        if target is None:
            return PlacementCheck(
                False, True, True, None, FailureReason.NOT_SUPPORTED, "no support"
            )
        rest = np.array([p[0], p[1], target.lo[2] + 0.05])
        return PlacementCheck(True, True, True, rest)

    def model_size(self, label: str) -> NDArray[np.float64]:
        """Return the full size (3,) of the class's shape model."""
        return np.array(self.sizes.get(label, DEFAULT_SIZE), dtype=np.float64)


# -- symbols over the boxes (the executive only needs name, function, mean, contains, sample) --


@dataclass(frozen=True, slots=True, eq=False)
class BoxSymbol:
    """A location symbol whose region is a place's box (for tests without grounding)."""

    name: str
    function: str
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    probability: float = 1.0

    @property
    def mean(self) -> NDArray[np.float64]:
        """Return the centre of the box."""
        return np.asarray((self.lo + self.hi) / 2)

    def contains(self, position: NDArray[np.float64], quantile: float = 0.99) -> bool:
        """Return True when position is in the box (2 cm slack)."""
        del quantile
        p = np.asarray(position)
        return bool(np.all(p >= self.lo - 0.02) and np.all(p <= self.hi + 0.02))

    def sample(self, rng: np.random.Generator, n: int = 1) -> NDArray[np.float64]:
        """Return n positions uniform in the box."""
        return np.asarray(rng.uniform(self.lo, self.hi, size=(n, 3)))


@dataclass(frozen=True, slots=True)
class BoxSymbols:
    """A symbol table of box symbols."""

    symbols: tuple[BoxSymbol, ...]

    def names(self) -> tuple[str, ...]:
        """Return the names."""
        return tuple(s.name for s in self.symbols)

    def get(self, name: str) -> BoxSymbol:
        """Return the symbol of that name."""
        for s in self.symbols:
            if s.name == name:
                return s
        raise KeyError(name)

    def function(self, name: str) -> str:
        """Return "in" or "on"."""
        return self.get(name).function

    def containing(self, position: NDArray[np.float64]) -> list[str]:
        """Return the names of the symbols containing position."""
        return [s.name for s in self.symbols if s.contains(position)]

    def locate(self, position: NDArray[np.float64]) -> str:
        """Return the symbol containing position, or "unknown"."""
        found = self.containing(position)
        return found[0] if found else "unknown"


def box_symbols(places: Iterable[Place], rename: Mapping[str, str] | None = None) -> BoxSymbols:
    """Return box symbols for the places (containers: the places with doors)."""
    rename = rename or {}
    return BoxSymbols(
        tuple(
            BoxSymbol(rename.get(p.name, p.name), "in" if p.door else "on", p.lo, p.hi)
            for p in places
        )
    )


def at(places: tuple[Place, ...], name: str, dx: float = 0.0) -> NDArray[np.float64]:
    """Return a resting position inside the named place (dx along x from its centre)."""
    p = next(q for q in places if q.name == name)
    return np.array([p.centre[0] + dx, p.centre[1], p.lo[2] + 0.05])


def world(objects: Mapping[str, str], **kwargs: Any) -> ScriptedWorld:
    """Return a scripted kitchen with objects {name: place}, spread 10 cm apart per place."""
    places = kitchen_places()
    counts: dict[str, int] = {}
    positions = {}
    for name, where in objects.items():
        k = counts.get(where, 0)
        counts[where] = k + 1
        positions[name] = at(places, where, dx=-0.2 + 0.1 * k)
    return ScriptedWorld(places, positions, **kwargs)
