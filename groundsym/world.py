"""The boundary between the executive and a world it acts in (simulator or robot).

The executive talks to a :class:`World`; the PyBullet kitchen (``sim``) implements it,
tests use small scripted worlds, and a real robot could implement it too. The world
never knows location symbols: it speaks of objects (instance names such as
``milk-1``), positions in the world frame (z up, metres), stand poses where the mobile
base can stop, and articulations (doors, drawers). The executive ties a door to a
symbol by geometry (the articulation nearest the symbol's region).

Every answer of a World is one a real robot could get:

* **Geometry is the map.** :meth:`World.stands`, :meth:`World.articulations` (name,
  kind, handle, stand: no state) and :meth:`World.check_on_map` (support and reach
  against the furniture alone, every door and drawer taken open, no objects) come
  from the static map of the furniture, as a real robot's map would.
* **State is sensed.** Where objects are and whether a door is open comes only from
  :meth:`World.perceive` (objects in view, articulations in view seen open or closed)
  and from the robot's own actions (a pick, put-down, open or close and its outcome).
  A door that closed out of view is not reported until it is seen or an action at
  its stand is refused.
* **Acting is local.** A pick names a class and the position the robot believes; the
  world grasps there (:data:`GRASP_TOLERANCE`). A put-down is checked physically
  where the robot stands. The robot's own ``pickup``/``putdown`` observations are
  noisy: their means are drawn from the covariance they state.
* **Messages tell only what was sensed.** A failure's message and
  :attr:`Outcome.obstacle` name no object the robot has not perceived.

:class:`WorldOnly` wraps any world so that exactly the protocol is reachable (no
``truth``, no bodies): the composition root hands it to the executive.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from groundsym.gaussian import frozen_array
from groundsym.observation import Observation


class FailureReason(enum.Enum):
    """Why an action failed."""

    UNREACHABLE = "unreachable"  # IK error above tolerance, or not at a stand that reaches it
    COLLISION = "collision"  # the arm would sweep through furniture or another object
    NOT_SUPPORTED = "not-supported"  # nothing below the pose to rest on
    OCCUPIED = "occupied"  # another object is in the way at the target pose
    CLOSED = "closed"  # the target is behind a closed door or in a closed drawer
    NOT_FOUND = "not-found"  # the object is not where it was expected / not known
    HAND_FULL = "hand-full"  # pick while already holding something
    HAND_EMPTY = "hand-empty"  # place while holding nothing
    GRASP_FAILED = "grasp-failed"  # the gripper closed on nothing
    SLIPPED = "slipped"  # the object fell out of the hand during transport
    NOT_AT_STAND = "not-at-stand"  # the robot must stand at the articulation first
    UNKNOWN = "unknown"  # anything else; the message says what


@dataclass(frozen=True, slots=True, eq=False)
class StandPose:
    """A pose where the mobile base can stop: name, base position (3,) and yaw (rad)."""

    name: str
    position: NDArray[np.float64]
    yaw: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))


#: A pick grasps an object of the class asked for whose centre lies within this
#: distance (m, 3-D) of the position given: what the open gripper and a compliant
#: approach forgive. Farther, or another class, and the pick fails.
GRASP_TOLERANCE = 0.06


@dataclass(frozen=True, slots=True, eq=False)
class Articulation:
    """A door or drawer of the map: name, kind ("door" or "drawer"), handle (3,), stand.

    ``position`` is the handle with the door or drawer closed (map geometry); whether it
    is open is not part of the map (see :attr:`Perception.articulations`).
    """

    name: str
    kind: str
    position: NDArray[np.float64]
    stand: str  # the stand pose the robot must be at to operate it

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))
        if self.kind not in ("door", "drawer"):
            raise ValueError(f"articulation kind must be 'door' or 'drawer', got {self.kind!r}")


@dataclass(frozen=True, slots=True, eq=False)
class Outcome:
    """The result of an action: success or a failure reason, a message, what was observed.

    ``observations`` holds the robot's own ``pickup``/``putdown`` observations of
    the action (and anything seen on the way); ``position`` is where a placed object
    came to rest (3,) or None; ``duration`` is the simulated or real time taken (s);
    ``obstacle`` names the object an arm motion would have collided with (None when
    it was furniture, or not known).
    """

    success: bool
    message: str = ""
    reason: FailureReason | None = None
    observations: tuple[Observation, ...] = ()
    position: NDArray[np.float64] | None = None
    duration: float = 0.0
    obstacle: str | None = None

    def __post_init__(self) -> None:
        if self.success == (self.reason is not None):
            raise ValueError("an outcome has a failure reason exactly when it failed")
        if self.position is not None:
            object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))

    @classmethod
    def ok(cls, message: str = "", **kwargs: object) -> Outcome:
        """Return a successful outcome."""
        return cls(True, message, None, **kwargs)  # type: ignore[arg-type]

    @classmethod
    def fail(cls, reason: FailureReason, message: str, **kwargs: object) -> Outcome:
        """Return a failed outcome with its reason."""
        return cls(False, message, reason, **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True, eq=False)
class PlacementCheck:
    """Whether the held (or a given) class can be put at a position, and why not.

    ``position`` is the candidate moved onto the support surface found below it (the
    centre of the object at rest), or None when there is no support. ``support`` names
    the piece of furniture it rests on ("" when there is none, or the world does not say).
    """

    supported: bool
    free: bool
    reachable: bool
    position: NDArray[np.float64] | None = None
    reason: FailureReason | None = None
    message: str = ""
    support: str = ""

    def __post_init__(self) -> None:
        if self.position is not None:
            object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))

    @property
    def ok(self) -> bool:
        """Return True when the position is supported, free and reachable."""
        return self.supported and self.free and self.reachable


@dataclass(frozen=True, slots=True, eq=False)
class View:
    """What a camera saw: enough to tell whether a point was really in view.

    ``view`` and ``projection`` are 4×4 OpenGL-style matrices (world → camera → clip),
    ``depth`` the (h, w) metric depth image (m along the optical axis). A point is in
    view when it projects inside the image and is not behind what the depth image shows
    (with a tolerance), so a closed door proves nothing about what is behind it.
    """

    view: NDArray[np.float64]
    projection: NDArray[np.float64]
    depth: NDArray[np.float64]
    tolerance: float = 0.03

    def __post_init__(self) -> None:
        object.__setattr__(self, "view", frozen_array(self.view, (4, 4), "view"))
        object.__setattr__(self, "projection", frozen_array(self.projection, (4, 4), "projection"))
        object.__setattr__(self, "depth", frozen_array(self.depth, (None, None), "depth"))

    def covers(self, point: NDArray[np.float64] | list[float] | tuple[float, ...]) -> bool:
        """Return True when point (3,) was inside the image and not occluded."""
        p = np.append(np.asarray(point, dtype=np.float64), 1.0)
        cam = self.view @ p
        distance = -cam[2]  # OpenGL cameras look down −z
        if distance <= 0:
            return False
        clip = self.projection @ cam
        if clip[3] <= 0:
            return False
        ndc = clip[:3] / clip[3]
        if abs(ndc[0]) > 1 or abs(ndc[1]) > 1:
            return False
        h, w = self.depth.shape
        col = min(int((ndc[0] + 1) / 2 * w), w - 1)
        row = min(int((1 - ndc[1]) / 2 * h), h - 1)
        return bool(distance <= self.depth[row, col] + self.tolerance)


@dataclass(frozen=True, slots=True)
class ArticulationSeen:
    """A door or drawer that was in view, and whether it was seen open."""

    name: str
    is_open: bool


@dataclass(frozen=True, slots=True, eq=False)
class Perception:
    """The result of looking: observations (labelled ``seen``), the views, the doors in view.

    ``articulations`` holds the doors and drawers that were in view, each seen open or
    closed; one out of view is absent (its state was not sensed).
    """

    observations: tuple[Observation, ...]
    views: tuple[View, ...] = field(default=())
    articulations: tuple[ArticulationSeen, ...] = field(default=())

    def covers(self, point: NDArray[np.float64] | list[float] | tuple[float, ...]) -> bool:
        """Return True when any view had point in sight."""
        return any(view.covers(point) for view in self.views)

    def seen_open(self, articulation: str) -> bool | None:
        """Return whether the articulation was seen open, or None when it was not in view."""
        return next((a.is_open for a in self.articulations if a.name == articulation), None)


@runtime_checkable
class World(Protocol):
    """A world the executive can perceive and act in.

    All positions are in the world frame (z up, metres). Actions return an
    :class:`Outcome` and never raise for an ordinary failure (unreachable, slipped, ...);
    they raise :class:`groundsym.errors.WorldError` only when the world itself is broken.
    """

    def stands(self) -> tuple[StandPose, ...]:
        """Return the stand poses the base can move to."""
        ...

    def articulations(self) -> tuple[Articulation, ...]:
        """Return the doors and drawers of the map (geometry only, no open/closed state)."""
        ...

    def current_stand(self) -> str | None:
        """Return the name of the stand pose the base is at, or None."""
        ...

    def holding(self) -> str | None:
        """Return the instance name of the object in the hand, or None."""
        ...

    def time(self) -> float:
        """Return the world's clock (s)."""
        ...

    def move_to(self, stand: str) -> Outcome:
        """Move the base to a stand pose."""
        ...

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        """Look (at target, or straight ahead from the current stand) and report what is seen.

        The objects and the doors and drawers in view, nothing else.
        """
        ...

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        """Grasp an object of class label at position (3,), from the current stand.

        It succeeds when an object of that class lies within :data:`GRASP_TOLERANCE` of
        position; the outcome's ``pickup`` observation names the object grasped (as
        perception identifies it). Nothing there: ``NOT_FOUND``; something else there,
        or the grasp slid off: ``GRASP_FAILED``.
        """
        ...

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down with its centre at position (3,); report where it rests."""
        ...

    def open(self, articulation: str) -> Outcome:
        """Open a door or drawer (the robot must be at its stand)."""
        ...

    def close(self, articulation: str) -> Outcome:
        """Close a door or drawer (the robot must be at its stand)."""
        ...

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether the map lets an object of class label rest at position.

        Against the furniture alone (every door and drawer taken open; no objects): the
        support below (``position`` of the result is the centre at rest, ``support`` the
        piece of furniture it rests on), the furniture's
        clearance, the arm's reach from the place's stand or the nearest other one. Room
        among objects is the robot's to judge from what it believes.
        """
        ...

    def model_size(self, label: str) -> NDArray[np.float64]:
        """Return the full size (3,) in m of the class's shape model (what perception matches)."""
        ...


