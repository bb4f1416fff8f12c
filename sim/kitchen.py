"""The PyBullet kitchen: a :class:`groundsym.world.World` with furniture, objects and a Panda.

``Kitchen(scene=None, seed=0, gui=False, faults=None)`` loads a scene (the default kitchen,
a :class:`sim.scene.Scene` or a TOML path), lays its objects out at random free spots the
robot can reach (seeded), closes the doors and lets everything settle. Physics runs at
240 Hz. The clock (:meth:`Kitchen.time`) counts simulated seconds: physics steps / 240
plus base travel at 0.5 m/s (the base itself moves kinematically between stand poses).

Actions follow :mod:`groundsym.world`: each returns an :class:`Outcome` and never raises
for an ordinary failure. Picks and put-downs happen from the current stand; a put-down
lowers the object onto the support found below the requested centre, releases it, lets
it settle for :attr:`KitchenSettings.settle_steps` and reports where it came to rest.
Doors and the drawer are operated only from their own stand. Each pick and put-down
returns the robot's own ``pickup``/``putdown`` observation (label, centre, a small
isotropic covariance from the arm's kinematics). :meth:`Kitchen.perceive` renders the
head camera (:mod:`sim.perception`) and reports what is visible.

:meth:`Kitchen.check_placement` snaps a candidate onto the support below it and answers
whether it is supported (a level surface of furniture under the whole footprint, not the
floor), free (1 cm from other objects, clear of the furniture, and not keeping the hand
from a neighbour it could pick), reachable (a collision-free reach from the stand of the
place it is in, else the nearest other stand; the message names the stand) and not
behind a closed door (``CLOSED``).

When a put-down changes a carried object between a top and a side grasp, the hand is
assumed to re-grip it on the way (the regrasp itself is not simulated). The ground truth
(:attr:`Kitchen.truth`) is for tests and evaluators only; ``close()`` without a name (or
leaving the ``with`` block) disconnects the kitchen.
"""

from __future__ import annotations

import math
import tempfile
import time as wallclock
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import WorldError
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.world import (
    Articulation,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
)
from sim import perception as vision
from sim.bullet import PHYSICS_HZ, connect, disconnect, p
from sim.faults import FaultSettings
from sim.objects import OBJECT_CLASSES, ObjectClass, object_class
from sim.robot import (
    BASE_SIZE,
    HOME,
    MOUNT,
    Reach,
    Robot,
    RobotSettings,
    Waypoint,
    hand_orientation,
    heading_vectors,
)
from sim.robot import yaw_quaternion as yaw_quat
from sim.scene import Furniture, Layout, Scene, layout, load_scene, room_parts, urdf
from sim.truth import GroundTruth, ObjectTruth

#: Speed (m/s) at which base travel is counted on the clock.
BASE_SPEED = 0.5


@dataclass(frozen=True, slots=True)
class KitchenSettings:
    """Tunables of the kitchen: settling, layout attempts, observation noise (steps, m)."""

    settle_steps: int = 60  # after a put-down (0.25 s)
    initial_settle_steps: int = 240  # after the layout (1 s)
    articulation_waypoints: int = 5  # positions a door or drawer passes when moved
    layout_attempts: int = 200
    action_sigma: float = 0.005  # σ (m) of the robot's own pickup/putdown observations
    robot: RobotSettings = field(default_factory=RobotSettings)

    def __post_init__(self) -> None:
        if min(self.settle_steps, self.initial_settle_steps, self.layout_attempts) < 1:
            raise ValueError("settle steps and layout attempts must be at least 1")
        if self.action_sigma <= 0:
            raise ValueError(f"action_sigma must be positive (m), got {self.action_sigma}")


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


@dataclass(frozen=True, slots=True, eq=False)
class _Assessment:
    check: PlacementCheck
    reach: Reach | None = None
    stand: str | None = None
    pose: tuple[tuple[float, ...], tuple[float, ...]] | None = None  # object centre, quat


