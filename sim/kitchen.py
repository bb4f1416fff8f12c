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

import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.world import (
    Articulation,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
)
from sim import perception as vision
from sim.articulation import Articulations
from sim.bodies import Bodies, load_furniture
from sim.bullet import PHYSICS_HZ, connect, disconnect, p
from sim.clock import Clock
from sim.fault_injection import FaultInjector
from sim.faults import FaultSettings
from sim.layout import ObjectLayout
from sim.manipulation import Manipulation
from sim.parts import KitchenParts
from sim.placement import Placement
from sim.places import Places
from sim.reach import Reacher
from sim.render import render_kitchen
from sim.robot import HOME, Robot
from sim.scene import Scene, load_scene
from sim.settings import KitchenSettings
from sim.truth import GroundTruth, ObjectTruth

#: Speed (m/s) at which base travel is counted on the clock.
BASE_SPEED = 0.5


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
        self._faults = faults or FaultSettings()
        self.settings = settings or KitchenSettings()
        self.gui = gui
        self._layout_rng = np.random.default_rng([self.seed, 1])
        self._fault_rng = np.random.default_rng([self.seed, 2])
        self._vision_rng = np.random.default_rng([self.seed, 3])
        self._closed = False
        self.client = connect(gui)
        self.clock = Clock(self.client, gui)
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
        self.room, self.pieces = load_furniture(c, self.scene, Path(self._assets.name))
        self.robot = Robot(c, self.settings.robot)
        self._bodies = Bodies(c, self.room, self.pieces, self.robot)
        self.furniture_bodies = self._bodies.furniture_bodies
        self.things = self._bodies.things
        self.robot.names.update({pc.body: pc.furniture.name for pc in self.pieces.values()})
        self.robot.names[self.room] = "the wall"
        self._stand: str | None = self.scene.start
        self.robot.place_base(self.pieces[self._stand].stand)
        bodies, clock = self._bodies, self.clock
        self._places = Places(bodies)
        self._articulation = Articulations(bodies, self._places, clock, self.settings)
        reacher = Reacher(bodies)
        self._placement = Placement(bodies, self._places, self._articulation, reacher, clock)
        parts = KitchenParts(
            self.settings, bodies, self._places, self._articulation, reacher, self._placement, clock
        )
        layout = ObjectLayout(self.scene, parts)
        self._injector = FaultInjector(
            self._faults,
            self._fault_rng,
            self.scene,
            bodies,
            self._places,
            self._articulation,
            layout,
            clock,
        )
        self._hand = Manipulation(parts, self._injector)
        layout.lay_out(self._layout_rng, disturb=self._injector.before_episode)
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, physicsClientId=c)

    # ------------------------------------------------------------------ faults
    @property
    def faults(self) -> FaultSettings:
        """Return the fault settings in force."""
        return self._injector.settings

    @faults.setter
    def faults(self, settings: FaultSettings) -> None:
        self._injector.settings = settings

    @property
    def fault_log(self) -> list[str]:
        """Return the faults that fired so far, one line each."""
        return self._injector.log

    # ------------------------------------------------------------------ World protocol
    def stands(self) -> tuple[StandPose, ...]:
        """Return the stand pose in front of each piece of furniture."""
        return tuple(piece.stand for piece in self.pieces.values())

    def articulations(self) -> tuple[Articulation, ...]:
        """Return the doors and drawers with their handle positions and whether they are open."""
        out = []
        for name, piece in self._bodies.articulated.items():
            joint = piece.layout.joint
            assert joint is not None
            out.append(
                Articulation(
                    name,
                    "door" if joint.kind == "revolute" else "drawer",
                    self._articulation.handle(name),
                    self._articulation.is_open(name),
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
        return None if held is None else self._bodies.thing_of(held).name

    def time(self) -> float:
        """Return simulated seconds: physics steps at 240 Hz plus base travel at 0.5 m/s."""
        return self.clock.time()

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
        if self._hand.slip_pending:
            return self._done(self._hand.drop(), start)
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
        self.clock.travel += distance / BASE_SPEED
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
        outcome = self._hand.pick(name, self._stand)
        return self._done(outcome, start, fault_step=True)

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down with its centre at position (3,) from the current stand."""
        start = self.time()
        outcome = self._hand.place(np.asarray(position, dtype=np.float64), self._stand)
        return self._done(outcome, start, fault_step=True)

    def open(self, articulation: str) -> Outcome:
        """Open a door or the drawer (the robot must be at its stand, hand empty)."""
        start = self.time()
        return self._done(
            self._articulation.operate(articulation, 1.0, self._stand), start, fault_step=True
        )

    def close(self, articulation: str | None = None) -> Outcome:
        """Close a door or the drawer; with no name, disconnect the kitchen (see close_kitchen)."""
        if articulation is None:
            self.shutdown()
            return Outcome.ok("kitchen closed")
        start = self.time()
        return self._done(
            self._articulation.operate(articulation, 0.0, self._stand), start, fault_step=True
        )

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
        return self._placement.check(label, position)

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
            self._places.boxes(),
            {name: self._articulation.is_open(name) for name in self._bodies.articulated},
            self.holding(),
            self.time(),
        )

    def render(self, path: str | Path, width: int = 1024, height: int = 640) -> Path:
        """Draw the kitchen from the room's open side into a PNG file; return its path."""
        return render_kitchen(self, path, width, height)

    def open_all(self) -> None:
        """Open every door and drawer at once, without the robot (for pictures and tests)."""
        for name in self._bodies.articulated:
            self._articulation.set(name, 1.0, steps=1)

    def stand_for(self, position: ArrayLike) -> str:
        """Return the stand that serves position (3,): its place's furniture, else the nearest."""
        return self._places.stand_for(position)

    def objects(self) -> Iterator[tuple[str, str]]:
        """Yield (instance name, class label) of every object in the kitchen."""
        for thing in self.things.values():
            yield thing.name, thing.cls.label

    # ------------------------------------------------------------------ internals
    def _done(self, outcome: Outcome, start: float, fault_step: bool = False) -> Outcome:
        if fault_step or outcome.success:
            self._injector.after_action(self._stand)
        return Outcome(
            outcome.success,
            outcome.message,
            outcome.reason,
            outcome.observations,
            outcome.position,
            self.time() - start,
            outcome.obstacle,
        )

    def _base_blocked(self) -> str:
        c = self.client
        bodies = self._bodies
        for body in bodies.obstacles():
            if p.getClosestPoints(self.robot.base, body, -0.005, physicsClientId=c):
                if body in self.furniture_bodies:
                    return "furniture (an open door?) is in the way"
                return f"{bodies.thing_of(body).name} is in the way"
        held = self.robot.held
        hit = self.robot.collision(bodies.obstacles(*(() if held is None else (held,))), held)
        if hit is not None:
            return f"the folded arm would touch {self.robot.names.get(hit, f'body {hit}')}"
        return ""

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


__all__ = ["BASE_SPEED", "Kitchen"]
