"""Fault injection in the kitchen: the faults of :class:`sim.faults.FaultSettings`, fired seeded.

Before the episode some objects go missing from their places and clutter is put out;
after each action an object may be displaced and a door behind the robot closed; a pick
draws whether its load will slip. Every draw comes from one generator, in that order;
the detector's misses draw from a second one of their own (so a miss rate leaves every
other fault as it was). Every fault that fires is written to :attr:`FaultInjector.log`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import WorldError
from sim.articulation import Articulations
from sim.bodies import Bodies
from sim.clock import Clock
from sim.faults import FaultSettings
from sim.layout import ObjectLayout
from sim.objects import OBJECT_CLASSES
from sim.places import Places
from sim.scene import Scene


class FaultInjector:
    """Fires the faults of its settings in a kitchen, drawing from rng."""

    def __init__(
        self,
        settings: FaultSettings,
        rng: np.random.Generator,
        miss_rng: np.random.Generator,
        scene: Scene,
        bodies: Bodies,
        places: Places,
        articulations: Articulations,
        layout: ObjectLayout,
        clock: Clock,
    ) -> None:
        self.settings = settings
        self.log: list[str] = []
        self._rng = rng
        self._miss_rng = miss_rng
        self._scene = scene
        self._bodies = bodies
        self._places = places
        self._articulations = articulations
        self._layout = layout
        self._clock = clock

    def slips(self) -> bool:
        """Return whether the load just picked will slip (one draw per pick)."""
        return bool(self._rng.random() < self.settings.slip)

    def misses(self, names: list[str]) -> set[str]:
        """Return which of the detected objects (names, in order) the detector misses this time.

        One draw per object from the miss generator, whatever the rate.
        """
        draws = self._miss_rng.random(len(names))
        missed = {n for n, u in zip(names, draws, strict=True) if u < self.settings.miss}
        for name in sorted(missed):
            self.log.append(f"miss: {name} not detected at {self._clock.time():.1f} s")
        return missed

    def before_episode(self) -> None:
        """Move missing objects to other places and put the clutter out."""
        rng = self._rng
        faults = self.settings
        bodies = self._bodies
        for thing in list(bodies.things.values()):
            if rng.random() < faults.missing:
                home = self._places.at(bodies.pose(thing)[0])
                others = [pl for pl in self._scene.places() if pl != home]
                for index in rng.permutation(len(others)):
                    if self._layout.put_somewhere(thing, others[int(index)], rng, False, 60):
                        self.log.append(f"missing: {thing.name} moved to {others[int(index)]}")
                        break
        if faults.clutter:
            counts: dict[str, int] = {}
            for t in bodies.things.values():
                counts[t.cls.label] = counts.get(t.cls.label, 0) + 1
            labels = sorted(OBJECT_CLASSES)
            placed = 0
            while placed < faults.clutter:
                label = labels[int(rng.integers(len(labels)))]
                counts[label] = counts.get(label, 0) + 1
                name = f"{label}-{counts[label]}"
                while name in bodies.things:
                    counts[label] += 1
                    name = f"{label}-{counts[label]}"
                thing = bodies.make(name, OBJECT_CLASSES[label])
                if not self._layout.put_somewhere(thing, faults.clutter_place, rng, strict=False):
                    raise WorldError(
                        f"cannot fit {faults.clutter} clutter objects on "
                        f"{faults.clutter_place}; ask for fewer"
                    )
                self.log.append(f"clutter: {name} on {faults.clutter_place}")
                placed += 1

    def after_action(self, stand: str | None) -> None:
        """Maybe displace an object and close a door or drawer other than the one at stand."""
        rng = self._rng
        displace, door = rng.random(), rng.random()
        if displace < self.settings.displace:
            self._displace()
        if door < self.settings.door:
            articulations = self._articulations
            candidates = [
                n
                for n, piece in self._bodies.articulated.items()
                if articulations.is_open(n) and piece.furniture.name != stand
            ]
            if candidates:
                name = candidates[int(rng.integers(len(candidates)))]
                articulations.set(name, 0.0, steps=1)
                self.log.append(f"door: {name} closed at {self._clock.time():.1f} s")

    def _shut_in(self, point: NDArray[np.float64]) -> bool:
        """Return True when point lies in a place behind a closed door or drawer."""
        place = self._places.at(point)
        articulation = None if place is None else self._places.articulation_of(place)
        return articulation is not None and not self._articulations.is_open(articulation)

    def _displace(self) -> None:
        """Move one object the robot does not hold to a free spot on another open place.

        The person takes it from where it can be seen: never from behind a closed door
        or drawer (nobody opens the fridge to move the milk to the shelf and shuts it
        again; no robot could notice that before opening the fridge itself).
        """
        rng = self._rng
        bodies = self._bodies
        places = self._places
        movable = [
            t
            for t in bodies.things.values()
            if t.body != bodies.robot.held and not self._shut_in(bodies.pose(t)[0])
        ]
        if not movable:
            return
        thing = movable[int(rng.integers(len(movable)))]
        home = places.at(bodies.pose(thing)[0])
        targets = [
            pl
            for pl in self._scene.places()
            if pl != home
            and (
                places.articulation_of(pl) is None
                or self._articulations.is_open(places.articulation_of(pl) or "")
            )
        ]
        if not targets:
            return
        before = bodies.pose(thing)
        for index in rng.permutation(len(targets)):
            target = targets[int(index)]
            if self._layout.put_somewhere(
                thing, target, rng, strict=False, attempts=60, guard=True
            ):
                self._clock.step(6)
                self.log.append(
                    f"displace: {thing.name} moved to {target} at {self._clock.time():.1f} s"
                )
                return
        bodies.teleport(thing, before)
