"""Reach planning for an object: where the hand holds it, from which sides, and the arm's path.

:func:`grasp_point` says where the hand holds an object; :class:`Reacher` tries the grasp
modes ("front", "top", either way up) from a stand and returns the best :class:`Reach`
and the object's pose in the hand. It leaves the robot as it found it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from groundsym.world import FailureReason
from sim.bodies import Bodies
from sim.bullet import p
from sim.objects import ObjectClass
from sim.orientation import hand_orientation
from sim.orientation import yaw_quaternion as yaw_quat
from sim.robot import Lifted, Reach

#: An object's pose relative to the hand: position (3,) and quaternion.
Carry = tuple[tuple[float, ...], tuple[float, ...]]


def grasp_point(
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


class Reacher:
    """Plans the robot's reach for an object at a pose, among the kitchen's bodies."""

    def __init__(self, bodies: Bodies) -> None:
        self._bodies = bodies

    def modes(self, cls: ObjectClass, centre: NDArray[np.float64]) -> list[str]:
        """Return the grasp modes to try: "front" if side-graspable, "top" if 0.5 m is clear."""
        robot = self._bodies.robot
        ours = {robot.arm, robot.base, robot.held}
        z = centre[2] + cls.half_height + 0.01
        end = centre[2] + cls.half_height + 0.5
        clear = True
        for _ in range(4):  # look past the robot itself: it will move out of the way
            hit = p.rayTest(
                [centre[0], centre[1], z],
                [centre[0], centre[1], end],
                physicsClientId=self._bodies.client,
            )[0]
            if hit[0] < 0:
                break
            if hit[0] not in ours:
                clear = False
                break
            z = hit[3][2] + 0.005
        modes = ["front"] if cls.side_graspable else []
        if clear:
            modes.append("top")
        return modes

    def plan(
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
        carry_out: bool = False,
    ) -> tuple[Reach, Carry | None]:
        """Return the best reach plan for an object at (centre, quat) from stand, and its carry.

        lift plans the lift of a grasped object (a pick); a put-down needs none. With
        carry_out (the robot's own picks), lift, an empty hand and the object's body as
        ignore, the way back home is checked with the object in the hand against the
        other objects (it is put back where it lay afterwards). load is the body carried
        along the path when the hand holds nothing at planning time (a put-down planned
        again after the re-grip): it is checked for collisions, too.
        """
        piece = self._bodies.pieces[stand]
        robot = self._bodies.robot
        held = robot.held if load is None else load
        saved_stand = robot.stand
        saved_joints = robot.arm_joints()
        moved = saved_stand is None or saved_stand.name != stand
        if moved:
            robot.place_base(piece.stand)
        client = self._bodies.client
        # A pick by the robot carries the object home: its rest is restored afterwards.
        lifting = ignore if carry_out and lift and held is None else None
        rest = None
        neighbours: tuple[int, ...] = ()
        if lifting is not None:
            rest = (
                p.getBasePositionAndOrientation(lifting, physicsClientId=client),
                p.getBaseVelocity(lifting, physicsClientId=client),
            )
            neighbours = tuple(
                t.body for t in self._bodies.things.values() if t.body != lifting
            ) + tuple(extra)
        obstacles = self._bodies.obstacles(*(b for b in (ignore, held) if b is not None)) + list(
            extra
        )
        failure: Reach | None = None
        try:
            options = (
                [(m, f) for m in self.modes(cls, centre) for f in (False, True)]
                if modes is None
                else list(modes)
            )
            for mode, flip in options:
                g = grasp_point(cls, centre, quat, mode, piece.stand.yaw)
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
                    None if lifting is None else Lifted(lifting, carry_t, neighbours),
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
            if lifting is not None and rest is not None:
                (at, orn), (linear, angular) = rest
                p.resetBasePositionAndOrientation(lifting, at, orn, physicsClientId=client)
                p.resetBaseVelocity(lifting, linear, angular, physicsClientId=client)
        if failure is None:
            failure = Reach(
                False,
                reason=FailureReason.UNREACHABLE,
                message="no way to grasp it there (flat, with something above it)",
            )
        return failure, None
