"""What the robot feels and sees during an episode, and the looks it takes to check its belief.

Proprioception follows the hand; perception updates the world memory (objects, and the
doors and drawers in view);
the executive looks again where goal objects are believed but not confirmed
(:meth:`Senses.verify`), around from every stand (:meth:`Senses.survey`) and at every
goal place at the end (:meth:`Senses.sweep`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from groundsym.observation import Observation
from groundsym.world import Perception, World

from ..episode import EpisodeLog
from ..skills import SkillContext, articulate, perceive, stands_near
from ..world_memory import ELSEWHERE, WorldMemory
from .settings import ExecutiveSettings


def perception_summary(perception: Perception, memory: WorldMemory) -> dict[str, Any]:
    """Return what a perception saw for the log: each object's symbol, and the views taken."""
    seen = {}
    for o in perception.observations:
        seen[o.object] = memory.symbols.locate(np.asarray(o.mean))
    return {"seen": seen, "views": len(perception.views)}


@dataclass(slots=True)
class Senses:
    """The robot's proprioception and perception, kept in the world memory and the log.

    ``learn`` receives the observations of the robot's own actions; ``say`` one line
    per event for a person watching.
    """

    world: World
    memory: WorldMemory
    log: EpisodeLog
    rng: np.random.Generator
    settings: ExecutiveSettings
    learn: Callable[[Sequence[Observation]], None]
    say: Callable[[str], None]

    def sync(self) -> list[str]:
        """Follow the hand (proprioception); return what changed.

        Doors are not felt: their belief follows what the robot sees and does.
        """
        changed = []
        held = self.world.holding()
        hand = self.memory.hands[0]
        if self.memory.held.get(hand) != held:
            old = self.memory.held.get(hand)
            if held is None and old is not None:
                self.memory.released(old, None, self.world.time(), hand)
            elif held is not None:
                self.memory.picked(held, hand)
            changed.append(f"hand holds {held or 'nothing'}")
        return changed

    def look(self, target: np.ndarray | None) -> Perception:
        """Return what the robot sees towards target (ahead when None); the memory follows it."""
        perception, doors = perceive(self.world, self.memory, target)
        if doors:
            self.log.add("doors", seen=dict(sorted(doors.items())), time=self.world.time())
            self.say(
                "    seen "
                + ", ".join(f"{d} {'open' if o else 'closed'}" for d, o in sorted(doors.items()))
            )
        return perception

    def verify(self, pending: Sequence[tuple[str, str]]) -> int:
        """Go and look where goal objects are believed but not confirmed to be; return the looks."""
        ctx = SkillContext(self.world, self.memory, self.rng, self.settings.place_attempts)
        looks = 0
        for name, place in pending:
            if self.memory.place_of(name) != place or self.memory.confirmed_now(name):
                continue
            looks += 1
            opened = None
            if not self.memory.accessible(place):
                opened = articulate(ctx, place, True).outcome
            target = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            stand = stands_near(self.world, target)[0]
            moved = self.world.move_to(stand) if self.world.current_stand() != stand else None
            self.sync()
            perception = self.look(target)
            if self.memory.place_of(name) == place and not self.memory.confirmed_now(name):
                # Looked at the place and did not see it there.
                self.memory.missed(name, place)
            self.log.add(
                "look",
                object=name,
                place=place,
                stand=stand,
                opened=None if opened is None else opened.success,
                moved=None if moved is None else moved.success,
                perceived=perception_summary(perception, self.memory),
                now=self.memory.place_of(name),
                confirmed=self.memory.confirmed_now(name),
                time=self.world.time(),
            )
            self.say(
                f"    look for {name} at {place}: "
                + (
                    "seen"
                    if self.memory.confirmed_now(name)
                    else f"not there, now {self.memory.place_of(name)}"
                )
            )
        return looks

    def survey(self) -> None:
        """Look around from every stand, the current one first (refreshes a stale memory)."""
        here = self.world.current_stand()
        stands = sorted((s.name for s in self.world.stands()), key=lambda n: (n != here, n))
        seen: set[str] = set()
        visited: set[str] = set()
        for stand in stands:
            if self.world.current_stand() != stand and not self.world.move_to(stand).success:
                continue
            visited.add(stand)
            self.sync()
            perception = self.look(None)
            seen |= {o.object for o in perception.observations}
            self.log.add(
                "look",
                stand=stand,
                why="survey",
                perceived=perception_summary(perception, self.memory),
                time=self.world.time(),
            )
        # Whatever was believed at a place looked at from its own stand by a prior alone,
        # and not seen there, is probably elsewhere (a closed door proves nothing). An
        # object with a last known position was judged by each look (was that position
        # really in view?): one hidden behind a nearer object keeps its place.
        for name in list(self.memory.objects):
            place = self.memory.place_of(name)
            if name in seen or place in (None, ELSEWHERE):
                continue  # a spot of its own was judged by what came into view
            if self.memory.objects[name].position is not None:
                continue
            if not self.memory.place_in_view_possible(place):
                continue
            mean = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            if stands_near(self.world, mean)[0] in visited:
                self.memory.missed(name, place)

    def sweep(self, places: Sequence[str]) -> int:
        """Look once more at every visible goal place (what was placed may have been moved).

        Returns the looks taken.
        """
        looks = 0
        for place in places:
            if not self.memory.place_in_view_possible(place):
                continue
            target = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            stand = stands_near(self.world, target)[0]
            if self.world.current_stand() != stand:
                self.world.move_to(stand)
            looks += 1
            self.sync()
            perception = self.look(target)
            self.log.add(
                "look",
                place=place,
                stand=stand,
                perceived=perception_summary(perception, self.memory),
                time=self.world.time(),
            )
        return looks
