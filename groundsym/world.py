"""The boundary between the executive and a world it acts in (simulator or robot).

The executive talks to a :class:`World`; the PyBullet kitchen (``sim``) implements it,
tests use small scripted worlds, and a real robot could implement it too. The world
never knows location symbols: it speaks of objects (instance names such as
``milk-1``), positions in the world frame (z up, metres), stand poses where the mobile
base can stop, and articulations (doors, drawers). The executive ties a door to a
symbol by geometry (the articulation nearest the symbol's region).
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


@dataclass(frozen=True, slots=True, eq=False)
class Articulation:
    """A door or drawer: name, kind ("door" or "drawer"), handle position (3,), open or not."""

    name: str
    kind: str
    position: NDArray[np.float64]
    is_open: bool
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
    centre of the object at rest), or None when there is no support.
    """

    supported: bool
    free: bool
    reachable: bool
    position: NDArray[np.float64] | None = None
    reason: FailureReason | None = None
    message: str = ""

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


@dataclass(frozen=True, slots=True, eq=False)
class Perception:
    """The result of looking: observations (labelled ``seen``) and the views they came from."""

    observations: tuple[Observation, ...]
    views: tuple[View, ...] = field(default=())

    def covers(self, point: NDArray[np.float64] | list[float] | tuple[float, ...]) -> bool:
        """Return True when any view had point in sight."""
        return any(view.covers(point) for view in self.views)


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
        """Return the doors and drawers with their current state."""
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
        """Look (at target, or straight ahead from the current stand) and report what is seen."""
        ...

    def pick(self, name: str) -> Outcome:
        """Pick up the named object from where it is, from the current stand."""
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

    def check_placement(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether an object of class label can rest at position from some stand."""
        ...
