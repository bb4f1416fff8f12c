"""The parts of a built kitchen that its concept modules act on together."""

from __future__ import annotations

from dataclasses import dataclass

from sim.articulation import Articulations
from sim.bodies import Bodies
from sim.clock import Clock
from sim.placement import Placement
from sim.places import Places
from sim.reach import Reacher
from sim.settings import KitchenSettings


@dataclass(frozen=True, slots=True)
class KitchenParts:
    """Settings, bodies, places, articulations, reach, placement checks and the clock."""

    settings: KitchenSettings
    bodies: Bodies
    places: Places
    articulations: Articulations
    reacher: Reacher
    placement: Placement
    clock: Clock
