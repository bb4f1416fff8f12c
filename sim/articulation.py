"""Doors and drawers: their joint state, handles and contents, and the robot operating them.

A door or drawer is moved kinematically through :attr:`KitchenSettings.articulation_waypoints`
positions, carrying a drawer's contents along; the robot opens or closes one only from its
own stand with an empty hand, gripping the handle (or pushing an open door at its edge).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from groundsym.world import FailureReason, Outcome
from sim.bodies import Bodies, Piece, Thing, hold_joint
from sim.bullet import p
from sim.clock import Clock
from sim.motion import run
from sim.orientation import hand_orientation
from sim.places import Places
from sim.robot import HOME, Waypoint
from sim.settings import KitchenSettings


class Articulations:
    """The doors and drawers of a kitchen, by name (``fridge-door``, ``drawer``, …)."""

    def __init__(
        self, bodies: Bodies, places: Places, clock: Clock, settings: KitchenSettings
    ) -> None:
        self._bodies = bodies
        self._places = places
        self._clock = clock
        self._settings = settings

    def value(self, name: str) -> float:
        """Return the joint value (rad or m) of a door or drawer."""
        piece = self._bodies.articulated[name]
        return float(p.getJointState(piece.body, 0, physicsClientId=self._bodies.client)[0])

    def is_open(self, name: str) -> bool:
        """Return whether a door or drawer is more than half open."""
        joint = self._bodies.articulated[name].layout.joint
        assert joint is not None
        return self.value(name) > 0.5 * joint.upper

    def handle(self, name: str) -> NDArray[np.float64]:
        """Return the world position (3,) of a door's or drawer's handle."""
        piece = self._bodies.articulated[name]
        assert piece.layout.handle is not None
        state = p.getLinkState(
            piece.body, 0, computeForwardKinematics=True, physicsClientId=self._bodies.client
        )
        return np.asarray(
            p.multiplyTransforms(state[4], state[5], piece.layout.handle, (0, 0, 0, 1))[0]
        )

    def contents(self, name: str) -> list[Thing]:
        """Return the objects inside a drawer (a door carries nothing along)."""
        bodies = self._bodies
        piece = bodies.articulated[name]
        joint = piece.layout.joint
        if joint is None or joint.kind != "prismatic":
            return []
        box = self._places.boxes()[name]
        return [
            t
            for t in bodies.things.values()
            if t.body != bodies.robot.held and box.contains(bodies.pose(t)[0], 0.01)
        ]

    def hold(self, body: int, value: float) -> None:
        """Hold a furniture body's joint at value (the place boxes move with it)."""
        self._places.invalidate()  # a drawer's volume moves with it
        hold_joint(self._bodies.client, body, value)

    def set(self, name: str, fraction: float, steps: int = 0) -> None:
        """Move a door or drawer to fraction (0 closed, 1 open) of its travel, carrying contents."""
        bodies = self._bodies
        piece = bodies.articulated[name]
        joint = piece.layout.joint
        assert joint is not None
        start = self.value(name)
        goal = fraction * joint.upper
        inside = self.contents(name)
        poses = {t.name: bodies.pose(t) for t in inside}
        n = max(1, self._settings.articulation_waypoints if steps else 1)
        axis = piece.to_world(joint.axis) - piece.to_world((0.0, 0.0, 0.0))
        for i in range(1, n + 1):
            value = start + (goal - start) * i / n
            self.hold(piece.body, value)
            for t in inside:
                pos, orn = poses[t.name]
                moved = pos + axis * (value - start)
                p.resetBasePositionAndOrientation(
                    t.body, moved.tolist(), orn, physicsClientId=bodies.client
                )
            if steps:
                self._clock.step(steps)

    def operate(self, name: str, fraction: float, stand: str | None) -> Outcome:
        """Open (fraction 1) or close (0) a door or drawer with the robot at stand."""
        verb = "open" if fraction > 0 else "close"
        articulated = self._bodies.articulated
        if name not in articulated:
            return Outcome.fail(
                FailureReason.NOT_FOUND,
                f"unknown door or drawer {name!r} (known: {', '.join(articulated)})",
            )
        piece = articulated[name]
        if stand != piece.furniture.name:
            return Outcome.fail(
                FailureReason.NOT_AT_STAND,
                f"the robot must stand at {piece.furniture.name} to {verb} {name} "
                f"(it is at {stand})",
            )
        robot = self._bodies.robot
        if robot.held is not None:
            return Outcome.fail(FailureReason.HAND_FULL, f"the hand must be empty to {verb} {name}")
        if self.is_open(name) == (fraction > 0):
            return Outcome.ok(f"{name} is already {'open' if fraction > 0 else 'closed'}")
        way, error = self._grip(piece, name)
        if way is None:
            return Outcome.fail(
                FailureReason.UNREACHABLE,
                f"the handle of {name} is out of reach (IK error {error * 100:.1f} cm)",
            )
        before = self.value(name)
        run(robot, self._clock, [way], False, self._settings.robot.steps_per_waypoint)
        robot.set_arm(HOME)
        self.set(name, fraction, steps=2)
        blocked = self._blocked(piece)
        if blocked:
            self.set(name, before / max(piece.layout.joint.upper, 1e-9), steps=1)  # type: ignore[union-attr]
            return Outcome.fail(FailureReason.COLLISION, f"cannot {verb} {name}: {blocked}")
        return Outcome.ok(f"{verb}ed {name}" if verb == "open" else f"closed {name}")

    def _grip(self, piece: Piece, name: str) -> tuple[Waypoint | None, float]:
        """Return the arm pose that grips the door's or drawer's handle (or pushes the door).

        The hand tries the handle from the front and from above, either way up; a door
        standing open may instead be pushed shut at its free edge.
        """
        robot = self._bodies.robot
        yaw = piece.stand.yaw
        targets = [self.handle(name)]
        joint = piece.layout.joint
        if joint is not None and joint.kind == "revolute" and self.is_open(name):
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
            piece.body, 0, computeForwardKinematics=True, physicsClientId=self._bodies.client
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

    def _blocked(self, piece: Piece) -> str:
        """Return what the moved door or drawer of piece runs into, or ""."""
        bodies = self._bodies
        c = bodies.client
        for body in (bodies.robot.base, bodies.robot.arm):
            if p.getClosestPoints(piece.body, body, -0.005, linkIndexA=0, physicsClientId=c):
                return "the robot is in the way"
        for thing in bodies.things.values():
            if thing.body == bodies.robot.held:
                continue
            if p.getClosestPoints(piece.body, thing.body, -0.005, linkIndexA=0, physicsClientId=c):
                return f"{thing.name} is in the way"
        return ""
