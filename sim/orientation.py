"""Orientations of the base and the hand: heading vectors, quaternions, grasp orientations.

Quaternions are (x, y, z, w) as PyBullet uses them; yaws are in radians about z.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def heading_vectors(yaw: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the unit heading and left vectors (3,) of a base with yaw (rad)."""
    return (
        np.array([math.cos(yaw), math.sin(yaw), 0.0]),
        np.array([-math.sin(yaw), math.cos(yaw), 0.0]),
    )


def quaternion_of(rotation: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """Return the (x, y, z, w) quaternion of a 3×3 rotation matrix."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = math.sqrt(trace + 1.0) * 2
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = (s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Return the quaternion of a rotation by yaw (rad) about z."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def hand_orientation(
    yaw: float, mode: str, pinch: str = "x", flip: bool = False
) -> tuple[float, float, float, float]:
    """Return the hand orientation of a grasp from a base with yaw: "top" or "front" mode.

    The hand's z axis points along the approach, its y axis along the finger travel:
    sideways to the robot (pinch "x") or, from above only, towards it (pinch "y").
    flip turns the hand half a turn about its approach axis (the same grasp, with the
    wrist on the other side).
    """
    heading, left = heading_vectors(yaw)
    up = np.array([0.0, 0.0, 1.0])
    if mode == "top":
        z = -up
        y = heading if pinch == "y" else left
    else:
        z = heading
        y = left
    if flip:
        y = -y
    x = np.cross(y, z)
    return quaternion_of(np.column_stack([x, y, z]))


def rotation_vector(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the axis × angle (3,) of a 3×3 rotation matrix."""
    cosine = max(-1.0, min(1.0, (float(np.trace(rotation)) - 1.0) / 2.0))
    angle = math.acos(cosine)
    if angle < 1e-9:
        return np.zeros(3)
    if math.sin(angle) < 1e-6:
        _, vectors = np.linalg.eigh((rotation + np.eye(3)) / 2)
        return vectors[:, -1] * angle
    axis = np.array(
        [
            rotation[2, 1] - rotation[1, 2],
            rotation[0, 2] - rotation[2, 0],
            rotation[1, 0] - rotation[0, 1],
        ]
    )
    return axis / (2.0 * math.sin(angle)) * angle
