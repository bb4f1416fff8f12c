"""Laying the scene's objects out at random free spots the robot reaches (seeded).

With every door and drawer open, each object goes to its scene position or, by place, to
random spots that its place's stand reaches (a place starts again when the last ones find
no room); objects that later ones made unreachable are moved again; then the doors close
and everything settles, and the clock starts.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import WorldError
from sim.bodies import Thing
from sim.objects import ObjectClass, object_class
from sim.orientation import heading_vectors
from sim.parts import KitchenParts
from sim.robot import MOUNT
from sim.scene import Scene


class ObjectLayout:
    """Puts the kitchen's objects at free, reachable spots in their places."""

    def __init__(self, scene: Scene, parts: KitchenParts) -> None:
        self._scene = scene
        self._parts = parts

    def lay_out(self, rng: np.random.Generator, disturb: Callable[[], None]) -> None:
        """Create and lay out the scene's objects; disturb runs before blocked ones move again."""
        bodies = self._parts.bodies
        for name in bodies.articulated:
            self._parts.articulations.set(name, 1.0)
        by_place: dict[str, list[Thing]] = {}
        for placement in self._scene.objects:
            thing = bodies.make(placement.name, object_class(placement.cls))
            if placement.position is not None:
                check = self._parts.placement.assess(
                    thing.cls.label, np.asarray(placement.position), None, None
                )
                if not check.check.ok or check.pose is None:
                    raise WorldError(
                        f"object {thing.name!r} cannot start at {list(placement.position)}: "
                        f"{check.check.message}; move it in {self._scene.path or 'the scene'}"
                    )
                bodies.teleport(thing, check.pose)
            else:
                assert placement.place is not None
                by_place.setdefault(placement.place, []).append(thing)
        for place, things in by_place.items():
            self._fill(place, things, rng)
        disturb()
        self._unblock(rng)
        for name in bodies.articulated:
            self._parts.articulations.set(name, 0.0)
        self._parts.clock.step(self._parts.settings.initial_settle_steps)
        self._parts.clock.steps = 0  # the episode's clock starts once the kitchen has settled

    def _fill(
        self, place: str, things: list[Thing], rng: np.random.Generator, rounds: int = 20
    ) -> None:
        """Lay things out in place; when the last ones find no room, start the place again."""
        for _ in range(rounds):
            for thing in things:
                self._parts.bodies.teleport(thing, ((0.0, 0.0, -5.0 - thing.body), (0, 0, 0, 1)))
            if all(self.put_somewhere(thing, place, rng, False, 80) for thing in things):
                return
        raise WorldError(
            f"no room in {place} that the robot reaches for {', '.join(t.name for t in things)} "
            f"after {rounds} tries; give some of them another place in "
            f"{self._scene.path or 'the scene'}"
        )

    def _unblock(self, rng: np.random.Generator, rounds: int = 4) -> None:
        """Move objects that later ones made unreachable to new spots in their place.

        Only an object with another one placed later within 0.35 m can have been blocked.
        """
        bodies = self._parts.bodies
        for _ in range(rounds):
            order = list(bodies.things.values())
            positions = {t.name: bodies.pose(t)[0] for t in order}
            blocked = []
            for thing in order:
                later = order[order.index(thing) + 1 :]
                if not any(
                    np.linalg.norm(positions[o.name] - positions[thing.name]) < 0.35 for o in later
                ):
                    continue
                centre, quat = bodies.pose(thing)
                place = self._parts.places.at(centre)
                if place is None:
                    continue
                stand = self._parts.places.piece_of(place).furniture.name
                reach, _ = self._parts.reacher.plan(thing.cls, centre, quat, stand, thing.body)
                if not reach.ok:
                    blocked.append((thing, place))
            if not blocked:
                return
            for thing, place in blocked:
                # Placed again, it is last: nothing placed earlier can block it now.
                del bodies.things[thing.name]
                bodies.things[thing.name] = thing
                # This time it may not keep the hand from any other (no ping-pong).
                self.put_somewhere(thing, place, rng, strict=True, guard=True)
        raise WorldError(
            "cannot lay the objects out so that the robot reaches every one; "
            f"give some of them other places in {self._scene.path or 'the scene'}"
        )

    def _sample_in(
        self, place: str, cls: ObjectClass, rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """Return a random candidate centre in place, a margin in from its sides."""
        box = self._parts.places.boxes()[place]
        margin = 0.5 * max(cls.footprint) + 0.01
        lo = box.lo + np.array([margin, margin, 0.0])
        hi = box.hi - np.array([margin, margin, 0.0])
        lo[2], hi[2] = box.lo[2] + cls.half_height + 0.005, box.hi[2] - cls.half_height
        if np.any(hi <= lo):
            return box.centre
        return lo + rng.random(3) * (hi - lo)

    def put_somewhere(
        self,
        thing: Thing,
        place: str,
        rng: np.random.Generator,
        strict: bool,
        attempts: int | None = None,
        guard: bool = False,
    ) -> bool:
        """Move thing to a random free spot in place that its stand reaches; False if none."""
        bodies = self._parts.bodies
        bodies.teleport(thing, ((0.0, 0.0, -5.0 - thing.body), (0, 0, 0, 1)))
        stand = bodies.pieces[self._parts.places.piece_of(place).furniture.name].stand
        heading, _ = heading_vectors(stand.yaw)
        mount = stand.position[:2] + MOUNT[0] * heading[:2]
        for _ in range(attempts or self._parts.settings.layout_attempts):
            candidate = self._sample_in(place, thing.cls, rng)
            if float(np.linalg.norm(candidate[:2] - mount)) > 0.8:
                continue  # beyond the arm: no need to ask the planner
            assessment = self._parts.placement.assess(
                thing.cls.label,
                candidate,
                self._parts.places.piece_of(place).furniture.name,
                thing.body,
                closed_ok=True,
                guard=guard,
                lift=True,
            )
            if not assessment.check.ok or assessment.pose is None:
                continue
            if self._parts.places.at(np.asarray(assessment.pose[0])) != place:
                continue
            bodies.teleport(thing, assessment.pose)
            return True
        if strict:
            raise WorldError(
                f"no free spot in {place} that the robot reaches for {thing.name} after "
                f"{self._parts.settings.layout_attempts} tries; give it another place in "
                f"{self._scene.path or 'the scene'}"
            )
        return False
