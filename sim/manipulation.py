"""Picking and putting down objects from the current stand, and a load slipping out of the hand.

A pick is asked for a class at a position (what the robot believes): the nearest object
of that class within :data:`groundsym.world.GRASP_TOLERANCE` of it is grasped (of a
long thin object's length, :func:`sim.reach.grasp_distance`: a knife is held wherever
the fingers close on it). The pick runs the planned approach, closes the fingers and
lifts the object; a put-down checks the spot, re-grips the load for the planned hand
pose (a real hand regrasps between a top and a side grasp), lowers it, releases it and
lets it settle. Each returns the robot's own ``pickup``/``putdown`` observation, whose
mean is drawn from the isotropic covariance it states (σ =
:attr:`KitchenSettings.action_sigma`): the arm's kinematics know where the hand was only
that well. The outcome's ``position`` is that observed mean; the checks (did it stay
where it was put?) use the true pose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from groundsym.observation import Observation
from groundsym.world import GRASP_TOLERANCE, FailureReason, Outcome, StandPose
from sim.bodies import Thing
from sim.bullet import p
from sim.fault_injection import FaultInjector
from sim.motion import run
from sim.parts import KitchenParts
from sim.reach import grasp_distance
from sim.robot import BASE_SPEED, HOME, Waypoint


class Manipulation:
    """The robot's picks and put-downs among the kitchen's bodies.

    rng draws the noise of the robot's own observations.
    """

    def __init__(
        self, parts: KitchenParts, faults: FaultInjector, rng: np.random.Generator
    ) -> None:
        self._faults = faults
        self._parts = parts
        self._rng = rng
        self.slip_pending = False  # the load will drop at the next base motion or put-down
        self._picked_from: tuple[NDArray[np.float64], tuple[float, ...]] | None = None

    def _run(self, path: tuple[Waypoint, ...], carry: bool) -> None:
        run(
            self._parts.bodies.robot,
            self._parts.clock,
            path,
            carry,
            self._parts.settings.robot.steps_per_waypoint,
        )

    def observation(self, thing: Thing, where: NDArray[np.float64], action: str) -> Observation:
        """Return the robot's own observation of thing truly at where (3,): a noisy mean.

        ``enclosed`` is what the robot knows from its own action: the spot is behind a
        door or in a drawer, which must have been open for the pick or put-down to work.
        """
        sigma = self._parts.settings.action_sigma
        places = self._parts.places
        place = places.at(np.asarray(where, dtype=np.float64))
        enclosed = place is not None and places.articulation_of(place) is not None
        return Observation.isotropic(
            thing.cls.label,
            np.asarray(where, dtype=np.float64) + self._rng.normal(0.0, sigma, 3),
            sigma,
            action,
            None,
            self._parts.clock.time(),
            thing.name,
            enclosed,
        )

    def pick_at(self, label: str, position: NDArray[np.float64], stand: str | None) -> Outcome:
        """Pick the object of class label nearest position (3,), within the grasp tolerance."""
        bodies = self._parts.bodies
        robot = bodies.robot
        if robot.held is not None:
            holding = bodies.thing_of(robot.held).name
            return Outcome.fail(FailureReason.HAND_FULL, f"already holding {holding}")
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            return Outcome.fail(FailureReason.UNKNOWN, f"bad position {position!r}")
        if stand is None:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "the base is at no stand")
        near = []
        for thing in bodies.things.values():
            centre, quat = bodies.pose(thing)
            distance = grasp_distance(thing.cls, centre, quat, position)
            if distance <= GRASP_TOLERANCE:
                near.append((distance, thing.name, thing))
        at = f"({position[0]:.2f}, {position[1]:.2f}, {position[2]:.2f})"
        if not near:
            return Outcome.fail(FailureReason.NOT_FOUND, f"nothing to grasp at {at}")
        same = [item for item in near if item[2].cls.label == label]
        if not same:
            other = min(near)[2]
            return Outcome.fail(
                FailureReason.GRASP_FAILED,
                f"no {label} to grasp at {at}: the fingers closed on {other.name}",
            )
        return self.pick(min(same)[2], stand, carry_out=True)

    def pick(self, thing: Thing, stand: str | None, carry_out: bool = False) -> Outcome:
        """Pick thing from where it is, from stand (the operator may name what it picks).

        carry_out (the robot's picks at a pose) plans the way home with the object in
        the hand, so that it is not swept through a neighbour, and lets the hand hold a
        long thin object off its centre when the centre cannot be reached
        (:func:`sim.reach.slides`); the operator's teleoperated picks are the person's own.
        """
        bodies = self._parts.bodies
        robot = bodies.robot
        name = thing.name
        if robot.held is not None:
            holding = bodies.thing_of(robot.held).name
            return Outcome.fail(FailureReason.HAND_FULL, f"already holding {holding}")
        if stand is None:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "the base is at no stand")
        centre, quat = bodies.pose(thing)
        mount = bodies.pieces[stand].stand.position
        if float(np.linalg.norm(centre[:2] - mount[:2])) > 1.3:
            return Outcome.fail(FailureReason.UNREACHABLE, f"{name} is too far from stand {stand}")
        place = self._parts.places.at(centre)
        articulation = None if place is None else self._parts.places.articulation_of(place)
        if articulation is not None and not self._parts.articulations.is_open(articulation):
            return Outcome.fail(
                FailureReason.CLOSED, f"cannot pick {name}: {place} is closed ({articulation})"
            )
        reach, _ = self._parts.reacher.plan(
            thing.cls,
            centre,
            quat,
            stand,
            thing.body,
            carry_out=carry_out,
            slide=carry_out,
            sidestep=carry_out,
        )
        if not reach.ok:
            assert reach.reason is not None
            return Outcome.fail(
                reach.reason,
                f"cannot pick {name}: {reach.message}",
                obstacle=self._thing_named(reach.obstacle),
            )
        self._touch(thing, False)  # the fingers close around it, not through it
        self._step_aside(reach.base)
        self._run(reach.approach, carry=False)
        robot.set_fingers(thing.cls.grasp_width / 2)
        self._parts.clock.step(2)
        now, _ = bodies.pose(thing)
        if float(np.linalg.norm(now - centre)) > 0.02:
            robot.set_fingers(0.04)
            self._run(reach.retreat, carry=False)
            self._step_back(stand, reach.base)
            self._touch(thing, True)
            return Outcome.fail(FailureReason.GRASP_FAILED, f"{name} moved before the grasp")
        robot.attach(thing.body)
        self._run(reach.retreat, carry=True)
        self._step_back(stand, reach.base)
        observation = self.observation(thing, centre, "pickup")
        self._picked_from = (centre, quat)
        self.slip_pending = self._faults.slips()
        return Outcome.ok(
            f"picked {name} from {place or 'somewhere'}",
            observations=(observation,),
            position=observation.mean,
        )

    def drop(self) -> Outcome:
        """Let the held object slip: it falls back where it was picked from."""
        bodies = self._parts.bodies
        robot = bodies.robot
        held = robot.held
        self.slip_pending = False
        if held is None:  # pragma: no cover - guarded by callers
            return Outcome.fail(FailureReason.HAND_EMPTY, "nothing to drop")
        thing = bodies.thing_of(held)
        robot.release()
        self._touch(thing, True)
        # It falls back onto the spot it was lifted from, the way it stood there.
        where, upright = self._picked_from or bodies.pose(thing)
        bodies.teleport(thing, (tuple((where + np.array([0.0, 0.0, 0.01])).tolist()), upright))
        self._parts.clock.step(self._parts.settings.settle_steps)
        self._faults.log.append(f"slip: {thing.name} dropped at {self._parts.clock.time():.1f} s")
        return Outcome.fail(
            FailureReason.SLIPPED, f"{thing.name} slipped out of the hand and fell back"
        )

    def _thing_named(self, body: int | None) -> str | None:
        """Return the name of the object with this body (None for furniture or none)."""
        things = self._parts.bodies.things.values()
        return next((t.name for t in things if body is not None and t.body == body), None)

    def place(self, position: NDArray[np.float64], stand: str | None) -> Outcome:
        """Put the held object down with its centre at position (3,) from stand."""
        bodies = self._parts.bodies
        robot = bodies.robot
        if robot.held is None:
            return Outcome.fail(FailureReason.HAND_EMPTY, "holding nothing to put down")
        if stand is None:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "the base is at no stand")
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            return Outcome.fail(FailureReason.UNKNOWN, f"bad position {position!r}")
        if self.slip_pending:
            return self.drop()
        thing = bodies.thing_of(robot.held)
        cleared = self._parts.placement.cleared(thing.cls.label, position)
        assessment = self._parts.placement.assess(
            thing.cls.label, position, stand, thing.body, guard=not cleared, sidestep=True
        )
        check = assessment.check
        if not check.ok or assessment.reach is None or assessment.pose is None:
            assert check.reason is not None
            return Outcome.fail(
                check.reason,
                f"cannot put {thing.name} down: {check.message}",
                obstacle=self._thing_named(assessment.obstacle),
            )
        centre = np.asarray(assessment.pose[0])
        quat = assessment.pose[1]
        # Re-grip for the planned hand pose (a real hand regrasps between top and side).
        robot.release()
        robot.set_arm(HOME)
        modes = [(assessment.reach.mode, assessment.reach.flip)]
        # Planned again with the load in the hand, so that what it carries is checked
        # along the path that is run (not only along the assessment's).
        reach, carry = self._parts.reacher.plan(
            thing.cls,
            centre,
            quat,
            stand,
            thing.body,
            modes,
            lift=False,
            load=thing.body,
            sidestep=True,
        )
        if not reach.ok or carry is None:
            bodies.teleport(thing, (tuple(centre.tolist()), quat))
            robot.attach(thing.body)
            assert reach.reason is not None
            return Outcome.fail(
                reach.reason, reach.message, obstacle=self._thing_named(reach.obstacle)
            )
        self._step_aside(reach.base)
        at, hand = robot.hand_pose()
        pos, orn = p.multiplyTransforms(at.tolist(), hand, carry[0], carry[1])
        p.resetBasePositionAndOrientation(thing.body, pos, orn, physicsClientId=bodies.client)
        robot.attach(thing.body)
        self._run(reach.approach, carry=True)
        robot.release()
        self._parts.clock.step(self._parts.settings.settle_steps)
        self._run(reach.retreat, carry=False)
        self._step_back(stand, reach.base)
        self._touch(thing, True)
        rest, _ = bodies.pose(thing)
        self._picked_from = None
        observation = self.observation(thing, rest, "putdown")
        drift = float(np.linalg.norm(rest - centre))
        if drift > 0.05:
            return Outcome.fail(
                FailureReason.UNKNOWN,
                f"{thing.name} did not stay where it was put: it moved {drift:.2f} m",
                observations=(observation,),
                position=observation.mean,
            )
        return Outcome.ok(
            f"put {thing.name} down", observations=(observation,), position=observation.mean
        )

    def _step_aside(self, base: StandPose | None) -> None:
        """Move the base to base, the sidestep a reach plan asked for (None: stay)."""
        if base is not None:
            self._move_base(base)

    def _step_back(self, stand: str, base: StandPose | None) -> None:
        """Return the base to its stand after the sidestep to base (None: it never left)."""
        if base is not None:
            self._move_base(self._parts.bodies.pieces[stand].stand)

    def _move_base(self, to: StandPose) -> None:
        """Move the base along the furniture's front, the load along, the travel on the clock."""
        robot = self._parts.bodies.robot
        before = robot.stand
        robot.move_base(to)
        if before is not None:
            step = float(np.linalg.norm(to.position[:2] - before.position[:2]))
            self._parts.clock.travel += step / BASE_SPEED

    def _touch(self, thing: Thing, collide: bool) -> None:
        """Let the arm collide with thing or not (not while it holds or grasps it)."""
        client = self._parts.bodies.client
        arm = self._parts.bodies.robot.arm
        for link in range(-1, p.getNumJoints(arm, physicsClientId=client)):
            p.setCollisionFilterPair(
                arm, thing.body, link, -1, int(collide), physicsClientId=client
            )
