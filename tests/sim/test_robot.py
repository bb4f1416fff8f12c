"""The mobile Panda: hand orientations, IK reachability, collision checks, planned reaches."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from groundsym.world import FailureReason, StandPose
from sim.bullet import connect, disconnect, p
from sim.orientation import hand_orientation, quaternion_of
from sim.robot import HOME, MOUNT, READY, Robot, RobotSettings


def _axes(quat: tuple[float, float, float, float]) -> np.ndarray:
    return np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)


def test_quaternion_of_inverts_pybullet() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        quat = p.getQuaternionFromEuler(rng.uniform(-math.pi, math.pi, 3).tolist())
        back = quaternion_of(_axes(quat))
        assert abs(abs(float(np.dot(back, quat))) - 1.0) < 1e-9


def test_hand_orientations_point_the_hand_where_the_grasp_comes_from() -> None:
    yaw = math.pi / 2  # the base faces +y
    top = _axes(hand_orientation(yaw, "top"))
    assert np.allclose(top[:, 2], [0, 0, -1]) and np.allclose(top[:, 1], [-1, 0, 0])
    rim = _axes(hand_orientation(yaw, "top", "y"))
    assert np.allclose(rim[:, 1], [0, 1, 0])  # fingers close towards the robot
    front = _axes(hand_orientation(yaw, "front"))
    assert np.allclose(front[:, 2], [0, 1, 0])
    flipped = _axes(hand_orientation(yaw, "front", flip=True))
    assert np.allclose(flipped[:, 1], -front[:, 1]) and np.allclose(flipped[:, 2], front[:, 2])


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="IK tolerances must be positive"):
        RobotSettings(position_tolerance=0.0)
    with pytest.raises(ValueError, match="ik_iterations and steps_per_waypoint"):
        RobotSettings(ik_iterations=0)


@pytest.fixture(scope="module")
def robot() -> Iterator[Robot]:
    client = connect()
    try:
        arm = Robot(client)
        arm.place_base(StandPose("here", np.zeros(3), math.pi / 2))
        yield arm
    finally:
        disconnect(client)


@pytest.mark.physics
def test_ik_reaches_a_near_pose_and_refuses_a_far_one(robot: Robot) -> None:
    top = hand_orientation(math.pi / 2, "top")
    near = np.array([0.0, MOUNT[0] + 0.45, 0.9])
    way, error, angle = robot.solve(near, top, READY)
    assert way is not None and error <= 0.01 and angle <= 0.15
    at, _ = robot.hand_pose()
    assert np.linalg.norm(at - near) <= 0.01
    far = np.array([0.0, 1.6, 0.9])
    way, error, _ = robot.solve(far, top, READY)
    assert way is None and error > robot.settings.position_tolerance


@pytest.mark.physics
def test_a_reach_is_planned_and_a_wall_in_the_way_is_a_collision(robot: Robot) -> None:
    c = robot.client
    grasp = np.array([0.0, MOUNT[0] + 0.45, 0.85])
    free = robot.plan(grasp, "top", "x", False, [], front=0.3)
    assert free.ok and free.approach and free.retreat
    assert np.allclose(robot.arm_joints(), HOME)  # planning leaves the arm at home
    wall = p.createMultiBody(
        0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.4, 0.02, 0.4], physicsClientId=c),
        basePosition=[0.0, MOUNT[0] + 0.3, 1.05],
        physicsClientId=c,
    )
    try:
        blocked = robot.plan(grasp, "top", "x", False, [wall], front=0.3)
        assert not blocked.ok and blocked.reason == FailureReason.COLLISION
        assert robot.collision([wall]) is None  # at home the arm is clear of it
    finally:
        p.removeBody(wall, physicsClientId=c)


@pytest.mark.physics
def test_a_grasp_beyond_the_arm_is_refused_without_ik(robot: Robot) -> None:
    reach = robot.plan(np.array([0.0, 2.5, 0.9]), "front", "x", False, [], front=0.3)
    assert reach.reason == FailureReason.UNREACHABLE
    assert "beyond the arm's 0.95 m" in reach.message
