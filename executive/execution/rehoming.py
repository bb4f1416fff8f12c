"""Re-homing: a stow-away item whose putdown found no room at its home gets another home.

After ``full_after`` putdowns of an item that found no room at one place (no pose
sampled, or every pose refused at the place), a backend that is
:class:`~executive.execution.backend.Rehoming` is asked for the item's other homes; the
goal moves to the most likely one where a pose can be sampled now, by the map and the
robot's belief (a home that is full without the robot knowing it is found out there,
and left in turn). When none has room, a neighbour at the full place that has another
home with room goes there first, and the item's goal waits for it (see
:meth:`Rehomer.make_room_at`). An object the pick skill set down on another place to
clear the way to an item is put back where it came from once the item is gone
(:meth:`Rehomer.return_set_aside`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from groundsym.pddl.plan import Goal

from .. import skills
from ..episode import EpisodeLog
from ..signature import KitchenSignature
from ..skills import SkillContext, SkillKind, SkillMap, room_for
from ..world_memory import WorldMemory, class_of
from .backend import Rehoming, TaskBackend
from .monitor import goals_unmet
from .senses import Senses
from .settings import ExecutiveSettings
from .state import EpisodeState

Homes = Callable[[str | Sequence[Goal], str, Sequence[str], WorldMemory], list[tuple[str, str]]]


@dataclass(slots=True)
class Rehomer:
    """The re-homing policy of an episode, acting in the world through the senses and skills."""

    memory: WorldMemory
    senses: Senses
    skills: SkillMap
    settings: ExecutiveSettings
    rng: np.random.Generator
    names: KitchenSignature
    say: Callable[[str], None]

    @property
    def log(self) -> EpisodeLog:
        """Return the episode log the senses write to."""
        return self.senses.log

    def _context(self) -> SkillContext:
        world = self.senses.world
        return SkillContext(world, self.memory, self.rng, self.settings.place_attempts)

    def rehome(
        self, backend: TaskBackend, task: str | Sequence[Goal], state: EpisodeState
    ) -> tuple[Goal, ...] | None:
        """Return the goals with a new home for an item whose putdown found no room, or None.

        Counts the putdowns that found no pose per (item, place); at
        ``settings.full_after`` of them, a backend with ``homes`` is asked for the
        item's other places (every place already found full is left out), and the goal
        moves to the most likely one where a pose for the item can be sampled now (that
        pose is kept for the next putdown there, which tries it first). When the new
        home is closed, the item, still in the hand, is first put back where it was
        picked up from, so the new plan starts with the hand free (not parking it
        somewhere at random to open the door). A putdown that found no room at a place
        that is no goal of the item (a set-down on the way, with any backend) puts the
        held item back where it was picked up from instead, and no goal moves. When an
        object believed at the full place has an unmet goal elsewhere, the item's goal
        waits for that one (``state.deferred``; a ``wait`` record in the log), the item
        goes back where it was picked up from, and no goal moves. Before the item gets
        another home, an object out of place at the full place is sent home
        (:meth:`_send_misplaced_home`).
        """
        failed, state.failed = state.failed, None
        if failed is None:
            return None
        item, place = failed
        old = Goal((self.names.at, item, place))
        if old not in state.goals:
            # A set-down on the way (to free the hand for a door) found no room: the
            # item goes back where it was picked up from, and the plan starts again
            # with the hand free, not with the same set-down.
            self.put_back(self._context(), item)
            return None
        leaving = self._leaving(item, place, state.goals)
        if leaving is not None:
            # Something at the full place has a goal elsewhere: the item waits for it
            # (back where it was picked up from, the hand free) instead of moving home.
            state.deferred[old] = leaving
            self.log.add(
                "wait",
                object=item,
                place=place,
                goal=str(leaving),
                text=f"{item} waits for {leaving.fact[1]} to leave {place}: {place} has no room",
                time=self.senses.world.time(),
            )
            self.put_back(self._context(), item)
            return None
        if not isinstance(backend, Rehoming):
            return None
        homes = backend.homes
        full, goals = state.full, state.goals
        full[failed] = full.get(failed, 0) + 1
        aside = state.put_backs.pop(old, None)
        if aside is not None and old in goals:
            # Putting a set-aside object back is no goal of the task: with no room at its
            # place, it stays where it was set aside.
            self._log_set_aside(
                item, aside, None, f"{item} stays at {aside}: {place} has no room for it"
            )
            new = Goal((self.names.at, item, aside))
            return tuple(new if g == old else g for g in goals)
        if full[failed] < self.settings.full_after:
            return None
        ctx = self._context()
        misplaced = self._send_misplaced_home(ctx, task, state, item, place, homes)
        if misplaced is not None:
            return misplaced
        avoid = sorted({p for (i, p), n in full.items() if i == item and n > 0})
        cls = self.memory.objects[item].cls if item in self.memory.objects else class_of(item)
        others = homes(task, item, avoid, self.memory)
        found, tried = self.home_with_room(ctx, item, cls, others)
        for home in tried:
            full[(item, home)] = self.settings.full_after
        if found is not None:
            home, why = found
            text = f"{item} goes to {home} instead of {place}: {place} has no room ({why})"
            if tried:
                text += f"; no room at {', '.join(tried)} either"
            self.log_rehome(item, place, home, text)
            if not self.memory.accessible(home):
                self.put_back(ctx, item)  # the plan must open the home: hands free first
            new = Goal((self.names.at, item, home))
            return tuple(new if g == old else g for g in goals)
        if not others and len(avoid) <= 1:
            return None  # the task's goals are fixed: no other home was ever given
        self.log.add(
            "rehome",
            object=item,
            old=place,
            new=None,
            text=f"no other home of {item} has room"
            + (f" (tried {', '.join(tried)})" if tried else ""),
            time=self.senses.world.time(),
        )
        return self.make_room_at(ctx, task, state, item, place, homes)

    def _send_misplaced_home(
        self,
        ctx: SkillContext,
        task: str | Sequence[Goal],
        state: EpisodeState,
        item: str,
        place: str,
        homes: Homes,
    ) -> tuple[Goal, ...] | None:
        """Return the goals with a misplaced object at the full place sent home, or None.

        An object seen at the full place that the task has no goal for, whose own home
        (the most likely by memory and the knowledge base, :meth:`Rehoming.homes`) is
        another place with room now, is out of place there (the bread a person put in
        the drawer): it gets the goal of going home, the item goes back where it was
        picked up from and its goal waits for that one, before the item is given
        another home. None when no such object is there.
        """
        at, goals = self.names.at, state.goals
        with_goal = {g.fact[1] for g in goals if g.positive and g.fact[0] == at}
        for other, entry in sorted(self.memory.objects.items()):
            if other == item or other in with_goal or entry.position is None:
                continue
            if self.memory.place_of(other) != place or not self.memory.confirmed(other):
                continue
            ranked = homes(task, other, [], self.memory)
            if not ranked or ranked[0][0] == place:
                continue  # at home there, or no home known
            found, _ = self.home_with_room(ctx, other, entry.cls, ranked[:1])
            if found is None:
                continue
            home, why = found
            new = Goal((at, other, home))
            state.deferred[Goal((at, item, place))] = new
            self.log.add(
                "wait",
                object=item,
                place=place,
                goal=str(new),
                text=f"{item} waits for {other} to go home to {home}: {place} has no room, "
                f"and {other} is out of place there ({why})",
                time=self.senses.world.time(),
            )
            self.say(f"  {other} is out of place at {place}: it goes home to {home} first")
            self.put_back(ctx, item)
            return (*goals, new)
        return None

    def _leaving(self, item: str, place: str, goals: Sequence[Goal]) -> Goal | None:
        """Return the unmet goal of another object believed at place that takes it elsewhere."""
        at = self.names.at
        believed = self.memory.facts(self.names)
        for goal in goals:
            if not goal.positive or goal.fact[0] != at or len(goal.fact) != 3:
                continue
            other, where = goal.fact[1], goal.fact[2]
            if other == item or where == place or self.memory.place_of(other) != place:
                continue
            if goals_unmet(believed, [goal]):
                return goal
        return None

    def home_with_room(
        self, ctx: SkillContext, item: str, cls: str, homes: Sequence[tuple[str, str]]
    ) -> tuple[tuple[str, str] | None, list[str]]:
        """Return the first (home, why) of homes with room for item now, and those without.

        The pose the room check found is kept for item's next putdown there.
        """
        tried: list[str] = []
        for home, why in homes:
            if home not in self.memory.symbol_names():
                continue
            spot = room_for(ctx, item, cls, home)
            if spot is None:
                tried.append(home)
                continue
            self.memory.reserved[item] = (home, spot)
            return (home, why), tried
        return None, tried

    def log_rehome(self, item: str, old: str, new: str, text: str) -> None:
        """Log and say that item's goal moves from old to new."""
        self.log.add(
            "rehome", object=item, old=old, new=new, text=text, time=self.senses.world.time()
        )
        self.say(f"  rehome: {text}")

    def return_set_aside(self, state: EpisodeState) -> tuple[Goal, ...] | None:
        """Return the goals with one more for each object set aside, or None if none was.

        An object the pick skill set down on another place to clear the way to an item
        (:attr:`WorldMemory.set_aside`) goes back to the place it came from: the goal
        ``(at object place)`` is added unless the task has a goal for it already, and it
        waits for the item's own goal (the item must be gone from there first). It is
        no goal of the task: when a putdown there finds no room, :meth:`rehome` moves
        it to where the object was set aside.
        """
        at, goals = self.names.at, state.goals
        goal_of: dict[str, Goal] = {}
        for g in goals:
            if g.positive and g.fact[0] == at:
                goal_of.setdefault(g.fact[1], g)  # the first at-goal of each object
        added: list[Goal] = []
        for other, (place, item) in sorted(self.memory.set_aside.items()):
            del self.memory.set_aside[other]
            if other in goal_of:
                continue
            back = Goal((at, other, place))
            if item in goal_of:
                state.deferred[back] = goal_of[item]
            state.put_backs[back] = self.memory.place_of(other) or place
            added.append(back)
            self._log_set_aside(
                other, place, item, f"{other} goes back to {place} once {item} is gone from there"
            )
        return (*goals, *added) if added else None

    def _log_set_aside(self, obj: str, place: str, item: str | None, text: str) -> None:
        """Log a set-aside object's way back (item: the one it cleared the way to) or its stay."""
        self.log.add(
            "set-aside",
            object=obj,
            place=place,
            item=item,
            text=text,
            time=self.senses.world.time(),
        )

    def active(self, state: EpisodeState) -> tuple[Goal, ...]:
        """Return the goals to plan for now: all but those waiting for a goal not yet met."""
        goals, deferred = state.goals, state.deferred
        believed = self.memory.facts(self.names)
        for goal, waits_for in list(deferred.items()):
            if waits_for not in goals or not goals_unmet(believed, [waits_for]):
                del deferred[goal]
        return tuple(g for g in goals if g not in deferred)

    def make_room_at(
        self,
        ctx: SkillContext,
        task: str | Sequence[Goal],
        state: EpisodeState,
        item: str,
        place: str,
        homes: Homes,
    ) -> tuple[Goal, ...] | None:
        """Return the goals with a neighbour at place sent to its next home, or None.

        When no home of item has room, one of the objects seen at ``place`` (a goal
        object whose goal is there, or one the task has no goal for; nearest the
        region's middle first) that has another home with room goes there instead — its
        goal moves, or is added — freeing room for item, which is first put back where
        it came from; item's goal waits until the neighbour is believed at its new home
        (so the plan moves the neighbour first). None when no neighbour can move.
        """
        at, goals = self.names.at, state.goals
        middle = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
        goal_of = {
            g.fact[1]: g.fact[2]
            for g in goals
            if g.positive and g.fact[0] == at and len(g.fact) == 3
        }
        neighbours = []
        for other, entry in self.memory.objects.items():
            if other == item or entry.position is None or goal_of.get(other, place) != place:
                continue
            if self.memory.place_of(other) != place or not self.memory.confirmed(other):
                continue
            neighbours.append((float(np.linalg.norm(entry.position[:2] - middle[:2])), other))
        for _, other in sorted(neighbours):
            cls = self.memory.objects[other].cls
            found, _ = self.home_with_room(
                ctx, other, cls, homes(task, other, [place], self.memory)
            )
            if found is None:
                continue
            home, why = found
            self.log_rehome(
                other,
                place,
                home,
                f"{other} goes to {home} instead of {place} to make room there for {item} ({why})",
            )
            self.put_back(ctx, item)
            old, new = Goal((at, other, place)), Goal((at, other, home))
            state.deferred[Goal((at, item, place))] = new
            if old not in goals:
                return (*goals, new)
            return tuple(new if g == old else g for g in goals)
        return None

    def put_back(self, ctx: SkillContext, item: str) -> None:
        """Put the held item back where the last pickup of it took it from (if that was a place)."""
        world = self.senses.world
        if world.holding() != item:
            return
        picks = [
            r
            for r in self.log.records
            if r["event"] == "step" and r["action"] in self.skills.skills and r["success"]
        ]
        origin, hand = None, None
        for record in reversed(picks):
            skill = self.skills.get(record["action"])
            args = tuple(record["args"])
            if skill.kind is SkillKind.PICK and skill.arg("item", args) == item:
                origin, hand = skill.arg("location", args), skill.arg("hand", args)
                break
        if origin is None or origin not in self.memory.symbol_names():
            return
        result = skills.place(ctx, item, origin, hand)
        self.senses.sync()
        self.senses.learn(result.observations)
        at = result.outcome.position
        self.senses.look(at if at is not None else np.asarray(self.memory.symbols.get(origin).mean))
        self.log.add(
            "put-back",
            object=item,
            place=origin,
            success=result.success,
            message=result.outcome.message,
            time=world.time(),
        )
