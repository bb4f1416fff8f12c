"""Reach planning for an object: where the hand holds it, from which sides, and the arm's path.

:func:`grasp_point` says where the hand holds an object; :class:`Reacher` tries the grasp
modes ("front", "top", either way up) from a stand and returns the best :class:`Reach`
and the object's pose in the hand. A long thin object (a knife) may also be held
``SLIDE`` m off its grasp point along its length (:func:`slides`), for the robot's own
picks: the end of a knife that lies under a worktop is out of the hand's way, the end
nearer the robot is not. The robot's own picks also try, once every other way failed, a
grasp from the top under less than ``TOP_CLEAR`` m of headroom (a loaf flat under the
cupboard's top) and one from the front near the object's top (``HIGH_GRIP``: the hand's
underside clear of the board's edge), the arm's whole path checked as always. With
sidestep (the robot's own picks and put-downs), a spot the arm cannot reach from the
stand is tried again from the base stepped sideways along the furniture's front
(:meth:`Reacher.sidesteps`): a stand is where the base stops, not a point it is nailed
to, and the ends of a long counter or table are out of the arm's reach from its middle.
The plan names the step (:attr:`sim.robot.Reach.base`). It leaves the robot as it found it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from groundsym.world import FailureReason, StandPose
from sim.bodies import Bodies, Piece
from sim.bullet import p
from sim.objects import ObjectClass
from sim.orientation import hand_orientation, heading_vectors
from sim.orientation import yaw_quaternion as yaw_quat
from sim.robot import Lifted, Reach

#: An object's pose relative to the hand: position (3,) and quaternion.
Carry = tuple[tuple[float, ...], tuple[float, ...]]
#: How far (m) the hand may hold a long thin object off its grasp point, along its length.
SLIDE = 0.04
#: Headroom (m) above an object that lets a grasp from the top be tried at all (the
#: robot's own picks try one under less, last).
TOP_CLEAR = 0.5
#: The robot's own last front grasp holds an object this far (m) below its top.
HIGH_GRIP = 0.02
#: A footprint this many times longer than wide is long and thin (a knife, 0.17 by 0.022 m).
ELONGATED = 4.0
#: A sidestep keeps the base's centre this far (m) in from either end of the furniture's
#: front (half the base's width: the base stays in front of it).
SIDESTEP_INSET = 0.25
#: Sidesteps shorter than this (m) are not tried: the stand itself is as good.
SIDESTEP_MIN = 0.1


def long_axis(cls: ObjectClass, quat: Sequence[float]) -> NDArray[np.float64] | None:
    """Return the unit floor-plane axis (3,) of a long thin object's length, else None.

    Long and thin: a box whose footprint is at least ``ELONGATED`` times longer than
    wide and 4 ``SLIDE`` long or more (a knife), lying flat enough to have a length in
    the floor plane.
    """
    fx, fy = cls.size[0], cls.size[1]
    long_side, short_side = max(fx, fy), min(fx, fy)
    if cls.shape != "box" or long_side < ELONGATED * short_side or long_side < 4 * SLIDE:
        return None
    rotation = np.asarray(p.getMatrixFromQuaternion(list(quat))).reshape(3, 3)
    axis = rotation[:, 0] if fx >= fy else rotation[:, 1]
    axis = np.array([axis[0], axis[1], 0.0])
    norm = float(np.linalg.norm(axis))
    return None if norm < 1e-6 else axis / norm


def slides(
    cls: ObjectClass, quat: Sequence[float], towards: NDArray[np.float64]
) -> list[NDArray[np.float64]]:
    """Return the shifts (3,) of the grasp point to try: none first, then along the length.

    Only a long thin object (:func:`long_axis`) slides, ``SLIDE`` m along its length
    (the fingers stay on it), the way whose end is nearer ``towards`` (the robot) first.
    """
    axis = long_axis(cls, quat)
    none = [np.zeros(3)]
    if axis is None:
        return none
    if float(np.dot(axis[:2], np.asarray(towards, dtype=np.float64)[:2])) < 0:
        axis = -axis
    return [*none, SLIDE * axis, -SLIDE * axis]


def grasp_distance(
    cls: ObjectClass,
    centre: NDArray[np.float64],
    quat: Sequence[float],
    position: NDArray[np.float64],
) -> float:
    """Return how far (m) a hand sent to position is from holding the object at (centre, quat).

    The distance to the centre; for a long thin object (:func:`long_axis`) to the line
    along its length, between the points a finger's width in from either end: fingers
    closing anywhere on a knife's blade or handle hold the knife.
    """
    offset = np.asarray(position, dtype=np.float64) - np.asarray(centre, dtype=np.float64)
    axis = long_axis(cls, quat)
    if axis is None:
        return float(np.linalg.norm(offset))
    half = 0.5 * (max(cls.size[0], cls.size[1]) - min(cls.size[0], cls.size[1]))
    along = float(np.clip(np.dot(offset, axis), -half, half))
    return float(np.linalg.norm(offset - along * axis))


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
        """Return the grasp modes to try: "front" if side-graspable, "top" if TOP_CLEAR is clear."""
        robot = self._bodies.robot
        ours = {robot.arm, robot.base, robot.held}
        z = centre[2] + cls.half_height + 0.01
        end = centre[2] + cls.half_height + TOP_CLEAR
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

    @staticmethod
    def _last_tries(
        cls: ObjectClass,
        centre: NDArray[np.float64],
        quat: Sequence[float],
        yaw: float,
        options: Sequence[tuple[str, bool]],
    ) -> list[tuple[NDArray[np.float64], tuple[str, bool]]]:
        """Return the robot's own last tries: from the top under little headroom, then high.

        A grasp from the top when :meth:`modes` left it out for want of ``TOP_CLEAR``;
        then from the front ``HIGH_GRIP`` m below the object's top instead of at its
        grasp height (a loaf low on a board, the hand's underside at the board's edge).
        """
        tries: list[tuple[NDArray[np.float64], tuple[str, bool]]] = []
        if not any(m == "top" for m, _ in options):
            tries += [(np.zeros(3), ("top", f)) for f in (False, True)]
        if any(m == "front" for m, _ in options):
            low = grasp_point(cls, centre, quat, "front", yaw)[2]
            rise = float(centre[2]) + cls.half_height - HIGH_GRIP - float(low)
            if rise > 0.005:
                tries += [(np.array([0.0, 0.0, rise]), ("front", f)) for f in (False, True)]
        return tries

    def sidesteps(self, piece: Piece, centre: NDArray[np.float64]) -> list[StandPose]:
        """Return the base poses beside piece's stand to reach centre from, best first.

        Along the front, towards centre: the step that puts centre straight ahead of the
        base, then half of it, each kept ``SIDESTEP_INSET`` m in from the front's ends
        and at least ``SIDESTEP_MIN`` m long. None for furniture too narrow to step along.
        """
        stand = piece.stand
        _, left = heading_vectors(stand.yaw)
        bound = 0.5 * float(piece.furniture.size[0]) - SIDESTEP_INSET
        offset = float(np.dot(np.asarray(centre) - stand.position, left))
        step = float(np.clip(offset, -bound, bound)) if bound > 0 else 0.0
        poses = []
        for length in (step, 0.5 * step):
            if abs(length) >= SIDESTEP_MIN:
                poses.append(StandPose(stand.name, stand.position + length * left, stand.yaw))
        return poses

    def _says_more(self, reach: Reach, than: Reach) -> bool:
        """Return whether a failed reach tells more than an earlier one of the same plan.

        A collision says more than out of reach; a collision with an object says more
        than one with the furniture: an object can be moved out of the way.
        """
        things = {t.body for t in self._bodies.things.values()}
        if than.reason == FailureReason.UNREACHABLE:
            return reach.reason == FailureReason.COLLISION
        return (
            reach.reason == FailureReason.COLLISION
            and reach.obstacle in things
            and than.obstacle not in things
        )

    def _base_free(self, held: int | None) -> bool:
        """Return whether the base where it stands now is clear of furniture and objects."""
        robot = self._bodies.robot
        client = self._bodies.client
        others = self._bodies.obstacles(*(() if held is None else (held,)))
        return not any(
            p.getClosestPoints(robot.base, body, -0.005, physicsClientId=client) for body in others
        )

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
        slide: bool = False,
        sidestep: bool = False,
    ) -> tuple[Reach, Carry | None]:
        """Return the best reach plan for an object at (centre, quat) from stand, and its carry.

        lift plans the lift of a grasped object (a pick); a put-down needs none. With
        carry_out (the robot's own picks), lift, an empty hand and the object's body as
        ignore, the way back home is checked with the object in the hand against the
        other objects (it is put back where it lay afterwards). load is the body carried
        along the path when the hand holds nothing at planning time (a put-down planned
        again after the re-grip): it is checked for collisions, too. slide (the robot's
        own picks) also tries the grasp points of :func:`slides` once every mode has
        failed at the object's own grasp point, and then :meth:`_last_tries`. sidestep
        tries all of that again from each of :meth:`sidesteps` (a base clear of
        everything) when the stand itself reaches it no way; the plan's ``base`` then
        names the pose its paths are from.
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
        stepped = False
        try:
            options = (
                [(m, f) for m in self.modes(cls, centre) for f in (False, True)]
                if modes is None
                else list(modes)
            )
            bases = [piece.stand, *(self.sidesteps(piece, centre) if sidestep else [])]
            for base in bases:
                if base is not piece.stand:
                    stepped = True
                    robot.place_base(base)
                    if not self._base_free(held):
                        continue
                towards = np.asarray(base.position, dtype=np.float64) - centre
                shifts = slides(cls, quat, towards) if slide else [np.zeros(3)]
                tries = [(s, o) for s in shifts for o in options]
                if slide and modes is None:
                    tries += self._last_tries(cls, centre, quat, base.yaw, options)
                for shift, (mode, flip) in tries:
                    g = grasp_point(cls, centre, quat, mode, base.yaw) + shift
                    hand = hand_orientation(base.yaw, mode, cls.pinch, flip)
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
                        aside = base is not piece.stand
                        return (replace(reach, base=base) if aside else reach), carry_t
                    if failure is None or self._says_more(reach, failure):
                        failure = reach
        finally:
            if stepped and saved_stand is None:
                robot.place_base(piece.stand)
            if (moved or stepped) and saved_stand is not None:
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