class Kitchen:
    """The simulated kitchen (implements :class:`groundsym.world.World`); use it in ``with``."""

    def __init__(
        self,
        scene: Scene | str | Path | None = None,
        seed: int = 0,
        gui: bool = False,
        faults: FaultSettings | None = None,
        settings: KitchenSettings | None = None,
    ) -> None:
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.seed = int(seed)
        self.faults = faults or FaultSettings()
        self.settings = settings or KitchenSettings()
        self.gui = gui
        self._layout_rng = np.random.default_rng([self.seed, 1])
        self._fault_rng = np.random.default_rng([self.seed, 2])
        self._vision_rng = np.random.default_rng([self.seed, 3])
        self._steps = 0
        self._travel = 0.0
        self._boxes: dict[str, Box] | None = None
        # The last spot check_placement cleared (label, position, physics step): a
        # put-down there right after need not ask again whether it blocks a neighbour.
        self._cleared: tuple[str, tuple[float, ...], int] | None = None
        self._slip_pending = False
        self._picked_from: tuple[NDArray[np.float64], tuple[float, ...]] | None = None
        self._closed = False
        self.fault_log: list[str] = []
        self.client = connect(gui)
        self._assets = tempfile.TemporaryDirectory(prefix="groundsym-kitchen-")
        try:
            self._build()
        except BaseException:
            self.shutdown()
            raise

    # ------------------------------------------------------------------ life cycle
    def __enter__(self) -> Kitchen:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.shutdown()

    def _build(self) -> None:
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(1.0 / PHYSICS_HZ, physicsClientId=c)
        p.setPhysicsEngineParameter(
            deterministicOverlappingPairs=1, numSolverIterations=10, physicsClientId=c
        )
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, physicsClientId=c)
        self.room = self._load("room", urdf("room", room_parts(self.scene)), (0.0, 0.0), 0.0)
        self.pieces: dict[str, Piece] = {}
        for f in self.scene.furniture:
            geometry = layout(f)
            body = self._load(
                f.name, urdf(f.name, geometry.parts, geometry.joint), f.position, f.yaw
            )
            yaw = math.radians(f.yaw)
            heading = (-math.sin(yaw), math.cos(yaw))  # the robot faces the front: local +y
            front_point = (0.0, geometry.front, 0.0)
            piece = Piece(f, geometry, body, StandPose(f.name, np.zeros(3), 0.0), 0.0)
            world_front = piece.to_world(front_point)
            centre = world_front[:2] - f.stand_distance * np.asarray(heading)
            stand = StandPose(f.name, np.array([centre[0], centre[1], 0.0]), yaw + math.pi / 2)
            self.pieces[f.name] = Piece(f, geometry, body, stand, f.stand_distance)
            if geometry.joint is not None:
                self._hold_joint(body, 0.0)
        self._articulated = {
            piece.layout.joint.name: piece
            for piece in self.pieces.values()
            if piece.layout.joint is not None
        }
        self.furniture_bodies = (self.room, *(pc.body for pc in self.pieces.values()))
        self.robot = Robot(c, self.settings.robot)
        self.robot.names.update({pc.body: pc.furniture.name for pc in self.pieces.values()})
        self.robot.names[self.room] = "the wall"
        self._stand = self.scene.start
        self.robot.place_base(self.pieces[self._stand].stand)
        self.things: dict[str, Thing] = {}
        self._probes: dict[str, int] = {}
        self._lay_out()
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, physicsClientId=c)

    def _load(self, name: str, text: str, position: Sequence[float], yaw: float) -> int:
        path = Path(self._assets.name) / f"{name}.urdf"
        path.write_text(text, encoding="utf-8")
        body = p.loadURDF(
            str(path),
            [position[0], position[1], 0.0],
            yaw_quat(math.radians(yaw)),
            useFixedBase=True,
            physicsClientId=self.client,
        )
        if body < 0:  # pragma: no cover - a URDF we wrote ourselves
            raise WorldError(f"cannot load the generated body {name!r}")
        return int(body)

    def _hold_joint(self, body: int, value: float) -> None:
        self._boxes = None  # a drawer's volume moves with it
        p.resetJointState(body, 0, value, physicsClientId=self.client)
        p.setJointMotorControl2(
            body,
            0,
            p.POSITION_CONTROL,
            targetPosition=value,
            force=2000.0,
            physicsClientId=self.client,
        )

    def _make(self, name: str, cls: ObjectClass) -> Thing:
        c = self.client
        shapes = self._shapes(cls, visual=False)
        visual = self._shapes(cls, visual=True)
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

    def _shapes(self, cls: ObjectClass, visual: bool) -> int:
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

    def _probe(self, cls: ObjectClass) -> int:
        if cls.label not in self._probes:
            self._probes[cls.label] = self._shapes(cls, visual=False)
        return self._probes[cls.label]

    def _lay_out(self) -> None:
        for name in self._articulated:
            self._set_articulation(name, 1.0)
        by_place: dict[str, list[Thing]] = {}
        for placement in self.scene.objects:
            thing = self._make(placement.name, object_class(placement.cls))
            if placement.position is not None:
                check = self._assess(thing.cls.label, np.asarray(placement.position), None, None)
                if not check.check.ok or check.pose is None:
                    raise WorldError(
                        f"object {thing.name!r} cannot start at {list(placement.position)}: "
                        f"{check.check.message}; move it in {self.scene.path or 'the scene'}"
                    )
                self._teleport(thing, check.pose)
            else:
                assert placement.place is not None
                by_place.setdefault(placement.place, []).append(thing)
        for place, things in by_place.items():
            self._fill(place, things)
        self._pre_episode_faults()
        self._unblock()
        for name in self._articulated:
            self._set_articulation(name, 0.0)
        self._step(self.settings.initial_settle_steps)
        self._steps = 0  # the episode's clock starts once the kitchen has settled

    def _fill(self, place: str, things: list[Thing], rounds: int = 20) -> None:
        """Lay things out in place; when the last ones find no room, start the place again."""
        for _ in range(rounds):
            for thing in things:
                self._teleport(thing, ((0.0, 0.0, -5.0 - thing.body), (0, 0, 0, 1)))
            if all(
                self._put_somewhere(thing, place, self._layout_rng, False, 80) for thing in things
            ):
                return
        raise WorldError(
            f"no room in {place} that the robot reaches for {', '.join(t.name for t in things)} "
            f"after {rounds} tries; give some of them another place in "
            f"{self.scene.path or 'the scene'}"
        )

    def _unblock(self, rounds: int = 4) -> None:
        """Move objects that later ones made unreachable to new spots in their place.

        Only an object with another one placed later within 0.35 m can have been blocked.
        """
        for _ in range(rounds):
            order = list(self.things.values())
            positions = {t.name: self._pose(t)[0] for t in order}
            blocked = []
            for thing in order:
                later = order[order.index(thing) + 1 :]
                if not any(
                    np.linalg.norm(positions[o.name] - positions[thing.name]) < 0.35 for o in later
                ):
                    continue
                centre, quat = self._pose(thing)
                place = self._place_at(centre)
                if place is None:
                    continue
                stand = self._piece_of_place(place).furniture.name
                reach, _ = self._reach(thing.cls, centre, quat, stand, thing.body)
                if not reach.ok:
                    blocked.append((thing, place))
            if not blocked:
                return
            for thing, place in blocked:
                # Placed again, it is last: nothing placed earlier can block it now.
                del self.things[thing.name]
                self.things[thing.name] = thing
                # This time it may not keep the hand from any other (no ping-pong).
                self._put_somewhere(thing, place, self._layout_rng, strict=True, guard=True)
        raise WorldError(
            "cannot lay the objects out so that the robot reaches every one; "
            f"give some of them other places in {self.scene.path or 'the scene'}"
        )

    # ------------------------------------------------------------------ World protocol
    def stands(self) -> tuple[StandPose, ...]:
        """Return the stand pose in front of each piece of furniture."""
        return tuple(piece.stand for piece in self.pieces.values())

    def articulations(self) -> tuple[Articulation, ...]:
        """Return the doors and drawers with their handle positions and whether they are open."""
        out = []
        for name, piece in self._articulated.items():
            joint = piece.layout.joint
            assert joint is not None
            out.append(
                Articulation(
                    name,
                    "door" if joint.kind == "revolute" else "drawer",
                    self._handle(name),
                    self._is_open(name),
                    piece.furniture.name,
                )
            )
        return tuple(out)

    def current_stand(self) -> str | None:
        """Return the name of the stand the base is at."""
        return self._stand

    def holding(self) -> str | None:
        """Return the instance name of the held object, or None."""
        held = self.robot.held
        return None if held is None else self._thing_of(held).name

    def time(self) -> float:
        """Return simulated seconds: physics steps at 240 Hz plus base travel at 0.5 m/s."""
        return self._steps / PHYSICS_HZ + self._travel

    def move_to(self, stand: str) -> Outcome:
        """Move the base to a stand; fails with SLIPPED (base unmoved) when the load drops."""
        start = self.time()
        if stand not in self.pieces:
            return self._done(
                Outcome.fail(
                    FailureReason.NOT_FOUND,
                    f"unknown stand {stand!r} (known: {', '.join(self.pieces)})",
                ),
                start,
            )
        if self._slip_pending:
            return self._done(self._drop(), start)
        if stand == self._stand:
            return self._done(Outcome.ok(f"already at {stand}"), start)
        old = self.pieces[self._stand].stand if self._stand is not None else None
        target = self.pieces[stand].stand
        self.robot.set_arm(HOME)
        self.robot.place_base(target)
        if self.robot.held is not None and self.robot.grasp is not None:
            self.robot.carry(self.robot.held, self.robot.grasp)
        blocked = self._base_blocked()
        if blocked:
            if old is not None:
                self.robot.place_base(old)
                if self.robot.held is not None and self.robot.grasp is not None:
                    self.robot.carry(self.robot.held, self.robot.grasp)
            return self._done(
                Outcome.fail(FailureReason.COLLISION, f"cannot stand at {stand}: {blocked}"),
                start,
            )
        distance = (
            0.0 if old is None else float(np.linalg.norm(target.position[:2] - old.position[:2]))
        )
        self._travel += distance / BASE_SPEED
        self._stand = stand
        return self._done(Outcome.ok(f"moved to {stand} ({distance:.2f} m)"), start)

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        """Render the head camera (at target, or at the furniture in front) and detect objects."""
        stand = self.robot.stand
        assert stand is not None
        targets = self._targets()
        looks: list[NDArray[np.float64]]
        if target is not None:
            looks = [np.asarray(target, dtype=np.float64)]
        else:
            looks = self._look_points()
        cameras = [vision.camera_pose_for(stand.position, stand.yaw, look) for look in looks]
        return vision.perceive(self.client, cameras, targets, self._vision_rng, time=self.time())

    def pick(self, name: str) -> Outcome:
        """Pick the named object from where it is, from the current stand."""
        start = self.time()
        outcome = self._pick(name)
        return self._done(outcome, start, fault_step=True)

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down with its centre at position (3,) from the current stand."""
        start = self.time()
        outcome = self._place(np.asarray(position, dtype=np.float64))
        return self._done(outcome, start, fault_step=True)

    def open(self, articulation: str) -> Outcome:
        """Open a door or the drawer (the robot must be at its stand, hand empty)."""
        start = self.time()
        return self._done(self._operate(articulation, 1.0), start, fault_step=True)

    def close(self, articulation: str | None = None) -> Outcome:
        """Close a door or the drawer; with no name, disconnect the kitchen (see close_kitchen)."""
        if articulation is None:
            self.shutdown()
            return Outcome.ok("kitchen closed")
        start = self.time()
        return self._done(self._operate(articulation, 0.0), start, fault_step=True)

    def shutdown(self) -> None:
        """Disconnect from the physics client and remove the generated assets."""
        if not self._closed:
            self._closed = True
            disconnect(self.client)
            self._assets.cleanup()

    def check_placement(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether an object of class label can rest at position, reached from some stand.

        The candidate is snapped onto the support found below it (its centre at rest
        goes to ``position`` of the result). Reachability is tried from the stand of
        the place the point is in, then from the nearest other stand; the message names
        the stand that reaches it.
        """
        cls = object_class(label)
        check = self._assess(cls.label, np.asarray(position, dtype=np.float64), None, None).check
        if check.ok and check.position is not None:
            self._cleared = (cls.label, tuple(np.round(check.position, 6).tolist()), self._steps)
        return check

    # ------------------------------------------------------------------ ground truth
    @property
    def truth(self) -> GroundTruth:
        """Return a snapshot of the true state (for tests and evaluators only)."""
        objects = {}
        for thing in self.things.values():
            pos, orn = p.getBasePositionAndOrientation(thing.body, physicsClientId=self.client)
            objects[thing.name] = ObjectTruth(thing.name, thing.cls.label, pos, orn)
        return GroundTruth(
            objects,
            self._place_boxes(),
            {name: self._is_open(name) for name in self._articulated},
            self.holding(),
            self.time(),
        )

    def render(self, path: str | Path, width: int = 1024, height: int = 640) -> Path:
        """Draw the kitchen from the room's open side into a PNG file; return its path."""
        from sim.render import render_kitchen

        return render_kitchen(self, path, width, height)

    def open_all(self) -> None:
        """Open every door and drawer at once, without the robot (for pictures and tests)."""
        for name in self._articulated:
            self._set_articulation(name, 1.0, steps=1)

    def stand_for(self, position: ArrayLike) -> str:
        """Return the stand that serves position (3,): its place's furniture, else the nearest."""
        point = np.asarray(position, dtype=np.float64)
        place = self._place_at(point)
        if place is not None:
            return self._piece_of_place(place).furniture.name
        return min(
            self.pieces,
            key=lambda n: float(np.linalg.norm(self.pieces[n].stand.position[:2] - point[:2])),
        )

    # ------------------------------------------------------------------ internals: time
    def _step(self, n: int) -> None:
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
            if self.gui:
                wallclock.sleep(1.0 / PHYSICS_HZ)
        self._steps += n

    def _done(self, outcome: Outcome, start: float, fault_step: bool = False) -> Outcome:
        if fault_step or outcome.success:
            self._step_faults()
        return Outcome(
            outcome.success,
            outcome.message,
            outcome.reason,
            outcome.observations,
            outcome.position,
            self.time() - start,
            outcome.obstacle,
        )

    # ------------------------------------------------------------------ internals: places
    def _place_boxes(self) -> dict[str, Box]:
        if self._boxes is None:
            self._boxes = self._compute_boxes()
        return self._boxes

    def _compute_boxes(self) -> dict[str, Box]:
        boxes: dict[str, Box] = {}
        for piece in self.pieces.values():
            for place in piece.layout.places:
                if place.link < 0:
                    corners = [
                        piece.to_world((x, y, z))
                        for x in (place.lo[0], place.hi[0])
                        for y in (place.lo[1], place.hi[1])
                        for z in (place.lo[2], place.hi[2])
                    ]
                else:
                    state = p.getLinkState(
                        piece.body,
                        place.link,
                        computeForwardKinematics=True,
                        physicsClientId=self.client,
                    )
                    pos, orn = state[4], state[5]
                    joint = piece.layout.joint
                    assert joint is not None
                    # A drawer's place is all the room its inside sweeps, open or shut, so
                    # what was put into it open is still in it once it is closed.
                    q = float(p.getJointState(piece.body, 0, physicsClientId=self.client)[0])
                    travel: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)]
                    if joint.kind == "prismatic":
                        ax, ay, az = joint.axis
                        travel = [(ax * s, ay * s, az * s) for s in (-q, joint.upper - q)]
                    corners = [
                        np.asarray(p.multiplyTransforms(pos, orn, (x, y, z), (0, 0, 0, 1))[0])
                        + piece.to_world(shift)
                        - piece.to_world((0.0, 0.0, 0.0))
                        for x in (place.lo[0], place.hi[0])
                        for y in (place.lo[1], place.hi[1])
                        for z in (place.lo[2], place.hi[2])
                        for shift in travel
                    ]
                stack = np.array(corners)
                boxes[place.name] = Box(stack.min(axis=0), stack.max(axis=0))
        return boxes

    def _place_at(self, point: NDArray[np.float64]) -> str | None:
        inside = [
            (float(np.prod(b.hi - b.lo)), name)
            for name, b in self._place_boxes().items()
            if b.contains(point, 0.005)
        ]
        return min(inside)[1] if inside else None

    def _piece_of_place(self, place: str) -> Piece:
        for piece in self.pieces.values():
            if any(pl.name == place for pl in piece.layout.places):
                return piece
        raise KeyError(place)

    def _articulation_of_place(self, place: str) -> str | None:
        for piece in self.pieces.values():
            for pl in piece.layout.places:
                if pl.name == place:
                    return pl.articulation
        return None

    # ------------------------------------------------------------------ internals: checks
    def _obstacles(self, *exclude: int) -> list[int]:
        skip = set(exclude)
        bodies = list(self.furniture_bodies) + [t.body for t in self.things.values()]
        return [b for b in bodies if b not in skip]

    def _support(
        self, cls: ObjectClass, point: NDArray[np.float64], yaw: float
    ) -> tuple[float | None, FailureReason | None, str]:
        fx, fy = cls.footprint
        c, s = math.cos(yaw), math.sin(yaw)
        offsets = [(0.0, 0.0)] + [
            (0.4 * fx * a * c - 0.4 * fy * b * s, 0.4 * fx * a * s + 0.4 * fy * b * c)
            for a in (-1, 1)
            for b in (-1, 1)
        ]
        top = point[2] + cls.half_height + 0.02
        bottom = point[2] - cls.half_height - 0.3
        froms = [[point[0] + dx, point[1] + dy, top] for dx, dy in offsets]
        tos = [[point[0] + dx, point[1] + dy, bottom] for dx, dy in offsets]
        hits = p.rayTestBatch(froms, tos, physicsClientId=self.client)
        things = {t.body for t in self.things.values()}
        held = self.robot.held
        first = hits[0]
        if first[0] < 0:
            return None, FailureReason.NOT_SUPPORTED, "nothing below to rest on"
        if first[0] in things and first[0] != held:
            return None, FailureReason.OCCUPIED, f"{self._thing_of(first[0]).name} is there"
        if first[0] == self.room:
            return None, FailureReason.NOT_SUPPORTED, "only the floor is below"
        if first[0] in (self.robot.arm, self.robot.base, held):
            return None, FailureReason.OCCUPIED, "the robot is there"
        z = float(first[3][2])
        if first[4][2] < 0.9:
            return None, FailureReason.NOT_SUPPORTED, "the surface below is not level"
        for hit in hits[1:]:
            if hit[0] in things and hit[0] != held:
                return None, FailureReason.OCCUPIED, f"{self._thing_of(hit[0]).name} is in the way"
            if hit[0] != first[0] or hit[1] != first[1] or abs(hit[3][2] - z) > 0.01:
                return None, FailureReason.NOT_SUPPORTED, "the footprint overhangs its support"
        return z, None, ""

    def _free(self, cls: ObjectClass, centre: NDArray[np.float64], quat: Sequence[float]) -> str:
        c = self.client
        lift = centre + np.array([0.0, 0.0, 0.004])
        fx, fy = cls.footprint
        r = 0.5 * math.hypot(fx, fy) + 0.012
        lo = [lift[0] - r, lift[1] - r, lift[2] - cls.half_height]
        hi = [lift[0] + r, lift[1] + r, lift[2] + cls.half_height + 0.01]
        held = self.robot.held
        things = {t.body: t for t in self.things.values()}
        near = sorted(
            {h[0] for h in p.getOverlappingObjects(lo, hi, physicsClientId=c) or ()}
            - {self.robot.arm, self.robot.base, -1}
        )
        for body in near:
            if body == held:
                continue
            gap = 0.01 if body in things else 0.002
            points = p.getClosestPoints(
                bodyA=body,
                bodyB=-1,
                distance=gap,
                collisionShapeB=self._probe(cls),
                collisionShapePositionB=lift.tolist(),
                collisionShapeOrientationB=list(quat),
                physicsClientId=c,
            )
            if points:
                if body in things:
                    return f"too close to {things[body].name}"
                return "it would overlap the furniture"
        return ""

    def _modes(self, cls: ObjectClass, centre: NDArray[np.float64]) -> list[str]:
        """Return the grasp modes to try: "front" if side-graspable, "top" if 0.5 m is clear."""
        robot = {self.robot.arm, self.robot.base, self.robot.held}
        z = centre[2] + cls.half_height + 0.01
        end = centre[2] + cls.half_height + 0.5
        clear = True
        for _ in range(4):  # look past the robot itself: it will move out of the way
            hit = p.rayTest(
                [centre[0], centre[1], z], [centre[0], centre[1], end], physicsClientId=self.client
            )[0]
            if hit[0] < 0:
                break
            if hit[0] not in robot:
                clear = False
                break
            z = hit[3][2] + 0.005
        modes = ["front"] if cls.side_graspable else []
        if clear:
            modes.append("top")
        return modes

    def _grasp_point(
        self,
        cls: ObjectClass,
        centre: NDArray[np.float64],
        quat: Sequence[float],
        mode: str,
        yaw: float,
    ) -> NDArray[np.float64]:
        """Return where the hand holds an object at (centre, quat) from a base with yaw.

        A round object without a handle (cup, plate, bowl, bottles) is held at the point
        of its rim nearest the robot, however it has turned.
        """
        if cls.shape == "cylinder" and cls.handle is None:
            quat = yaw_quat(yaw - math.pi / 2)
        rotation = np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        g = centre + rotation @ np.asarray(cls.grasp_offset)
        bottom = centre[2] - cls.half_height
        top = centre[2] + cls.half_height
        if mode == "top":
            g[2] = max(top - 0.025, bottom + 0.016)  # fingertips reach 11 mm below it
        else:
            g[2] = min(max(g[2], bottom + 0.035), max(top - 0.02, bottom + 0.035))
        return g

    def _reach(
        self,
        cls: ObjectClass,
        centre: NDArray[np.float64],
        quat: Sequence[float],
        stand: str,
        ignore: int | None,
        modes: Sequence[tuple[str, bool]] | None = None,
        lift: bool = True,
        extra: Sequence[int] = (),
        load: int | None = None,
    ) -> tuple[Reach, tuple[tuple[float, ...], tuple[float, ...]] | None]:
        """Return the best reach plan for an object at (centre, quat) from stand, and its carry.

        lift plans the lift of a grasped object (a pick); a put-down needs none. load is
        the body carried along the path when the hand holds nothing at planning time (a
        put-down planned again after the re-grip): it is checked for collisions, too.
        """
        piece = self.pieces[stand]
        robot = self.robot
        held = robot.held if load is None else load
        saved_stand = robot.stand
        saved_joints = robot.arm_joints()
        moved = saved_stand is None or saved_stand.name != stand
        if moved:
            robot.place_base(piece.stand)
        obstacles = self._obstacles(*(b for b in (ignore, held) if b is not None)) + list(extra)
        failure: Reach | None = None
        try:
            options = (
                [(m, f) for m in self._modes(cls, centre) for f in (False, True)]
                if modes is None
                else list(modes)
            )
            for mode, flip in options:
                g = self._grasp_point(cls, centre, quat, mode, piece.stand.yaw)
                hand = hand_orientation(piece.stand.yaw, mode, cls.pinch, flip)
                inv = p.invertTransform(g.tolist(), hand)
                carry = p.multiplyTransforms(inv[0], inv[1], centre.tolist(), list(quat))
                carry_t = (tuple(carry[0]), tuple(carry[1]))
                reach = robot.plan(
                    g,
                    mode,
                    cls.pinch,
                    flip,
                    obstacles,
                    piece.front,
                    held,
                    carry_t if held is not None else None,
                    lift,
                )
                if reach.ok:
                    return reach, carry_t
                if failure is None or (
                    failure.reason == FailureReason.UNREACHABLE
                    and reach.reason == FailureReason.COLLISION
                ):
                    failure = reach
        finally:
            if moved and saved_stand is not None:
                robot.place_base(saved_stand)
            robot.set_arm(saved_joints)
            if held is not None and robot.grasp is not None:
                robot.carry(held, robot.grasp)
        if failure is None:
            failure = Reach(
                False,
                reason=FailureReason.UNREACHABLE,
                message="no way to grasp it there (flat, with something above it)",
            )
        return failure, None

    def _assess(
        self,
        label: str,
        position: NDArray[np.float64],
        stand: str | None,
        ignore: int | None,
        closed_ok: bool = False,
        guard: bool = True,
        lift: bool = False,
    ) -> _Assessment:
        """Return the placement check of label at position (from stand, or the serving stand).

        guard also refuses a spot where the object would keep the hand from a neighbour
        it can pick now (the layout checks that afterwards, for all objects at once);
        lift asks that the object can be picked up from there again, not only put down.
        """
        cls = object_class(label)
        serving = stand or self.stand_for(position)
        yaw = self.pieces[serving].stand.yaw - math.pi / 2
        quat = yaw_quat(yaw)
        z, reason, message = self._support(cls, position, yaw)
        if z is None:
            return _Assessment(
                PlacementCheck(
                    False, reason != FailureReason.OCCUPIED, False, None, reason, message
                )
            )
        centre = np.array([position[0], position[1], z + cls.half_height + 0.001])
        place = self._place_at(centre)
        if stand is None and place is not None:
            serving = self._piece_of_place(place).furniture.name
        articulation = None if place is None else self._articulation_of_place(place)
        if articulation is not None and not self._is_open(articulation) and not closed_ok:
            return _Assessment(
                PlacementCheck(
                    True,
                    True,
                    False,
                    centre,
                    FailureReason.CLOSED,
                    f"{place} is closed ({articulation})",
                )
            )
        busy = self._free(cls, centre, quat)
        if busy:
            return _Assessment(
                PlacementCheck(True, False, False, centre, FailureReason.OCCUPIED, busy)
            )
        candidates = [serving]
        if stand is None:
            others = sorted(
                (n for n in self.pieces if n != serving),
                key=lambda n: float(np.linalg.norm(self.pieces[n].stand.position[:2] - centre[:2])),
            )
            candidates += others[:1]
        first: Reach | None = None
        for name in candidates:
            reach, _ = self._reach(cls, centre, quat, name, ignore, lift=lift)
            if reach.ok:
                blocked = self._blocks(cls, centre, quat, ignore) if guard else ""
                if blocked:
                    return _Assessment(
                        PlacementCheck(True, False, True, centre, FailureReason.OCCUPIED, blocked)
                    )
                return _Assessment(
                    PlacementCheck(True, True, True, centre, None, f"reachable from {name}"),
                    reach,
                    name,
                    (tuple(centre.tolist()), tuple(quat)),
                )
            first = first or reach
        assert first is not None
        return _Assessment(PlacementCheck(True, True, False, centre, first.reason, first.message))

    def _blocks(
        self,
        cls: ObjectClass,
        centre: NDArray[np.float64],
        quat: Sequence[float],
        ignore: int | None,
    ) -> str:
        """Return which pickable neighbour an object at (centre, quat) would block, or ""."""
        held = self.robot.held
        radius = 0.5 * math.hypot(*cls.footprint)
        near = []
        for thing in self.things.values():
            if thing.body in (ignore, held):
                continue
            there, orn = self._pose(thing)
            if abs(there[2] - centre[2]) > 0.2:
                continue
            # The hand reaches at most ~0.12 m around the point it holds.
            yaw = self.pieces[self.stand_for(there)].stand.yaw
            grip = self._grasp_point(thing.cls, there, orn, "top", yaw)
            if float(np.linalg.norm(grip[:2] - centre[:2])) - radius < 0.13:
                near.append((thing, there, orn))
        if not near:
            return ""
        ghost = p.createMultiBody(
            0, self._probe(cls), -1, centre.tolist(), list(quat), physicsClientId=self.client
        )
        try:
            for thing, there, orn in near:
                stand = self.stand_for(there)
                with_ghost, _ = self._reach(
                    thing.cls, there, orn, stand, thing.body, extra=(ghost,)
                )
                if with_ghost.ok:
                    continue
                without, _ = self._reach(thing.cls, there, orn, stand, thing.body)
                if without.ok:
                    return f"it would keep the hand from {thing.name}"
        finally:
            p.removeBody(ghost, physicsClientId=self.client)
        return ""

    # ------------------------------------------------------------------ internals: actions
    def _thing_of(self, body: int) -> Thing:
        for thing in self.things.values():
            if thing.body == body:
                return thing
        raise KeyError(body)

    def _pose(self, thing: Thing) -> tuple[NDArray[np.float64], tuple[float, ...]]:
        pos, orn = p.getBasePositionAndOrientation(thing.body, physicsClientId=self.client)
        return np.asarray(pos, dtype=np.float64), tuple(orn)

    def _observation(self, thing: Thing, where: NDArray[np.float64], action: str) -> Observation:
        return Observation.isotropic(
            thing.cls.label,
            where,
            self.settings.action_sigma,
            action,
            None,
            self.time(),
            thing.name,
        )

    def _run(self, path: Sequence[object], carry: bool) -> None:
        robot = self.robot
        for way in path:
            robot.set_arm(way.joints)  # type: ignore[attr-defined]
            if carry and robot.held is not None and robot.grasp is not None:
                robot.carry(robot.held, robot.grasp)
            self._step(self.settings.robot.steps_per_waypoint)

    def _pick(self, name: str) -> Outcome:
        robot = self.robot
        if robot.held is not None:
            return Outcome.fail(FailureReason.HAND_FULL, f"already holding {self.holding()}")
        thing = self.things.get(name)
        if thing is None:
            return Outcome.fail(
                FailureReason.NOT_FOUND,
                f"no object {name!r} in the kitchen (known: {', '.join(sorted(self.things))})",
            )
        if self._stand is None:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "the base is at no stand")
        centre, quat = self._pose(thing)
        mount = self.pieces[self._stand].stand.position
        if float(np.linalg.norm(centre[:2] - mount[:2])) > 1.3:
            return Outcome.fail(
                FailureReason.UNREACHABLE, f"{name} is too far from stand {self._stand}"
            )
        place = self._place_at(centre)
        articulation = None if place is None else self._articulation_of_place(place)
        if articulation is not None and not self._is_open(articulation):
            return Outcome.fail(FailureReason.CLOSED, f"{name} is in {place}, which is closed")
        reach, _ = self._reach(thing.cls, centre, quat, self._stand, thing.body)
        if not reach.ok:
            assert reach.reason is not None
            blocker = next((t.name for t in self.things.values() if t.body == reach.obstacle), None)
            return Outcome.fail(
                reach.reason, f"cannot pick {name}: {reach.message}", obstacle=blocker
            )
        self._touch(thing, False)  # the fingers close around it, not through it
        self._run(reach.approach, carry=False)
        robot.set_fingers(thing.cls.grasp_width / 2)
        self._step(2)
        now, now_quat = self._pose(thing)
        if float(np.linalg.norm(now - centre)) > 0.02:
            self.robot.set_fingers(0.04)
            self._run(reach.retreat, carry=False)
            self._touch(thing, True)
            return Outcome.fail(FailureReason.GRASP_FAILED, f"{name} moved before the grasp")
        robot.attach(thing.body)
        self._run(reach.retreat, carry=True)
        observation = self._observation(thing, centre, "pickup")
        self._picked_from = (centre, quat)
        self._slip_pending = bool(self._fault_rng.random() < self.faults.slip)
        del now_quat
        return Outcome.ok(
            f"picked {name} from {place or 'somewhere'}",
            observations=(observation,),
            position=centre,
        )

    def _drop(self) -> Outcome:
        """Let the held object slip: it falls back where it was picked from."""
        robot = self.robot
        held = robot.held
        self._slip_pending = False
        if held is None:  # pragma: no cover - guarded by callers
            return Outcome.fail(FailureReason.HAND_EMPTY, "nothing to drop")
        thing = self._thing_of(held)
        robot.release()
        self._touch(thing, True)
        # It falls back onto the spot it was lifted from, the way it stood there.
        where, upright = self._picked_from or self._pose(thing)
        self._teleport(thing, (tuple((where + np.array([0.0, 0.0, 0.01])).tolist()), upright))
        self._step(self.settings.settle_steps)
        self.fault_log.append(f"slip: {thing.name} dropped at {self.time():.1f} s")
        return Outcome.fail(
            FailureReason.SLIPPED, f"{thing.name} slipped out of the hand and fell back"
        )

    def _place(self, position: NDArray[np.float64]) -> Outcome:
        robot = self.robot
        if robot.held is None:
            return Outcome.fail(FailureReason.HAND_EMPTY, "holding nothing to put down")
        if self._stand is None:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "the base is at no stand")
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            return Outcome.fail(FailureReason.UNKNOWN, f"bad position {position!r}")
        if self._slip_pending:
            return self._drop()
        thing = self._thing_of(robot.held)
        cleared = self._cleared == (
            thing.cls.label,
            tuple(np.round(position, 6).tolist()),
            self._steps,
        )
        assessment = self._assess(
            thing.cls.label, position, self._stand, thing.body, guard=not cleared
        )
        check = assessment.check
        if not check.ok or assessment.reach is None or assessment.pose is None:
            assert check.reason is not None
            return Outcome.fail(check.reason, f"cannot put {thing.name} down: {check.message}")
        centre = np.asarray(assessment.pose[0])
        quat = assessment.pose[1]
        # Re-grip for the planned hand pose (a real hand regrasps between top and side).
        robot.release()
        robot.set_arm(HOME)
        modes = [(assessment.reach.mode, assessment.reach.flip)]
        # Planned again with the load in the hand, so that what it carries is checked
        # along the path that is run (not only along the assessment's).
        reach, carry = self._reach(
            thing.cls, centre, quat, self._stand, thing.body, modes, lift=False, load=thing.body
        )
        if not reach.ok or carry is None:
            self._teleport(thing, (tuple(centre.tolist()), quat))
            robot.attach(thing.body)
            assert reach.reason is not None
            return Outcome.fail(reach.reason, reach.message)
        at, hand = robot.hand_pose()
        pos, orn = p.multiplyTransforms(at.tolist(), hand, carry[0], carry[1])
        p.resetBasePositionAndOrientation(thing.body, pos, orn, physicsClientId=self.client)
        robot.attach(thing.body)
        self._run(reach.approach, carry=True)
        robot.release()
        self._step(self.settings.settle_steps)
        self._run(reach.retreat, carry=False)
        self._touch(thing, True)
        rest, _ = self._pose(thing)
        self._picked_from = None
        observation = self._observation(thing, rest, "putdown")
        drift = float(np.linalg.norm(rest - centre))
        if drift > 0.05:
            return Outcome.fail(
                FailureReason.UNKNOWN,
                f"{thing.name} did not stay where it was put: it moved {drift:.2f} m",
                observations=(observation,),
                position=rest,
            )
        return Outcome.ok(f"put {thing.name} down", observations=(observation,), position=rest)

    def _touch(self, thing: Thing, collide: bool) -> None:
        """Let the arm collide with thing or not (not while it holds or grasps it)."""
        arm = self.robot.arm
        for link in range(-1, p.getNumJoints(arm, physicsClientId=self.client)):
            p.setCollisionFilterPair(
                arm, thing.body, link, -1, int(collide), physicsClientId=self.client
            )

    # ------------------------------------------------------------------ internals: articulations
    def _joint_value(self, name: str) -> float:
        piece = self._articulated[name]
        return float(p.getJointState(piece.body, 0, physicsClientId=self.client)[0])

    def _is_open(self, name: str) -> bool:
        joint = self._articulated[name].layout.joint
        assert joint is not None
        return self._joint_value(name) > 0.5 * joint.upper

    def _handle(self, name: str) -> NDArray[np.float64]:
        piece = self._articulated[name]
        assert piece.layout.handle is not None
        state = p.getLinkState(
            piece.body, 0, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.asarray(
            p.multiplyTransforms(state[4], state[5], piece.layout.handle, (0, 0, 0, 1))[0]
        )

    def _contents(self, name: str) -> list[Thing]:
        piece = self._articulated[name]
        joint = piece.layout.joint
        if joint is None or joint.kind != "prismatic":
            return []
        box = self._place_boxes()[name]
        return [
            t
            for t in self.things.values()
            if t.body != self.robot.held and box.contains(self._pose(t)[0], 0.01)
        ]

    def _set_articulation(self, name: str, fraction: float, steps: int = 0) -> None:
        """Move a door or drawer to fraction (0 closed, 1 open) of its travel, carrying contents."""
        piece = self._articulated[name]
        joint = piece.layout.joint
        assert joint is not None
        start = self._joint_value(name)
        goal = fraction * joint.upper
        inside = self._contents(name)
        poses = {t.name: self._pose(t) for t in inside}
        n = max(1, self.settings.articulation_waypoints if steps else 1)
        axis = piece.to_world(joint.axis) - piece.to_world((0.0, 0.0, 0.0))
        for i in range(1, n + 1):
            value = start + (goal - start) * i / n
            self._hold_joint(piece.body, value)
            for t in inside:
                pos, orn = poses[t.name]
                moved = pos + axis * (value - start)
                p.resetBasePositionAndOrientation(
                    t.body, moved.tolist(), orn, physicsClientId=self.client
                )
            if steps:
                self._step(steps)

    def _operate(self, name: str, fraction: float) -> Outcome:
        verb = "open" if fraction > 0 else "close"
        if name not in self._articulated:
            return Outcome.fail(
                FailureReason.NOT_FOUND,
                f"unknown door or drawer {name!r} (known: {', '.join(self._articulated)})",
            )
        piece = self._articulated[name]
        if self._stand != piece.furniture.name:
            return Outcome.fail(
                FailureReason.NOT_AT_STAND,
                f"the robot must stand at {piece.furniture.name} to {verb} {name} "
                f"(it is at {self._stand})",
            )
        if self.robot.held is not None:
            return Outcome.fail(FailureReason.HAND_FULL, f"the hand must be empty to {verb} {name}")
        if self._is_open(name) == (fraction > 0):
            return Outcome.ok(f"{name} is already {'open' if fraction > 0 else 'closed'}")
        robot = self.robot
        way, error = self._grip(piece, name)
        if way is None:
            return Outcome.fail(
                FailureReason.UNREACHABLE,
                f"the handle of {name} is out of reach (IK error {error * 100:.1f} cm)",
            )
        before = self._joint_value(name)
        self._run([way], carry=False)
        robot.set_arm(HOME)
        self._set_articulation(name, fraction, steps=2)
        blocked = self._articulation_blocked(piece)
        if blocked:
            self._set_articulation(name, before / max(piece.layout.joint.upper, 1e-9), steps=1)  # type: ignore[union-attr]
            return Outcome.fail(FailureReason.COLLISION, f"cannot {verb} {name}: {blocked}")
        return Outcome.ok(f"{verb}ed {name}" if verb == "open" else f"closed {name}")

    def _grip(self, piece: Piece, name: str) -> tuple[Waypoint | None, float]:
        """Return the arm pose that grips the door's or drawer's handle (or pushes the door).

        The hand tries the handle from the front and from above, either way up; a door
        standing open may instead be pushed shut at its free edge.
        """
        robot = self.robot
        yaw = piece.stand.yaw
        targets = [self._handle(name)]
        joint = piece.layout.joint
        if joint is not None and joint.kind == "revolute" and self._is_open(name):
            targets += self._door_points(piece)
        options = [
            hand_orientation(yaw, mode, pinch, flip)
            for mode, pinch in (("front", "x"), ("top", "y"), ("top", "x"))
            for flip in (False, True)
        ]
        best = math.inf
        try:
            for target in targets:
                for orientation in options:
                    way, error, _ = robot.solve(target, orientation, HOME)
                    if way is not None:
                        return way, error
                    best = min(best, error)
        finally:
            robot.set_arm(HOME)
        return None, best

    def _door_points(self, piece: Piece) -> list[NDArray[np.float64]]:
        """Return points on an open door's face where the hand can push it shut."""
        state = p.getLinkState(
            piece.body, 0, computeForwardKinematics=True, physicsClientId=self.client
        )
        handle = piece.layout.handle
        assert handle is not None
        points = []
        for share in (0.5, 0.7):
            local = (handle[0] * share / 0.9, handle[1] + 0.02, handle[2])
            points.append(
                np.asarray(p.multiplyTransforms(state[4], state[5], local, (0, 0, 0, 1))[0])
            )
        return points

    def _articulation_blocked(self, piece: Piece) -> str:
        c = self.client
        for body in (self.robot.base, self.robot.arm):
            if p.getClosestPoints(piece.body, body, -0.005, linkIndexA=0, physicsClientId=c):
                return "the robot is in the way"
        for thing in self.things.values():
            if thing.body == self.robot.held:
                continue
            if p.getClosestPoints(piece.body, thing.body, -0.005, linkIndexA=0, physicsClientId=c):
                return f"{thing.name} is in the way"
        return ""

    def _base_blocked(self) -> str:
        c = self.client
        for body in self._obstacles():
            if p.getClosestPoints(self.robot.base, body, -0.005, physicsClientId=c):
                if body in self.furniture_bodies:
                    return "furniture (an open door?) is in the way"
                return f"{self._thing_of(body).name} is in the way"
        held = self.robot.held
        hit = self.robot.collision(self._obstacles(*(() if held is None else (held,))), held)
        if hit is not None:
            return f"the folded arm would touch {self.robot.names.get(hit, f'body {hit}')}"
        return ""

    # ------------------------------------------------------------------ internals: layout
    def _teleport(
        self, thing: Thing, pose: tuple[Sequence[float] | NDArray[np.float64], Sequence[float]]
    ) -> None:
        p.resetBasePositionAndOrientation(
            thing.body, list(pose[0]), list(pose[1]), physicsClientId=self.client
        )
        p.resetBaseVelocity(thing.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def _sample_in(
        self, place: str, cls: ObjectClass, rng: np.random.Generator
    ) -> NDArray[np.float64]:
        box = self._place_boxes()[place]
        margin = 0.5 * max(cls.footprint) + 0.01
        lo = box.lo + np.array([margin, margin, 0.0])
        hi = box.hi - np.array([margin, margin, 0.0])
        lo[2], hi[2] = box.lo[2] + cls.half_height + 0.005, box.hi[2] - cls.half_height
        if np.any(hi <= lo):
            return box.centre
        return lo + rng.random(3) * (hi - lo)

    def _put_somewhere(
        self,
        thing: Thing,
        place: str,
        rng: np.random.Generator,
        strict: bool,
        attempts: int | None = None,
        guard: bool = False,
    ) -> bool:
        """Move thing to a random free spot in place that its stand reaches; False if none."""
        self._teleport(thing, ((0.0, 0.0, -5.0 - thing.body), (0, 0, 0, 1)))
        stand = self.pieces[self._piece_of_place(place).furniture.name].stand
        heading, _ = heading_vectors(stand.yaw)
        mount = stand.position[:2] + MOUNT[0] * heading[:2]
        for _ in range(attempts or self.settings.layout_attempts):
            candidate = self._sample_in(place, thing.cls, rng)
            if float(np.linalg.norm(candidate[:2] - mount)) > 0.8:
                continue  # beyond the arm: no need to ask the planner
            assessment = self._assess(
                thing.cls.label,
                candidate,
                self._piece_of_place(place).furniture.name,
                thing.body,
                closed_ok=True,
                guard=guard,
                lift=True,
            )
            if not assessment.check.ok or assessment.pose is None:
                continue
            if self._place_at(np.asarray(assessment.pose[0])) != place:
                continue
            self._teleport(thing, assessment.pose)
            return True
        if strict:
            raise WorldError(
                f"no free spot in {place} that the robot reaches for {thing.name} after "
                f"{self.settings.layout_attempts} tries; give it another place in "
                f"{self.scene.path or 'the scene'}"
            )
        return False

    def _targets(self) -> list[vision.Target]:
        held = self.robot.held
        return [
            vision.Target.of_class(t.body, t.name, t.cls.label, t.cls.shape, t.cls.size)
            for t in self.things.values()
            if t.body != held
        ]

    def _look_points(self) -> list[NDArray[np.float64]]:
        """Return where the head camera looks from the current stand (one frame a look)."""
        assert self._stand is not None
        piece = self.pieces[self._stand]
        f = piece.furniture
        look = np.asarray(piece.layout.look)
        if f.kind in ("cabinet", "shelf"):
            # The middle of the boards the arm reaches, a little into the furniture.
            top = f.boards[-1] if f.boards else f.bottom
            middle = (f.bottom + min(f.size[2], top + 0.3)) / 2
            return [piece.to_world((look[0], look[1], middle))]
        return [piece.to_world(look)]

    # ------------------------------------------------------------------ internals: faults
    def _pre_episode_faults(self) -> None:
        rng = self._fault_rng
        faults = self.faults
        for thing in list(self.things.values()):
            if rng.random() < faults.missing:
                home = self._place_at(self._pose(thing)[0])
                others = [pl for pl in self.scene.places() if pl != home]
                for index in rng.permutation(len(others)):
                    if self._put_somewhere(thing, others[int(index)], rng, False, 60):
                        self.fault_log.append(
                            f"missing: {thing.name} moved to {others[int(index)]}"
                        )
                        break
        if faults.clutter:
            counts: dict[str, int] = {}
            for t in self.things.values():
                counts[t.cls.label] = counts.get(t.cls.label, 0) + 1
            labels = sorted(OBJECT_CLASSES)
            placed = 0
            while placed < faults.clutter:
                label = labels[int(rng.integers(len(labels)))]
                counts[label] = counts.get(label, 0) + 1
                name = f"{label}-{counts[label]}"
                while name in self.things:
                    counts[label] += 1
                    name = f"{label}-{counts[label]}"
                thing = self._make(name, OBJECT_CLASSES[label])
                if not self._put_somewhere(thing, faults.clutter_place, rng, strict=False):
                    raise WorldError(
                        f"cannot fit {faults.clutter} clutter objects on "
                        f"{faults.clutter_place}; ask for fewer"
                    )
                self.fault_log.append(f"clutter: {name} on {faults.clutter_place}")
                placed += 1

    def _step_faults(self) -> None:
        rng = self._fault_rng
        displace, door = rng.random(), rng.random()
        if displace < self.faults.displace:
            self._displace(rng)
        if door < self.faults.door:
            candidates = [
                n
                for n, piece in self._articulated.items()
                if self._is_open(n) and piece.furniture.name != self._stand
            ]
            if candidates:
                name = candidates[int(rng.integers(len(candidates)))]
                self._set_articulation(name, 0.0, steps=1)
                self.fault_log.append(f"door: {name} closed at {self.time():.1f} s")

    def _displace(self, rng: np.random.Generator) -> None:
        movable = [t for t in self.things.values() if t.body != self.robot.held]
        if not movable:
            return
        thing = movable[int(rng.integers(len(movable)))]
        home = self._place_at(self._pose(thing)[0])
        places = [
            pl
            for pl in self.scene.places()
            if pl != home
            and (
                self._articulation_of_place(pl) is None
                or self._is_open(self._articulation_of_place(pl) or "")
            )
        ]
        if not places:
            return
        before = self._pose(thing)
        for index in rng.permutation(len(places)):
            target = places[int(index)]
            if self._put_somewhere(thing, target, rng, strict=False, attempts=60, guard=True):
                self._step(6)
                self.fault_log.append(
                    f"displace: {thing.name} moved to {target} at {self.time():.1f} s"
                )
                return
        self._teleport(thing, before)

    def objects(self) -> Iterator[tuple[str, str]]:
        """Yield (instance name, class label) of every object in the kitchen."""
        for thing in self.things.values():
            yield thing.name, thing.cls.label


__all__ = ["BASE_SIZE", "BASE_SPEED", "MOUNT", "Kitchen", "KitchenSettings", "heading_vectors"]
