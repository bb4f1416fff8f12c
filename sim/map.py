"""The kitchen's static map: its room and furniture, every door and drawer open, and no objects.

A real robot plans put-downs against the map of the furniture it was given, not against
the true poses of the objects. :class:`KitchenMap` holds that map in a physics client of
its own (headless): the scene's room and furniture with every door and drawer open, and
a robot parked outside the room that moves to a stand only while a reach is planned.
:meth:`KitchenMap.check` is the kitchen's :meth:`groundsym.world.World.check_on_map`: the
same support, clearance and reach checks as the kitchen's own (:class:`sim.placement.Placement`)
on those bodies, so nothing about objects or door states can enter it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from groundsym.world import FailureReason, PlacementCheck, StandPose
from sim.articulation import Articulations
from sim.bodies import Bodies, load_furniture
from sim.bullet import connect, disconnect
from sim.clock import Clock
from sim.placement import Placement
from sim.places import Places
from sim.reach import Reacher
from sim.robot import Robot
from sim.scene import Scene
from sim.settings import KitchenSettings

#: Where the map's robot waits between reaches: far outside any room, so no ray meets it.
PARKED = StandPose("parked", np.array([100.0, 100.0, 0.0]), 0.0)


class KitchenMap:
    """The furniture map of a scene in its own physics client (close it when done)."""

    def __init__(self, scene: Scene, settings: KitchenSettings, assets: Path) -> None:
        self.client = connect(False)
        try:
            folder = assets / "map"
            folder.mkdir(parents=True, exist_ok=True)
            room, pieces = load_furniture(self.client, scene, folder)
            robot = Robot(self.client, settings.robot)
            robot.names.update({pc.body: pc.furniture.name for pc in pieces.values()})
            robot.names[room] = "the wall"
            robot.place_base(PARKED)
            self.bodies = Bodies(self.client, room, pieces, robot)
            self.places = Places(self.bodies)
            clock = Clock(self.client, False)  # the map never steps its physics
            self.articulations = Articulations(self.bodies, self.places, clock, settings)
            for name in self.bodies.articulated:
                self.articulations.set(name, 1.0)
            self._placement = Placement(
                self.bodies, self.places, self.articulations, Reacher(self.bodies), clock
            )
        except BaseException:
            disconnect(self.client)
            raise

    def check(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether the map lets an object of class label rest at position (3,).

        Support below, clearance of the furniture, and a reach from the stand of the
        place the point is in or the nearest other stand, the base stepping sideways
        along its furniture where the stand itself does not reach (the message names
        the stand, and the step).
        """
        point = np.asarray(position, dtype=np.float64)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            return PlacementCheck(
                False, False, False, None, FailureReason.UNKNOWN, f"bad position {position!r}"
            )
        return self._placement.assess(
            label, point, None, None, closed_ok=True, guard=False, sidestep=True
        ).check

    def close(self) -> None:
        """Disconnect the map's physics client."""
        disconnect(self.client)
