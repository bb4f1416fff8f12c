"""Where the hand may hold an object: the slides of a long thin object along its length."""

from __future__ import annotations

import numpy as np
import pytest

from sim.objects import object_class
from sim.orientation import yaw_quaternion
from sim.reach import SLIDE, grasp_distance, slides


def test_a_knife_slides_along_its_length_nearer_end_first() -> None:
    knife = object_class("knife")  # 0.022 by 0.17 m, long along its own y axis
    towards_robot = np.array([0.0, -1.0, 0.0])  # the robot stands at lower y
    shifts = slides(knife, (0.0, 0.0, 0.0, 1.0), towards_robot)
    assert len(shifts) == 3
    assert np.allclose(shifts[0], 0.0)  # its own grasp point first
    assert np.allclose(shifts[1], [0.0, -SLIDE, 0.0])  # then the end nearer the robot
    assert np.allclose(shifts[2], [0.0, SLIDE, 0.0])


def test_a_turned_knife_slides_along_its_turned_length() -> None:
    knife = object_class("knife")
    quat = yaw_quaternion(np.pi / 2)  # its length now along the world's x axis
    shifts = slides(knife, quat, np.array([1.0, 0.2, 0.0]))
    assert np.allclose(shifts[1], [SLIDE, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("label", ["cup", "plate", "milk", "cereal", "meat", "pot"])
def test_other_objects_are_held_only_at_their_grasp_point(label: str) -> None:
    shifts = slides(object_class(label), (0.0, 0.0, 0.0, 1.0), np.array([0.0, -1.0, 0.0]))
    assert len(shifts) == 1 and np.allclose(shifts[0], 0.0)


def test_a_hand_sent_anywhere_along_a_knife_holds_it() -> None:
    knife = object_class("knife")  # 0.17 m long along its y axis
    centre, quat = np.array([0.2, -0.27, 0.76]), (0.0, 0.0, 0.0, 1.0)
    along = grasp_distance(knife, centre, quat, centre + np.array([0.0, 0.07, 0.0]))
    beside = grasp_distance(knife, centre, quat, centre + np.array([0.03, 0.0, 0.0]))
    past = grasp_distance(knife, centre, quat, centre + np.array([0.0, 0.10, 0.0]))
    assert along == pytest.approx(0.0)  # 7 cm along its length: on the blade
    assert beside == pytest.approx(0.03)
    assert past == pytest.approx(0.10 - 0.074)  # past the point a finger's width in
    cup = object_class("cup")
    off = grasp_distance(cup, centre, quat, centre + np.array([0.0, 0.07, 0.0]))
    assert off == pytest.approx(0.07)
