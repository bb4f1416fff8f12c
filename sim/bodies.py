"""The bodies of a kitchen in its physics client: the room, furniture pieces, objects, robot.

:func:`load_furniture` writes the room and every piece of furniture as URDF files and loads
them; :class:`Bodies` holds what is loaded and creates, moves and looks up the objects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import WorldError
from groundsym.world import StandPose
from sim.bullet import p
from sim.furniture import Layout, layout, room_parts, urdf
from sim.objects import ObjectClass
from sim.orientation import yaw_quaternion as yaw_quat
from sim.robot import Robot
from sim.scene import Furniture, Scene

#: An object's pose: centre (3,) and quaternion (x, y, z, w).
Pose = tuple[Sequence[float] | NDArray[np.float64], Sequence[float]]


@dataclass(frozen=True, slots=True, eq=False)
class Piece:
    """A piece of furniture in the client: its description, geometry, body and stand."""

    furniture: Furniture
    layout: Layout
    body: int
    stand: StandPose
    front: float  # distance (m) from the stand's centre to the front face, along the heading

    def to_world(self, local: ArrayLike) -> NDArray[np.float64]:
        """Return the world point of a point (3,) in the piece's local frame."""
        q = np.asarray(local, dtype=np.float64)
        yaw = math.radians(self.furniture.yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        x, y = self.furniture.position
        return np.array([x + c * q[0] - s * q[1], y + s * q[0] + c * q[1], q[2]])


@dataclass(slots=True, eq=False)
class Thing:
    """An object in the client: instance name, class and body id."""

    name: str
    cls: ObjectClass
    body: int


def load_body(
    client: int, assets: Path, name: str, text: str, position: Sequence[float], yaw: float
) -> int:
    """Write URDF text into the assets directory, load it fixed at position (m) and yaw (deg)."""
    path = assets / f"{name}.urdf"
    path.write_text(text, encoding="utf-8")
    body = p.loadURDF(
        str(path),
        [position[0], position[1], 0.0],
        yaw_quat(math.radians(yaw)),
        useFixedBase=True,
        physicsClientId=client,
    )
    if body < 0:  # pragma: no cover - a URDF we wrote ourselves
        raise WorldError(f"cannot load the generated body {name!r}")
    return int(body)


def hold_joint(client: int, body: int, value: float) -> None:
    """Set the joint of a door or drawer body to value and hold it there with its motor."""
    p.resetJointState(body, 0, value, physicsClientId=client)
    p.setJointMotorControl2(
        body,
        0,
        p.POSITION_CONTROL,
        targetPosition=value,
        force=2000.0,
        physicsClientId=client,
    )


def load_furniture(client: int, scene: Scene, assets: Path) -> tuple[int, dict[str, Piece]]:
    """Load the scene's room and furniture (doors and drawers shut); return the room and pieces."""
    room = load_body(client, assets, "room", urdf("room", room_parts(scene)), (0.0, 0.0), 0.0)
    pieces: dict[str, Piece] = {}
    for f in scene.furniture:
        geometry = layout(f)
        body = load_body(
            client, assets, f.name, urdf(f.name, geometry.parts, geometry.joint), f.position, f.yaw
        )
        yaw = math.radians(f.yaw)
        heading = (-math.sin(yaw), math.cos(yaw))  # the robot faces the front: local +y
        front_point = (0.0, geometry.front, 0.0)
        piece = Piece(f, geometry, body, StandPose(f.name, np.zeros(3), 0.0), 0.0)
        world_front = piece.to_world(front_point)
        centre = world_front[:2] - f.stand_distance * np.asarray(heading)
        stand = StandPose(f.name, np.array([centre[0], centre[1], 0.0]), yaw + math.pi / 2)
        pieces[f.name] = Piece(f, geometry, body, stand, f.stand_distance)
        if geometry.joint is not None:
            hold_joint(client, body, 0.0)
    return room, pieces


@dataclass(slots=True, eq=False)
class Bodies:
    """What is loaded in one client: room, furniture, robot and objects (in layout order)."""

    client: int
    room: int
    pieces: dict[str, Piece]
    robot: Robot
    things: dict[str, Thing] = field(default_factory=dict)
    articulated: dict[str, Piece] = field(init=False)  # by door or drawer name
    furniture_bodies: tuple[int, ...] = field(init=False)  # the room first
    _probes: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.articulated = {
            piece.layout.joint.name: piece
            for piece in self.pieces.values()
            if piece.layout.joint is not None
        }
        self.furniture_bodies = (self.room, *(pc.body for pc in self.pieces.values()))

    def make(self, name: str, cls: ObjectClass) -> Thing:
        """Create an object of class cls below the floor and return it."""
        c = self.client
        shapes = self.shapes(cls, visual=False)
        visual = self.shapes(cls, visual=True)
        body = p.createMultiBody(
            cls.mass,
            shapes,
            visual,
            basePosition=[0.0, 0.0, -5.0 - len(self.things)],
            physicsClientId=c,
        )
        p.changeDynamics(
            body,
            -1,
            lateralFriction=cls.friction,
            spinningFriction=0.003,
            rollingFriction=0.0005,
            restitution=0.0,
            linearDamping=0.1,
            angularDamping=0.1,
            physicsClientId=c,
        )
        thing = Thing(name, cls, int(body))
        self.things[name] = thing
        self.robot.names[thing.body] = name
        return thing

    def shapes(self, cls: ObjectClass, visual: bool) -> int:
        """Return a new collision (or visual) shape array of class cls: body and handle."""
        c = self.client
        create = p.createVisualShapeArray if visual else p.createCollisionShapeArray
        kinds = [p.GEOM_BOX if cls.shape == "box" else p.GEOM_CYLINDER]
        halves = [[s / 2 for s in cls.size]]
        radii = [cls.size[0] / 2]
        lengths = [cls.size[2]]
        frames = [[0.0, 0.0, 0.0]]
        if cls.handle is not None:
            centre, extents = cls.handle
            kinds.append(p.GEOM_BOX)
            halves.append([e / 2 for e in extents])
            radii.append(0.0)
            lengths.append(0.0)
            frames.append(list(centre))
        kwargs: dict[str, object] = {
            "shapeTypes": kinds,
            "halfExtents": halves,
            "radii": radii,
            "lengths": lengths,
            ("visualFramePositions" if visual else "collisionFramePositions"): frames,
            "physicsClientId": c,
        }
        if visual:
            kwargs["rgbaColors"] = [list(cls.colour)] * len(kinds)
        return int(create(**kwargs))

    def probe(self, cls: ObjectClass) -> int:
        """Return the collision shape (made once per class) that tests a candidate spot."""
        if cls.label not in self._probes:
            self._probes[cls.label] = self.shapes(cls, visual=False)
        return self._probes[cls.label]

    def thing_of(self, body: int) -> Thing:
        """Return the object whose body id is body (KeyError when there is none)."""
        for thing in self.things.values():
            if thing.body == body:
                return thing
        raise KeyError(body)

    def pose(self, thing: Thing) -> tuple[NDArray[np.float64], tuple[float, ...]]:
        """Return the centre (3,) and quaternion of an object."""
        pos, orn = p.getBasePositionAndOrientation(thing.body, physicsClientId=self.client)
        return np.asarray(pos, dtype=np.float64), tuple(orn)

    def teleport(self, thing: Thing, pose: Pose) -> None:
        """Put an object at pose at rest."""
        p.resetBasePositionAndOrientation(
            thing.body, list(pose[0]), list(pose[1]), physicsClientId=self.client
        )
        p.resetBaseVelocity(thing.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def obstacles(self, *exclude: int) -> list[int]:
        """Return the furniture and object bodies, less exclude."""
        skip = set(exclude)
        bodies = list(self.furniture_bodies) + [t.body for t in self.things.values()]
        return [b for b in bodies if b not in skip]
