"""The robot: a Franka Panda (from pybullet_data) on a kinematic mobile base.

The base is a box that stops at stand poses; the arm is mounted on its top, towards its
front, and a head camera sits on a mast (see :class:`sim.perception.HeadMount`). Reaching
uses PyBullet's inverse kinematics, finished by a damped least-squares refinement within
the joint limits (restarting from a few seeds); a pose whose remaining position or
orientation error exceeds the tolerances is *unreachable*. Arm motions are coarse but not
teleports: a path is a handful of configurations — joint space from the home pose (arm
folded back over the base, out of the camera's view) through a ready pose in front to a
pre-grasp pose, then a straight Cartesian approach — and every configuration is checked
for collisions of the arm, and of the object in its hand, with furniture and objects.

A grasp holds the object by a fixed constraint at the point its class names (the rim of
a plate or bowl, the pot's handle). The hand approaches either from above ("top", where
nothing is above the object) or horizontally from the robot's side ("front", into
cabinets and shelves; not for flat objects, which the hand cannot pinch from the side).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data
from numpy.typing import NDArray

from groundsym.errors import SettingsError
from groundsym.world import FailureReason, StandPose
from sim.bullet import p
from sim.furniture import box, urdf
from sim.orientation import hand_orientation, heading_vectors, rotation_vector, yaw_quaternion

#: Movable joints of the Panda: seven arm joints, then the two fingers.
ARM = (0, 1, 2, 3, 4, 5, 6)
FINGERS = (9, 10)
#: The link whose frame is the grasp point between the finger pads.
GRASP_LINK = 11
#: The tucked arm configuration the robot travels and looks in: folded back over the
#: base, out of the head camera's view and clear of the furniture in front.
HOME = (0.0, -1.57, 0.0, -1.19, 0.0, 3.7, math.pi / 4)
#: The ready poses in front of the base a reach starts from (and ends at): hand low, or
#: high (when something carried at the low one would hit the furniture).
READY = (0.0, -1.76, 0.0, -3.0, 0.0, 1.3, math.pi / 4)
READY_HIGH = (0.0, -1.63, 0.0, -2.54, 0.0, 2.46, math.pi / 4)
#: Extents (m) of the mobile base box; the arm stands on its top.
BASE_SIZE = (0.5, 0.5, 0.45)
#: Speed (m/s) at which base travel is counted on the clock.
BASE_SPEED = 0.5
#: Where the arm's base sits in the base frame (m; x forward).
MOUNT = (0.2, 0.0, BASE_SIZE[2])
LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
_LOWER = np.array(LOWER)
_UPPER = np.array(UPPER)
#: Starting configurations for IK that converge well for each grasp mode.
SEEDS = {
    "front": (
        (0.405, -0.634, -0.401, -2.289, -2.64, 2.983, 0.055),
        (0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785),
        (0.0, -0.3, 0.0, -2.6, 0.0, 2.3, 0.785),
    ),
    "top": ((0.927, -0.67, -0.644, -2.097, -0.383, 1.535, -1.975),),
}


@dataclass(frozen=True, slots=True)
class RobotSettings:
    """Reachability and motion settings (m, rad, physics steps)."""

    position_tolerance: float = 0.01
    orientation_tolerance: float = 0.15
    ik_iterations: int = 40
    clearance: float = 0.003  # penetration (m) tolerated before a contact counts as collision
    joint_waypoints: int = 4  # intermediate checks between home and pre-grasp
    line_waypoints: int = 1  # intermediate IK points on a straight approach
    steps_per_waypoint: int = 3  # physics steps while the arm passes a waypoint
    approach: float = 0.1  # distance of the pre-grasp pose from the grasp (m)
    reach: float = 0.95  # no grasp point farther than this from the shoulder (m)

    def __post_init__(self) -> None:
        if self.position_tolerance <= 0 or self.orientation_tolerance <= 0:
            raise SettingsError("IK tolerances must be positive")
        if min(self.ik_iterations, self.steps_per_waypoint) < 1:
            raise SettingsError("ik_iterations and steps_per_waypoint must be at least 1")
        if min(self.joint_waypoints, self.line_waypoints) < 0 or self.approach <= 0:
            raise SettingsError("waypoint counts must be non-negative and approach positive")


@dataclass(frozen=True, slots=True, eq=False)
class Waypoint:
    """One configuration of a path: arm joints (7,), and the hand pose it puts the hand at."""

    joints: tuple[float, ...]
    position: NDArray[np.float64]
    orientation: tuple[float, float, float, float]


#: How deep (m) an object carried out of a place may graze a neighbour at a waypoint.
KNOCK_DEPTH = 0.01


@dataclass(frozen=True, slots=True)
class Lifted:
    """The object a pick lifts: its body, its pose in the hand frame, the objects near it."""

    body: int
    grasp: tuple[tuple[float, ...], tuple[float, ...]]
    neighbours: tuple[int, ...]


@dataclass(frozen=True, slots=True, eq=False)
class Reach:
    """The plan of a grasp or a put-down: paths to the hand pose and back, or why not.

    ``approach`` runs from the home pose to the grasp, ``retreat`` back to home;
    ``reason`` and ``message`` say why it is impossible when ``ok`` is False.
    """

    ok: bool
    approach: tuple[Waypoint, ...] = ()
    retreat: tuple[Waypoint, ...] = ()
    mode: str = ""
    flip: bool = False
    reason: FailureReason | None = None
    message: str = ""
    obstacle: int | None = None  # the body a collision was found with
    base: StandPose | None = None  # a step to the side of the stand the paths are from


class Robot:
    """The mobile Panda in a physics client: base placement, IK, collision checks, gripper."""

    def __init__(self, client: int, settings: RobotSettings | None = None) -> None:
        self.client = client
        self.settings = settings or RobotSettings()
        c = client
        bx, by, bz = (s / 2 for s in BASE_SIZE)
        body = (0.25, 0.27, 0.30, 1.0)
        parts = (
            box((-bx, -by, 0.0), (bx, by, 2 * bz), body),
            # mast and camera head are for pictures only: they do not collide
            # (the head sits just behind the camera's eye, see sim.perception.HeadMount)
            box((-0.19, -0.02, 2 * bz), (-0.15, 0.02, 1.47), (0.6, 0.6, 0.62, 1.0), False),
            box((-0.17, -0.06, 1.47), (-0.11, 0.06, 1.53), (0.1, 0.1, 0.12, 1.0), False),
        )
        with tempfile.TemporaryDirectory(prefix="groundsym-robot-") as tmp:
            path = Path(tmp) / "base.urdf"
            path.write_text(urdf("base", parts), encoding="utf-8")
            self.base = p.loadURDF(str(path), useFixedBase=True, physicsClientId=c)
            # The Panda of pybullet_data, drawn with its collision meshes: the visual
            # meshes have ~50× the triangles and would take most of each camera frame.
            panda = Path(pybullet_data.getDataPath()) / "franka_panda"
            text = (panda / "panda.urdf").read_text(encoding="utf-8")
            text = text.replace("package://meshes/visual/", f"{panda}/meshes/collision/")
            text = text.replace("package://meshes/collision/", f"{panda}/meshes/collision/")
            arm = Path(tmp) / "panda.urdf"
            arm.write_text(text, encoding="utf-8")
            self.arm = p.loadURDF(
                str(arm),
                useFixedBase=True,
                flags=p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES,
                physicsClientId=c,
            )
        for link in range(-1, p.getNumJoints(self.arm, physicsClientId=c)):
            p.setCollisionFilterPair(self.arm, self.base, link, -1, 0, physicsClientId=c)
        self.stand: StandPose | None = None
        self.held: int | None = None
        #: Names of bodies for messages (body id -> name), filled in by the kitchen.
        self.names: dict[int, str] = {}
        self._constraint: int | None = None
        self._grasp: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        self.set_arm(HOME)
        self.set_fingers(0.04)

    # ------------------------------------------------------------------ state
    def place_base(self, stand: StandPose) -> None:
        """Put the base at a stand pose (the arm keeps its joint angles)."""
        heading, left = heading_vectors(stand.yaw)
        position = np.asarray(stand.position, dtype=np.float64)
        quat = yaw_quaternion(stand.yaw)
        p.resetBasePositionAndOrientation(
            self.base, position.tolist(), quat, physicsClientId=self.client
        )
        mount = position + MOUNT[0] * heading + MOUNT[1] * left + np.array([0, 0, MOUNT[2]])
        p.resetBasePositionAndOrientation(
            self.arm, mount.tolist(), quat, physicsClientId=self.client
        )
        self.stand = stand

    def move_base(self, stand: StandPose) -> None:
        """Put the base at a stand pose, and what the hand holds along with it."""
        self.place_base(stand)
        if self.held is not None and self.grasp is not None:
            self.carry(self.held, self.grasp)

    def set_arm(self, joints: Sequence[float]) -> None:
        """Set the arm's seven joints (rad) and hold them there."""
        p.resetJointStatesMultiDof(
            self.arm, ARM, [[float(q)] for q in joints], physicsClientId=self.client
        )
        p.setJointMotorControlArray(
            self.arm,
            ARM,
            p.POSITION_CONTROL,
            targetPositions=list(joints),
            forces=[300.0] * 7,
            physicsClientId=self.client,
        )

    def arm_joints(self) -> tuple[float, ...]:
        """Return the arm's seven joint angles (rad)."""
        states = p.getJointStates(self.arm, ARM, physicsClientId=self.client)
        return tuple(float(s[0]) for s in states)

    def set_fingers(self, opening: float) -> None:
        """Set each finger's travel (m, 0–0.04) and hold it."""
        opening = min(max(opening, 0.0), 0.04)
        for j in FINGERS:
            p.resetJointState(self.arm, j, opening, physicsClientId=self.client)
        p.setJointMotorControlArray(
            self.arm,
            FINGERS,
            p.POSITION_CONTROL,
            targetPositions=[opening, opening],
            forces=[40.0, 40.0],
            physicsClientId=self.client,
        )

    def hand_pose(self) -> tuple[NDArray[np.float64], tuple[float, float, float, float]]:
        """Return the grasp point's position (3,) and orientation (x, y, z, w)."""
        state = p.getLinkState(
            self.arm, GRASP_LINK, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.asarray(state[4], dtype=np.float64), tuple(state[5])

    # ------------------------------------------------------------------ reaching
    def solve(
        self,
        position: NDArray[np.float64],
        orientation: tuple[float, float, float, float],
        seed: Sequence[float] | None = None,
        extra_seeds: Sequence[Sequence[float]] = (),
    ) -> tuple[Waypoint | None, float, float]:
        """Return (waypoint or None, position error m, orientation error rad) of an IK solve.

        PyBullet's IK proposes a solution from seed (default: the current joints); a
        damped least-squares refinement within the joint limits finishes it, restarting
        from extra_seeds when it stalls. The arm is left at the best solution; None when
        an error still exceeds its tolerance.
        """
        s = self.settings
        start = tuple(seed if seed is not None else self.arm_joints())
        self.set_arm(start)
        solution = p.calculateInverseKinematics(
            self.arm,
            GRASP_LINK,
            [float(v) for v in position],
            orientation,
            maxNumIterations=100,
            residualThreshold=1e-5,
            physicsClientId=self.client,
        )
        guess = np.clip(np.asarray(solution[:7], dtype=np.float64), _LOWER, _UPPER)
        self.set_arm(tuple(guess.tolist()))
        at, quat = self.hand_pose()
        error = float(np.linalg.norm(at - position))
        angle = 2.0 * math.acos(min(1.0, abs(float(np.dot(quat, orientation)))))
        if error <= s.position_tolerance / 3 and angle <= s.orientation_tolerance / 3:
            way = Waypoint(
                tuple(guess.tolist()), np.asarray(position, dtype=np.float64), orientation
            )
            return way, error, angle
        best: tuple[float, NDArray[np.float64], float, float] | None = None
        for first in (guess, *(np.asarray(q, dtype=np.float64) for q in (start, *extra_seeds))):
            joints, error, angle = self._refine(position, orientation, first)
            score = error / s.position_tolerance + angle / s.orientation_tolerance
            if best is None or score < best[0]:
                best = (score, joints, error, angle)
            if error <= s.position_tolerance and angle <= s.orientation_tolerance:
                break
        assert best is not None
        _, joints, error, angle = best
        self.set_arm(tuple(joints.tolist()))
        if error > s.position_tolerance or angle > s.orientation_tolerance:
            return None, error, angle
        way = Waypoint(tuple(joints.tolist()), np.asarray(position, dtype=np.float64), orientation)
        return way, error, angle

    def _refine(
        self,
        position: NDArray[np.float64],
        orientation: tuple[float, float, float, float],
        joints: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], float, float]:
        """Return (joints, position error, orientation error) after damped least squares."""
        c = self.client
        target_rotation = np.asarray(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        _, base_quat = p.getBasePositionAndOrientation(self.arm, physicsClientId=c)
        base_rotation = np.asarray(p.getMatrixFromQuaternion(base_quat)).reshape(3, 3)
        q = np.clip(joints, _LOWER, _UPPER)
        error = angle = math.inf
        fingers = [p.getJointState(self.arm, j, physicsClientId=c)[0] for j in FINGERS]
        for iteration in range(self.settings.ik_iterations):
            p.resetJointStatesMultiDof(self.arm, ARM, [[float(v)] for v in q], physicsClientId=c)
            state = p.getLinkState(
                self.arm, GRASP_LINK, computeForwardKinematics=True, physicsClientId=c
            )
            at = np.asarray(state[4])
            rotation = np.asarray(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            linear = position - at
            rotvec = rotation_vector(target_rotation @ rotation.T)
            error, angle = float(np.linalg.norm(linear)), float(np.linalg.norm(rotvec))
            if error < 0.001 and angle < 0.01:
                break
            if iteration == 12 and (error > 0.05 or angle > 0.5):
                break  # stalled far away: another seed is the better bet
            jl, ja = p.calculateJacobian(
                self.arm,
                GRASP_LINK,
                [0.0, 0.0, 0.0],
                [*q.tolist(), *fingers],
                [0.0] * 9,
                [0.0] * 9,
                physicsClientId=c,
            )
            # PyBullet gives the Jacobian in the arm's base frame.
            jacobian = np.vstack(
                [base_rotation @ np.asarray(jl)[:, :7], 0.5 * base_rotation @ np.asarray(ja)[:, :7]]
            )
            residual = np.concatenate([linear, 0.5 * rotvec])
            step = jacobian.T @ np.linalg.solve(
                jacobian @ jacobian.T + 0.0025 * np.eye(6), residual
            )
            biggest = float(np.abs(step).max())
            if biggest > 0.3:
                step *= 0.3 / biggest
            q = np.clip(q + step, _LOWER, _UPPER)
        return q, error, angle

    def collision(
        self,
        obstacles: Sequence[int],
        held: int | None = None,
    ) -> int | None:
        """Return the first obstacle body the arm (or the held body) penetrates now, or None."""
        limit = -self.settings.clearance
        bodies = [self.arm] if held is None else [self.arm, held]
        for body in bodies:
            hit = self._cut_into(body, sorted(set(obstacles)), limit)
            if hit is not None:
                return hit
        return None

    def _cut_into(self, body: int, others: Sequence[int], limit: float) -> int | None:
        """Return the first of others (in their order) body penetrates deeper than -limit."""
        c = self.client
        lo, hi = _body_aabb(body, c)
        near = {hit[0] for hit in p.getOverlappingObjects(lo, hi, physicsClientId=c) or ()}
        for other in others:
            if other == body or other not in near:
                continue
            if any(pt[8] < limit for pt in p.getClosestPoints(body, other, 0.0, physicsClientId=c)):
                return other
        return None

    def plan(
        self,
        grasp: NDArray[np.float64],
        mode: str,
        pinch: str,
        flip: bool,
        obstacles: Sequence[int],
        front: float,
        held: int | None = None,
        carry: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
        lift: bool = True,
        lifted: Lifted | None = None,
    ) -> Reach:
        """Return the plan to bring the hand to grasp (3,) in mode, checked for collisions.

        front is how far (m, along the heading from the base centre) the furniture's front
        face is: a horizontal approach starts in front of it. When held and carry (the
        object's pose in the hand frame) are given, the held body is moved with the hand
        and checked too. The path is: home → pre-grasp (joint space) → grasp (a straight
        line); the way back lifts the object a little (unless lift is False, as after a
        put-down) and retraces the approach. lifted is the object a pick lifts: its way back
        home is checked with it in the hand against the other objects, so the
        robot does not sweep a wide load such as a plate through its neighbours. The
        most telling poses (pre-grasp, grasp) are checked first, so a refusal is cheap.
        The robot's joints are left at home; the caller puts a lifted body back.
        """
        stand = self.stand
        if stand is None:
            return Reach(
                False, reason=FailureReason.NOT_AT_STAND, message="the base is at no stand"
            )
        s = self.settings
        heading, _ = heading_vectors(stand.yaw)
        mount = stand.position + MOUNT[0] * heading + np.array([0.0, 0.0, MOUNT[2] + 0.333])
        if float(np.linalg.norm(grasp - mount)) > s.reach:
            return _unreachable(
                grasp,
                float(np.linalg.norm(grasp - mount)) - s.reach,
                0.0,
                f"grasp ({mode}), beyond the arm's {s.reach} m,",
            )
        orientation = hand_orientation(stand.yaw, mode, pinch, flip)
        if mode == "top":
            pre = grasp + np.array([0.0, 0.0, s.approach + 0.02])
        else:
            depth = float(np.dot(grasp - stand.position, heading)) - front
            pre = grasp - max(s.approach, depth + 0.08) * heading
        raised = grasp + np.array([0.0, 0.0, 0.025]) if lift else None
        try:
            return self._plan(
                pre, grasp, raised, orientation, obstacles, held, carry, mode, flip, lifted
            )
        finally:
            self.set_arm(HOME)

    def _plan(
        self,
        pre: NDArray[np.float64],
        grasp: NDArray[np.float64],
        lift: NDArray[np.float64] | None,
        orientation: tuple[float, float, float, float],
        obstacles: Sequence[int],
        held: int | None,
        carry: tuple[tuple[float, ...], tuple[float, ...]] | None,
        mode: str,
        flip: bool,
        lifted: Lifted | None = None,
    ) -> Reach:
        s = self.settings

        def check(way: Waypoint, carrying: bool = True) -> Reach | None:
            return self._check(way, obstacles, held if carrying else None, carry)

        first, error, angle = self.solve(pre, orientation, READY, SEEDS[mode])
        if first is None:
            return _unreachable(pre, error, angle, f"pre-grasp ({mode})")
        hit = check(first)
        if hit is not None:
            return hit
        end, error, angle = self.solve(grasp, orientation, first.joints)
        if end is None:
            return _unreachable(grasp, error, angle, f"grasp ({mode})")
        hit = check(end)
        if hit is not None:
            return hit
        line: list[Waypoint] = []
        last = first
        for i in range(1, s.line_waypoints + 1):
            point = pre + i / (s.line_waypoints + 1) * (grasp - pre)
            way, error, angle = self.solve(point, orientation, last.joints)
            if way is None:
                return _unreachable(point, error, angle, f"approach ({mode})")
            hit = check(way)
            if hit is not None:
                return hit
            line.append(way)
            last = way
        raised: Waypoint | None = None
        refusal: Reach | None = None
        for ready in (READY, READY_HIGH):
            # The arm swings out by a low or a high ready pose: the first whose way out
            # (and, carrying a lifted object home, whose way back) is clear.
            hit = None
            swing: list[Waypoint] = []
            for a, b, n in ((HOME, ready, 2), (ready, first.joints, s.joint_waypoints)):
                for i in range(1, n + 2):
                    joints = tuple(u + i / (n + 1) * (v - u) for u, v in zip(a, b, strict=True))
                    way = Waypoint(joints, first.position, orientation)
                    hit = check(way)
                    if hit is not None:
                        break
                    swing.append(way)
                if hit is not None:
                    break
            if hit is not None:
                if refusal is None or lifted is None:
                    refusal = hit  # a knock found on the low swing home is the better reason
                continue
            approach = (*swing, first, *line, end)
            back = (*reversed(line), first, *reversed(swing))
            if lift is None:
                return Reach(True, approach, back, mode, flip)
            if raised is None:
                raised, error, angle = self.solve(lift, orientation, end.joints)
                if raised is None:
                    return _unreachable(lift, error, angle, "lift")
                if held is None:
                    hit = check(raised)
                    if hit is not None:
                        return hit
            retreat = (raised, *back)
            if held is not None:
                # Carrying something out is checked again, pose by pose, with the load.
                for way in retreat:
                    hit = check(way)
                    if hit is not None:
                        return hit
            elif lifted is not None:
                # The object just grasped comes out with the hand, home: checked pose by
                # pose against the other objects (the furniture it slides off is none);
                # a knock on the low swing home is tried again by the high one.
                for way in retreat:
                    hit = self._check_load(way, lifted)
                    if hit is not None:
                        break
                if hit is not None:
                    refusal = hit
                    continue
            return Reach(True, approach, retreat, mode, flip)
        assert refusal is not None
        return refusal

    def _check(
        self,
        way: Waypoint,
        obstacles: Sequence[int],
        held: int | None,
        carry: tuple[tuple[float, ...], tuple[float, ...]] | None,
    ) -> Reach | None:
        self.set_arm(way.joints)
        if held is not None and carry is not None:
            self.carry(held, carry)
        hit = self.collision(obstacles, held)
        if hit is None:
            return None
        return Reach(
            False,
            reason=FailureReason.COLLISION,
            obstacle=hit,
            message=f"the arm would collide with {self.names.get(hit, f'body {hit}')} near "
            f"({way.position[0]:.2f}, {way.position[1]:.2f}, {way.position[2]:.2f})",
        )

    def _check_load(self, way: Waypoint, lifted: Lifted) -> Reach | None:
        """Return a refusal when the lifted object, in the hand at way, cuts into another.

        A graze shallower than KNOCK_DEPTH is let through (the physics nudges the
        neighbour a millimetre); deeper, the neighbour would be shoved across the place.
        """
        self.set_arm(way.joints)
        self.carry(lifted.body, lifted.grasp)
        other = self._cut_into(lifted.body, lifted.neighbours, -KNOCK_DEPTH)
        if other is None:
            return None
        return Reach(
            False,
            reason=FailureReason.COLLISION,
            obstacle=other,
            message=f"the object in the hand would knock {self.names.get(other, f'body {other}')} "
            f"near ({way.position[0]:.2f}, {way.position[1]:.2f}, {way.position[2]:.2f})",
        )

    # ------------------------------------------------------------------ holding
    def carry(self, body: int, grasp: tuple[tuple[float, ...], tuple[float, ...]]) -> None:
        """Move body to where the hand holds it (grasp: its pose in the hand frame)."""
        at, quat = self.hand_pose()
        pos, orn = p.multiplyTransforms(at.tolist(), quat, grasp[0], grasp[1])
        p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def attach(self, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Hold body by a fixed constraint where it is now; return its pose in the hand frame."""
        c = self.client
        at, quat = self.hand_pose()
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
        inv = p.invertTransform(at.tolist(), quat)
        rel = p.multiplyTransforms(inv[0], inv[1], pos, orn)
        self._constraint = p.createConstraint(
            self.arm,
            GRASP_LINK,
            body,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            rel[0],
            [0, 0, 0],
            rel[1],
            [0, 0, 0, 1],
            physicsClientId=c,
        )
        p.changeConstraint(self._constraint, maxForce=500, physicsClientId=c)
        self.held = body
        self._grasp = (tuple(rel[0]), tuple(rel[1]))
        return self._grasp

    @property
    def grasp(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """Return the held body's pose in the hand frame, or None."""
        return self._grasp

    def release(self) -> None:
        """Remove the grasp constraint and open the fingers."""
        if self._constraint is not None:
            p.removeConstraint(self._constraint, physicsClientId=self.client)
        self._constraint = None
        self.held = None
        self._grasp = None
        self.set_fingers(0.04)


def _body_aabb(body: int, client: int) -> tuple[list[float], list[float]]:
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        a, b = p.getAABB(body, link, physicsClientId=client)
        lo = [min(x, y) for x, y in zip(lo, a, strict=True)]
        hi = [max(x, y) for x, y in zip(hi, b, strict=True)]
    return lo, hi


def _unreachable(point: NDArray[np.float64], error: float, angle: float, what: str) -> Reach:
    return Reach(
        False,
        reason=FailureReason.UNREACHABLE,
        message=f"{what} at ({point[0]:.2f}, {point[1]:.2f}, {point[2]:.2f}) is out of reach "
        f"(IK error {error * 100:.1f} cm, {math.degrees(angle):.0f}°)",
    )
