"""The PyBullet kitchen: a :class:`groundsym.world.World` with furniture, objects and a Panda.

``Kitchen(scene=None, seed=0, gui=False, faults=None)`` loads a scene (the default kitchen,
a :class:`sim.scene.Scene` or a TOML path), lays its objects out at random free spots the
robot can reach (seeded), closes the doors and lets everything settle. Physics runs at
240 Hz. The clock (:meth:`Kitchen.time`) counts simulated seconds: physics steps / 240
plus base travel at 0.5 m/s (the base itself moves kinematically between stand poses).

The kitchen answers as :mod:`groundsym.world` asks, as a robot's senses would:

* **The map**: :meth:`~Kitchen.stands`, :meth:`~Kitchen.articulations` (each door's and
  the drawer's handle with it closed, computed once when the kitchen is built) and
  :meth:`~Kitchen.check_on_map` (support, furniture clearance and reach against the
  furniture alone, every door and drawer open, no objects: :class:`sim.map.KitchenMap`)
  carry no state.
* **Sensing**: :meth:`~Kitchen.perceive` renders the head camera (:mod:`sim.perception`)
  and reports the objects detected and the doors and drawers in view, seen open or closed.
* **Acting**: :meth:`~Kitchen.pick` grasps the object of a class nearest the position
  the robot believes, within :data:`groundsym.world.GRASP_TOLERANCE`. A put-down lowers
  the object onto the support found below the requested centre (checked physically,
  among the objects really there), releases it, lets it settle for
  :attr:`KitchenSettings.settle_steps` and reports where it came to rest. Doors and the
  drawer are operated only from their own stand. Each pick and put-down returns the
  robot's own ``pickup``/``putdown`` observation, its mean drawn from the isotropic
  covariance it states; the outcome's ``position`` is that mean.
* **Messages**: a failure's message and ``obstacle`` name an object only when it is in
  view (detected since the base last moved) or in the hand (:mod:`sim.sight`);
  :attr:`Kitchen.perceived_names` holds every object ever detected or grasped.

When a put-down changes a carried object between a top and a side grasp, the hand is
assumed to re-grip it on the way (the regrasp itself is not simulated).

Not part of the protocol (the executive gets ``WorldOnly(kitchen)``): the ground truth
:attr:`Kitchen.truth`, :meth:`Kitchen.pick_named` and :meth:`Kitchen.check_placement`
(the truth-based check among the objects) are for the demonstrating operator
(:mod:`sim.operator`), tests and evaluators. ``close()`` without a name (or leaving the
``with`` block) disconnects the kitchen.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.world import (
    Articulation,
    ArticulationSeen,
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
from sim.map import KitchenMap
from sim.objects import object_class
from sim.parts import KitchenParts
from sim.placement import Placement
from sim.places import Places
from sim.reach import Reacher
from sim.render import render_kitchen
from sim.robot import BASE_SPEED, HOME, Robot
from sim.scene import Scene, load_scene
from sim.settings import KitchenSettings
from sim.sight import Sight, redact
from sim.truth import GroundTruth, ObjectTruth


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
        self._action_rng = np.random.default_rng([self.seed, 4])  # own observations' noise
        self._miss_rng = np.random.default_rng([self.seed, 5])  # the miss fault
        self._sight = Sight()
        self._map: KitchenMap | None = None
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
        self._map_articulations = self._closed_handles()  # the doors are shut: map geometry
        reacher = Reacher(bodies)
        self._placement = Placement(bodies, self._places, self._articulation, reacher, clock)
        parts = KitchenParts(
            self.settings, bodies, self._places, self._articulation, reacher, self._placement, clock
        )
        layout = ObjectLayout(self.scene, parts)
        self._injector = FaultInjector(
            self._faults,
            self._fault_rng,
            self._miss_rng,
            self.scene,
            bodies,
            self._places,
            self._articulation,
            layout,
            clock,
        )
        self._hand = Manipulation(parts, self._injector, self._action_rng)
        layout.lay_out(self._layout_rng, disturb=self._injector.before_episode)
        self._map = KitchenMap(self.scene, self.settings, Path(self._assets.name))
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
        """Return the doors and drawers of the map: kind, handle with it closed, stand."""
        return self._map_articulations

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
        start, held = self.time(), self.holding()
        if stand not in self.pieces:
            return self._done(
                Outcome.fail(
                    FailureReason.NOT_FOUND,
                    f"unknown stand {stand!r} (known: {', '.join(self.pieces)})",
                ),
                start,
                held,
            )
        if self._hand.slip_pending:
            return self._done(self._hand.drop(), start, held)
        if stand == self._stand:
            return self._done(Outcome.ok(f"already at {stand}"), start, held)
        old = self.pieces[self._stand].stand if self._stand is not None else None
        target = self.pieces[stand].stand
        self.robot.set_arm(HOME)
        self.robot.move_base(target)
        blocked = self._base_blocked()
        if blocked:
            if old is not None:
                self.robot.move_base(old)
            return self._done(
                Outcome.fail(FailureReason.COLLISION, f"cannot stand at {stand}: {blocked}"),
                start,
                held,
            )
        distance = (
            0.0 if old is None else float(np.linalg.norm(target.position[:2] - old.position[:2]))
        )
        self.clock.travel += distance / BASE_SPEED
        self._stand = stand
        self._sight.moved()
        return self._done(Outcome.ok(f"moved to {stand} ({distance:.2f} m)"), start, held)

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        """Render the head camera (at target, or at the furniture in front) and report it.

        The objects detected (see :mod:`sim.perception`; the ``miss`` fault may drop some)
        and the doors and drawers in view — one is in view when its handle, closed or
        where it is now, is in sight — each with whether it is open.
        """
        stand = self.robot.stand
        assert stand is not None
        looks: list[NDArray[np.float64]]
        if target is not None:
            looks = [np.asarray(target, dtype=np.float64)]
        else:
            looks = self._look_points()
        cameras = [vision.camera_pose_for(stand.position, stand.yaw, look) for look in looks]
        seen = vision.perceive(
            self.client, cameras, self._targets(), self._vision_rng, time=self.time()
        )
        missed = self._injector.misses(sorted({o.object for o in seen.observations}))
        observations = tuple(o for o in seen.observations if o.object not in missed)
        self._sight.saw(o.object for o in observations)
        doors = tuple(
            ArticulationSeen(a.name, self._articulation.is_open(a.name))
            for a in self._map_articulations
            if seen.covers(a.position) or seen.covers(self._articulation.handle(a.name))
        )
        return Perception(observations, seen.views, doors)

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        """Grasp the object of class label nearest position (3,), within the grasp tolerance.

        Nothing within :data:`groundsym.world.GRASP_TOLERANCE`: ``NOT_FOUND``; only
        objects of other classes there: ``GRASP_FAILED``. The success message and the
        ``pickup`` observation name the object grasped.
        """
        start, held = self.time(), self.holding()
        outcome = self._hand.pick_at(label, np.asarray(position, dtype=np.float64), self._stand)
        return self._done(outcome, start, held, fault_step=True)

    def pick_named(self, name: str) -> Outcome:
        """Pick the named object where it is, from the current stand.

        The demonstrating operator's (:mod:`sim.operator`), who knows the truth; not part
        of the World protocol, whose pick names a class and a believed position.
        """
        start, held = self.time(), self.holding()
        thing = self.things.get(name)
        if thing is None:
            outcome = Outcome.fail(
                FailureReason.NOT_FOUND,
                f"no object {name!r} in the kitchen (known: {', '.join(sorted(self.things))})",
            )
            return self._done(outcome, start, held)
        return self._done(self._hand.pick(thing, self._stand), start, held, fault_step=True)

    def place(self, position: NDArray[np.float64]) -> Outcome:
        """Put the held object down with its centre at position (3,) from the current stand."""
        start, held = self.time(), self.holding()
        outcome = self._hand.place(np.asarray(position, dtype=np.float64), self._stand)
        if held is not None and self.holding() is None and outcome.observations:
            self._sight.saw([held])  # it was just put down there: the robot knows it
        return self._done(outcome, start, held, fault_step=True)

    def open(self, articulation: str) -> Outcome:
        """Open a door or the drawer (the robot must be at its stand, hand empty)."""
        start, held = self.time(), self.holding()
        return self._done(
            self._articulation.operate(articulation, 1.0, self._stand), start, held, fault_step=True
        )

    def close(self, articulation: str | None = None) -> Outcome:
        """Close a door or the drawer; with no name, disconnect the kitchen (see close_kitchen)."""
        if articulation is None:
            self.shutdown()
            return Outcome.ok("kitchen closed")
        start, held = self.time(), self.holding()
        return self._done(
            self._articulation.operate(articulation, 0.0, self._stand), start, held, fault_step=True
        )

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether the furniture map lets an object of class label rest at position.

        Against the furniture alone, every door and drawer taken open and no objects
        (:class:`sim.map.KitchenMap`): the support below (the result's ``position`` is
        the centre at rest), the furniture's clearance, and a reach from the stand of the
        place the point is in or the nearest other one (the message names it).
        """
        assert self._map is not None
        return self._map.check(label, position)

    def model_size(self, label: str) -> NDArray[np.float64]:
        """Return the full size (3,) in m of the class's shape model (UnknownNameError if none)."""
        size = np.array(object_class(label).size, dtype=np.float64)
        size.setflags(write=False)
        return size

    def shutdown(self) -> None:
        """Disconnect from the physics client and remove the generated assets."""
        if not self._closed:
            self._closed = True
            disconnect(self.client)
            if self._map is not None:
                self._map.close()
            self._assets.cleanup()

    # ------------------------------------------------------------------ beyond the protocol
    def check_placement(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether an object of class label can rest at position among the true objects.

        Not part of the World protocol (it reads the truth: objects and door states); it
        is the operator's and the tests'. It answers whether the spot is supported, free
        (1 cm from other objects, clear of the furniture, and not keeping the hand from a
        neighbour it could pick), not behind a closed door (``CLOSED``) and reachable. The
        candidate is snapped onto the support found below it (its centre at rest
        goes to ``position`` of the result). Reachability is tried from the stand of
        the place the point is in, then from the nearest other stand; the message names
        the stand that reaches it.
        """
        return self._placement.check(label, position)

    @property
    def perceived_names(self) -> frozenset[str]:
        """Return the name of every object ever detected or grasped (for contract checks)."""
        return frozenset(self._sight.perceived)

    @property
    def homes(self) -> Mapping[str, Mapping[str, float]]:
        """Return where the household keeps each class (the scene's ``[homes]``)."""
        return self.scene.homes

    def stow_homes(self, label: str) -> tuple[str, ...]:
        """Return the household's homes of a class but the table, heaviest first."""
        return self.scene.stow_homes(label)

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
    def _done(
        self, outcome: Outcome, start: float, held: str | None = None, fault_step: bool = False
    ) -> Outcome:
        """Return outcome with its duration, naming only objects the robot has perceived.

        held is what the hand held before the action (a load that slipped was known).
        """
        if fault_step or outcome.success:
            self._injector.after_action(self._stand)
        if outcome.success and outcome.observations:
            self._sight.saw(o.object for o in outcome.observations if o.action == "pickup")
        known = self._sight.known((held, self.holding()))
        hidden = [name for name in self.things if name not in known]
        return Outcome(
            outcome.success,
            redact(outcome.message, hidden),
            outcome.reason,
            outcome.observations,
            outcome.position,
            self.time() - start,
            outcome.obstacle if outcome.obstacle in known else None,
        )

    def _closed_handles(self) -> tuple[Articulation, ...]:
        """Return the doors and drawers with their handle positions (call with all closed)."""
        out = []
        for name, piece in self._bodies.articulated.items():
            joint = piece.layout.joint
            assert joint is not None
            out.append(
                Articulation(
                    name,
                    "door" if joint.kind == "revolute" else "drawer",
                    self._articulation.handle(name),
                    piece.furniture.name,
                )
            )
        return tuple(out)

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