#: The methods of the World protocol, in the order they are documented.
WORLD_METHODS = (
    "stands",
    "articulations",
    "current_stand",
    "holding",
    "time",
    "move_to",
    "perceive",
    "pick",
    "place",
    "open",
    "close",
    "check_on_map",
    "model_size",
)


class WorldOnly:
    """A world seen through the protocol alone: nothing but :data:`WORLD_METHODS` is reachable.

    The composition root (the command line, a benchmark) holds the simulator and hands
    the executive ``WorldOnly(kitchen)``: no ``truth``, no bodies, no private poses.
    """

    __slots__ = ("__world",)

    def __init__(self, world: World) -> None:
        missing = [m for m in WORLD_METHODS if not callable(getattr(world, m, None))]
        if missing:
            raise TypeError(f"not a World: it lacks {', '.join(missing)}")
        self.__world = world

    def __repr__(self) -> str:
        return f"WorldOnly({type(self.__world).__name__})"

    def stands(self) -> tuple[StandPose, ...]:
        """Return the stand poses the base can move to."""
        return self.__world.stands()

    def articulations(self) -> tuple[Articulation, ...]:
        """Return the doors and drawers of the map."""
        return self.__world.articulations()

    def current_stand(self) -> str | None:
        """Return the name of the stand pose the base is at, or None."""
        return self.__world.current_stand()

    def holding(self) -> str | None:
        """Return the instance name of the object in the hand, or None."""
        return self.__world.holding()

    def time(self) -> float:
        """Return the world's clock (s)."""
        return self.__world.time()

    def move_to(self, stand: str) -> Outcome:
        """Move the base to a stand pose."""
        return self.__world.move_to(stand)

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        """Look and report what is seen."""
        return self.__world.perceive(target)

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        """Grasp an object of class label at position."""
        return self.__world.pick(label, position)

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down at position."""
        return self.__world.place(position)

    def open(self, articulation: str) -> Outcome:
        """Open a door or drawer."""
        return self.__world.open(articulation)

    def close(self, articulation: str) -> Outcome:
        """Close a door or drawer."""
        return self.__world.close(articulation)

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether the map lets an object of class label rest at position."""
        return self.__world.check_on_map(label, position)

    def model_size(self, label: str) -> NDArray[np.float64]:
        """Return the full size (3,) of the class's shape model."""
        return self.__world.model_size(label)
