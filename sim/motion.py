"""Running the arm along a planned path while the physics steps."""

from __future__ import annotations

from collections.abc import Sequence

from sim.clock import Clock
from sim.robot import Robot, Waypoint


def run(robot: Robot, clock: Clock, path: Sequence[Waypoint], carry: bool, steps: int) -> None:
    """Set the arm to each waypoint in turn, steps physics steps each, the load along if carry."""
    for way in path:
        robot.set_arm(way.joints)
        if carry and robot.held is not None and robot.grasp is not None:
            robot.carry(robot.held, robot.grasp)
        clock.step(steps)
