"""The central executive: plan, dispatch each step as a skill, monitor, replan.

Bottom-up, the world memory becomes a PDDL problem (through the problem generator);
top-down, each plan step becomes a skill in the :class:`~groundsym.world.World`. After
every step the robot looks, the world memory follows what it saw, and the monitor
compares the believed state with the state the plan expects (progressed by
unified-planning's simulator); it also runs the rest of the plan from the believed
state (the look-ahead), so a displaced object is noticed before the robot reaches for
it. A discrepancy regenerates the problem from the world memory and replans, with the
goals fixed when the episode started — except that a stow-away item whose home has no
room left (its putdown found no pose there twice) is given its next most likely home
(:meth:`PddlBackend.homes`; a ``rehome`` record in the log). Replanning is bounded,
and the same discrepancy coming back without any goal gained ends the episode (no
progress), so an episode never loops. An episode that cannot reach its goal ends
with a report of what failed and why. Every pickup and putdown the robot performs is
added to the spatial memory.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from groundsym.errors import ExecutionError
from groundsym.observation import Observation
from groundsym.world import FailureReason, Perception, World

from . import skills
from .episode import EpisodeLog, summary_line
from .monitor import (
    ActionModel,
    Discrepancy,
    Goal,
    PlanStep,
    effect_check,
    fact_text,
    goals_unmet,
    look_ahead,
)
from .skills import (
    KITCHEN_SKILLS,
    SkillContext,
    SkillKind,
    SkillMap,
    articulate,
    room_for,
    run_skill,
    searched_from_here,
    stands_near,
)
from .world_memory import ELSEWHERE, WorldMemory, class_of, memory_prior

#: Failures that happen by chance: coming back is no sign of a dead end (the replan
#: bound still holds).
CHANCE = ("slipped", "grasp-failed")
#: How an episode can end.
STATUSES = (
    "reached",
    "unsolvable",
    "planner-timeout",
    "planner-error",
    "replan-bound",
    "no-progress",
    "step-bound",
)


class EpisodeFailedError(ExecutionError):
    """An episode ended without reaching its goal; ``report`` says what failed and why."""

    def __init__(self, report: EpisodeReport) -> None:
        self.report = report
        super().__init__(report.message)


@dataclass(frozen=True, slots=True)
class ExecutiveSettings:
    """Bounds of an episode.

    ``max_replans`` bounds the replans after the first plan; ``no_progress`` ends the
    episode when the same discrepancy comes back that many times with no goal gained;
    ``max_steps`` bounds the steps dispatched; ``place_attempts`` the putdown samples;
    after ``full_after`` putdowns of one item that found no pose at one place, the
    backend is asked for another home for it (stow-away only); after ``survey_after``
    picks that did not find their item where it was believed, the robot looks around
    from every stand once more (once an episode).
    """

    max_replans: int = 10
    planner_timeout: float = 30.0
    place_attempts: int = 60
    no_progress: int = 3
    max_steps: int = 120
    survey: bool = False  # look at every place once before planning
    full_after: int = 2  # putdowns with no pose at a place before a new home is asked for
    survey_after: int = 2  # picks that found no object before one more look from every stand

    def __post_init__(self) -> None:
        for name in (
            "max_replans",
            "place_attempts",
            "no_progress",
            "max_steps",
            "full_after",
            "survey_after",
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or value < (0 if name == "max_replans" else 1):
                raise ValueError(f"{name} must be a whole number ≥ 1, got {value!r}")
        if not self.planner_timeout > 0:
            raise ValueError(f"planner_timeout must be > 0 s, got {self.planner_timeout!r}")


@dataclass(frozen=True, slots=True)
class Planned:
    """A plan for the believed state: status, steps, the model that progresses it, message."""

    status: str  # "solved", "unsolvable", "timeout", "error"
    steps: tuple[PlanStep, ...] = ()
    model: ActionModel | None = None
    message: str = ""
    seconds: float = 0.0


class TaskBackend(Protocol):
    """What the executive needs from problem generation and planning."""

    def goals(self, task: str | Sequence[Goal], memory: WorldMemory) -> tuple[Goal, ...]:
        """Return the goal literals of a task for the believed state (fixed for the episode)."""
        ...

    def plan(self, memory: WorldMemory, goals: Sequence[Goal], timeout: float) -> Planned:
        """Return a plan from the believed state to the goals."""
        ...


@runtime_checkable
class Rehoming(Protocol):
    """A backend that can give an item another goal place when its own has no room.

    Optional: the executive asks only backends that have ``homes``.
    """

    def homes(
        self, task: str | Sequence[Goal], item: str, full: Sequence[str], memory: WorldMemory
    ) -> list[tuple[str, str]]:
        """Return the item's other goal places, most likely first, as (place, why).

        The full places are left out; an empty list keeps the goal where it is.
        """
        ...


@dataclass(frozen=True, slots=True)
class EpisodeReport:
    """How an episode ended: status, whether the robot believes it reached its goal, why not."""

    task: str
    status: str
    success: bool
    message: str
    goals: tuple[Goal, ...]
    unmet: tuple[Goal, ...]
    steps: int
    replans: int
    plans: int
    discrepancies: tuple[Discrepancy, ...]
    wall: float
    world_time: float
    rehomed: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the report as the ``end`` record of the episode log."""
        return {
            "task": self.task,
            "status": self.status,
            "success": self.success,
            "message": self.message,
            "goals": [fact_text(f, p) for f, p in self.goals],
            "unmet": [fact_text(f, p) for f, p in self.unmet],
            "steps": self.steps,
            "replans": self.replans,
            "plans": self.plans,
            "discrepancies": len(self.discrepancies),
            "rehomed": list(self.rehomed),
            "wall": round(self.wall, 4),
            "world_time": round(self.world_time, 3),
        }

    @property
    def summary(self) -> str:
        """Return the one-line summary of the episode."""
        return summary_line(self.to_json())


def _perception_summary(perception: Perception, memory: WorldMemory) -> dict[str, Any]:
    seen = {}
    for o in perception.observations:
        seen[o.object] = memory.symbols.locate(np.asarray(o.mean))
    return {"seen": seen, "views": len(perception.views)}


@dataclass(slots=True)
class Executive:
    """Runs episodes in a world: plan, dispatch, monitor, replan (see the module docstring).

    ``learn`` receives the robot's own pickup/putdown observations after every step
    (e.g. ``LongTermMemory.add``, which commits them); ``progress`` receives one line
    per event for a person watching.
    """

    world: World
    memory: WorldMemory
    backend: TaskBackend
    skills: SkillMap = KITCHEN_SKILLS
    settings: ExecutiveSettings = field(default_factory=ExecutiveSettings)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    learn: Callable[[Sequence[Observation]], Any] | None = None
    log: EpisodeLog = field(default_factory=EpisodeLog)
    progress: Callable[[str], None] | None = None
    learned: int = 0
    _looks: int = 0
    _failed: tuple[str, str] | None = None  # (item, place) of the last putdown with no pose
    _lost: str | None = None  # the item the last pick did not find where it was believed
    #: goal -> the goal it waits for (an item's, until a neighbour made room for it)
    _deferred: dict[Goal, Goal] = field(default_factory=dict)

    def _say(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text)

    def _sync(self) -> list[str]:
        """Follow the hand and the doors (proprioception); return what changed."""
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
        changed += [
            f"{s} is {'open' if self.memory.open[s] else 'closed'}"
            for s in self.memory.door_states(self.world.articulations())
        ]
        return changed

    def _learn(self, observations: Sequence[Observation]) -> None:
        own = [o for o in observations if o.action in ("pickup", "putdown")]
        if own and self.learn is not None:
            self.learn(own)
            self.learned += len(own)

    def _look(self, target: np.ndarray | None) -> Perception:
        perception = self.world.perceive(target)
        self.memory.perceived(perception, searched_from_here(self.world, self.memory))
        return perception

    def _unconfirmed(self, goals: Sequence[Goal]) -> list[tuple[str, str]]:
        """Return the (object, place) at-goals believed but not seen or placed there."""
        return [
            (f[1], f[2])
            for f, positive in goals
            if positive
            and f[0] == "at"
            and len(f) == 3
            and self.memory.place_of(f[1]) == f[2]
            and not self.memory.confirmed(f[1])
        ]

    def _verify(self, pending: Sequence[tuple[str, str]]) -> None:
        """Go and look where goal objects are believed but not confirmed to be."""
        ctx = SkillContext(self.world, self.memory, self.rng, self.settings.place_attempts)
        for name, place in pending:
            if self.memory.place_of(name) != place or self.memory.confirmed(name):
                continue
            self._looks += 1
            opened = None
            if not self.memory.accessible(place):
                opened = articulate(ctx, place, True).outcome
            target = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            stand = stands_near(self.world, target)[0]
            moved = self.world.move_to(stand) if self.world.current_stand() != stand else None
            self._sync()
            perception = self._look(target)
            if self.memory.place_of(name) == place and not self.memory.confirmed(name):
                # Looked at the place and did not see it there.
                self.memory.missed(name, place)
            self.log.add(
                "look",
                object=name,
                place=place,
                stand=stand,
                opened=None if opened is None else opened.success,
                moved=None if moved is None else moved.success,
                perceived=_perception_summary(perception, self.memory),
                now=self.memory.place_of(name),
                confirmed=self.memory.confirmed(name),
                time=self.world.time(),
            )
            self._say(
                f"    look for {name} at {place}: "
                + (
                    "seen"
                    if self.memory.confirmed(name)
                    else f"not there, now {self.memory.place_of(name)}"
                )
            )

    def _close_extra(self) -> None:
        """Close what the skills opened outside the plan (a drawer no symbol stands for)."""
        for name in sorted(self.memory.opened_extra):
            art = next((a for a in self.world.articulations() if a.name == name), None)
            if art is None or not art.is_open or self.world.holding() is not None:
                continue
            if self.world.current_stand() != art.stand:
                self.world.move_to(art.stand)
            outcome = self.world.close(name)
            self.log.add(
                "close",
                articulation=name,
                success=outcome.success,
                message=outcome.message,
                time=self.world.time(),
            )
            if outcome.success:
                self.memory.opened_extra.discard(name)

    def _survey(self) -> None:
        """Look around from every stand, the current one first (refreshes a stale memory)."""
        here = self.world.current_stand()
        stands = sorted((s.name for s in self.world.stands()), key=lambda n: (n != here, n))
        seen: set[str] = set()
        visited: set[str] = set()
        for stand in stands:
            if self.world.current_stand() != stand and not self.world.move_to(stand).success:
                continue
            visited.add(stand)
            self._sync()
            perception = self._look(None)
            seen |= {o.object for o in perception.observations}
            self.log.add(
                "look",
                stand=stand,
                why="survey",
                perceived=_perception_summary(perception, self.memory),
                time=self.world.time(),
            )
        # Whatever was believed at a place looked at from its own stand, and not seen
        # there, is probably elsewhere (a closed door proves nothing).
        for name in list(self.memory.objects):
            place = self.memory.place_of(name)
            if name in seen or place in (None, ELSEWHERE):
                continue  # a spot of its own was judged by what came into view
            if not self.memory.place_in_view_possible(place):
                continue
            mean = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            if stands_near(self.world, mean)[0] in visited:
                self.memory.missed(name, place)

    def _sweep(self, goals: Sequence[Goal]) -> None:
        """Look once more at every visible goal place (what was placed may have been moved)."""
        places = sorted(
            {f[2] for f, positive in goals if positive and f[0] == "at" and len(f) == 3}
        )
        for place in places:
            if not self.memory.place_in_view_possible(place):
                continue
            target = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
            stand = stands_near(self.world, target)[0]
            if self.world.current_stand() != stand:
                self.world.move_to(stand)
            self._looks += 1
            self._sync()
            perception = self._look(target)
            self.log.add(
                "look",
                place=place,
                stand=stand,
                perceived=_perception_summary(perception, self.memory),
                time=self.world.time(),
            )

    def _target(self, step: PlanStep, position: np.ndarray | None) -> np.ndarray | None:
        if position is not None:
            return position
        skill = self.skills.skills.get(step.action)
        if skill is None:
            return None
        location = skill.arg("location", step.args)
        if location is None or location not in self.memory.symbol_names():
            return None
        return np.asarray(self.memory.symbols.get(location).mean, dtype=np.float64)

    def run(self, task: str | Sequence[Goal], *, name: str | None = None) -> EpisodeReport:
        """Return the report of one episode towards the task's goals (the log is in self.log)."""
        started = time.monotonic()
        t0 = self.world.time()
        first_record = len(self.log.records)
        self._looks = 0
        self._deferred = {}
        label = name or (task if isinstance(task, str) else "goals")

        def steps_so_far() -> int:
            return sum(1 for r in self.log.records[first_record:] if r["event"] == "step")

        self._sync()
        self.memory.door_states(self.world.articulations())
        start = self.log.add("start", task=label, goals=[], memory=self.memory.to_json(), time=t0)
        if self.settings.survey:
            self._survey()
        elif self.world.current_stand() is not None:
            self._look(None)
        goals = self.backend.goals(task, self.memory)
        start["goals"] = [fact_text(f, p) for f, p in goals]
        start["believed"] = self.memory.to_json()
        self._say(f"{label}: {len(goals)} goal(s): " + " ".join(fact_text(f, p) for f, p in goals))
        discrepancies: list[Discrepancy] = []
        seen_signatures: dict[tuple[Any, ...], int] = {}
        best_unmet = len(goals_unmet(self.memory.facts(), goals))
        steps_done = 0
        swept = False
        plans = 0
        replans = 0
        full: dict[tuple[str, str], int] = {}
        searches: dict[str, int] = {}
        resurveyed = False
        status = "reached"
        message = ""

        while True:
            believed = self.memory.facts()
            unmet = goals_unmet(believed, goals)
            if not unmet:
                pending = self._unconfirmed(goals)
                if pending or not swept:
                    if self._looks + steps_done >= self.settings.max_steps:
                        status = "step-bound"
                        message = f"gave up after {steps_done} steps and {self._looks} looks"
                        break
                    if pending:
                        self._verify(pending)
                    else:
                        # A last look at every goal place: a person may have moved things.
                        swept = True
                        self._sweep(goals)
                    continue
                break
            if plans > 0:
                if replans >= self.settings.max_replans:
                    status = "replan-bound"
                    message = f"gave up after {replans} replans (the bound)"
                    break
                replans += 1
                why = discrepancies[-1].describe() if discrepancies else "the goal is not reached"
                self.log.add("replan", replans=replans, why=why, time=self.world.time())
                self._say(f"  replan {replans}: {why}")
            active = self._active(goals)
            planned = self.backend.plan(self.memory, active, self.settings.planner_timeout)
            plans += 1
            self.log.add(
                "plan",
                plan=plans,
                status=planned.status,
                steps=[str(s) for s in planned.steps],
                seconds=round(planned.seconds, 4),
                message=planned.message,
                state=sorted(fact_text(f) for f in believed),
            )
            if planned.status != "solved" or planned.model is None:
                status = {
                    "unsolvable": "unsolvable",
                    "timeout": "planner-timeout",
                }.get(planned.status, "planner-error")
                message = f"no plan from the believed state: {planned.message}"
                break
            self._say(f"  plan {plans}: {len(planned.steps)} steps ({planned.seconds:.2f} s)")
            model = planned.model
            swept = False
            discrepancy = self._execute(planned.steps, model, active, plans)
            steps_done = steps_so_far()
            if discrepancy is None:
                continue
            discrepancies.append(discrepancy)
            self.log.add("discrepancy", plan=plans, **discrepancy.to_json())
            lost, self._lost = self._lost, None
            if lost is not None:
                searches[lost] = searches.get(lost, 0) + 1
                if searches[lost] == self.settings.survey_after and not resurveyed:
                    # Searched in vain where it was believed, twice: it may be at a spot
                    # no symbol stands for. Look around from every stand once more.
                    resurveyed = True
                    self.log.add("resurvey", object=lost, time=self.world.time())
                    self._say(f"  {lost} not found where believed: looking around again")
                    self._survey()
                    seen_signatures.clear()
            moved = self._rehome(task, goals, full)
            if moved is not None:
                goals = moved
                seen_signatures.clear()
                best_unmet = len(goals_unmet(self.memory.facts(), goals)) + 1
            now_unmet = len(goals_unmet(self.memory.facts(), goals))
            if now_unmet < best_unmet:
                best_unmet = now_unmet
                seen_signatures.clear()
            signature = discrepancy.signature()
            if discrepancy.kind == "failure" and discrepancy.message.startswith(CHANCE):
                signature = (*signature, len(discrepancies))  # chance, not a dead end
            seen_signatures[signature] = seen_signatures.get(signature, 0) + 1
            if seen_signatures[signature] >= self.settings.no_progress:
                status = "no-progress"
                message = (
                    f"the same discrepancy came back {seen_signatures[signature]} times "
                    f"with no goal gained ({discrepancy.describe()})"
                )
                break
            if steps_done >= self.settings.max_steps:
                status = "step-bound"
                message = f"gave up after {steps_done} steps (the bound)"
                break

        if status == "reached":
            self._close_extra()
        final = self.memory.facts()
        unconfirmed = {(("at", o, p), True) for o, p in self._unconfirmed(goals)}
        unmet = tuple(g for g in goals if g in unconfirmed) + goals_unmet(final, goals)
        success = status == "reached" and not unmet
        if not success:
            missing = ", ".join(fact_text(f, p) for f, p in unmet) or "none"
            last = ""
            if discrepancies and status != "no-progress":
                last = f"; last discrepancy: {discrepancies[-1].describe()}"
            message = f"goals not reached: {missing}: {message}{last}"
        report = EpisodeReport(
            task=label,
            status=status,
            success=success,
            message=message,
            goals=goals,
            unmet=unmet,
            steps=steps_so_far(),
            replans=replans,
            plans=plans,
            discrepancies=tuple(discrepancies),
            wall=time.monotonic() - started,
            world_time=self.world.time() - t0,
            rehomed=tuple(
                r["text"]
                for r in self.log.records[first_record:]
                if r["event"] == "rehome" and r["new"] is not None
            ),
        )
        self.log.add("end", **report.to_json(), learned=self.learned, memory=self.memory.to_json())
        self._say("  " + report.summary)
        return report

    def _rehome(
        self,
        task: str | Sequence[Goal],
        goals: tuple[Goal, ...],
        full: dict[tuple[str, str], int],
    ) -> tuple[Goal, ...] | None:
        """Return the goals with a new home for an item whose putdown found no room, or None.

        Counts the putdowns that found no pose per (item, place); at
        ``settings.full_after`` of them, a backend with ``homes`` is asked for the
        item's other places (every place already found full is left out), and the goal
        moves to the most likely one where a pose for the item can be sampled now (that
        pose is kept for the next putdown there, which tries it first). When the new
        home is closed, the item, still in the hand, is first put back where it was
        picked up from, so the new plan starts with the hand free (not parking it
        somewhere at random to open the door).
        """
        failed, self._failed = self._failed, None
        if failed is None or not isinstance(self.backend, Rehoming):
            return None
        homes = self.backend.homes
        full[failed] = full.get(failed, 0) + 1
        item, place = failed
        old = (("at", item, place), True)
        if full[failed] < self.settings.full_after or old not in goals:
            return None
        avoid = sorted({p for (i, p), n in full.items() if i == item and n > 0})
        ctx = SkillContext(self.world, self.memory, self.rng, self.settings.place_attempts)
        cls = self.memory.objects[item].cls if item in self.memory.objects else class_of(item)
        others = homes(task, item, avoid, self.memory)
        found, tried = self._home_with_room(ctx, item, cls, others)
        for home in tried:
            full[(item, home)] = self.settings.full_after
        if found is not None:
            home, why = found
            text = f"{item} goes to {home} instead of {place}: {place} has no room ({why})"
            if tried:
                text += f"; no room at {', '.join(tried)} either"
            self._log_rehome(item, place, home, text)
            if not self.memory.accessible(home):
                self._put_back(ctx, item)  # the plan must open the home: hands free first
            new = (("at", item, home), True)
            return tuple(new if g == old else g for g in goals)
        if not others:
            return None  # the task's goals are fixed (or no other place is left)
        self.log.add(
            "rehome",
            object=item,
            old=place,
            new=None,
            text=f"no other home of {item} has room"
            + (f" (tried {', '.join(tried)})" if tried else ""),
            time=self.world.time(),
        )
        return self._make_room_at(ctx, task, goals, item, place, homes)

    def _home_with_room(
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

    def _log_rehome(self, item: str, old: str, new: str, text: str) -> None:
        self.log.add("rehome", object=item, old=old, new=new, text=text, time=self.world.time())
        self._say(f"  rehome: {text}")

    def _active(self, goals: Sequence[Goal]) -> tuple[Goal, ...]:
        """Return the goals to plan for now: all but those waiting for a goal not yet met."""
        believed = self.memory.facts()
        for goal, waits_for in list(self._deferred.items()):
            if waits_for not in goals or not goals_unmet(believed, [waits_for]):
                del self._deferred[goal]
        return tuple(g for g in goals if g not in self._deferred)

    def _make_room_at(
        self,
        ctx: SkillContext,
        task: str | Sequence[Goal],
        goals: tuple[Goal, ...],
        item: str,
        place: str,
        homes: Callable[..., list[tuple[str, str]]],
    ) -> tuple[Goal, ...] | None:
        """Return the goals with a neighbour at place sent to its next home, or None.

        When no home of item has room, one of the objects seen at ``place`` (a goal
        object whose goal is there, or one the task has no goal for; nearest the
        region's middle first) that has another home with room goes there instead — its
        goal moves, or is added — freeing room for item, which is first put back where
        it came from; item's goal waits until the neighbour is believed at its new home
        (so the plan moves the neighbour first). None when no neighbour can move.
        """
        middle = np.asarray(self.memory.symbols.get(place).mean, dtype=np.float64)
        goal_of = {f[1]: f[2] for f, positive in goals if positive and f[0] == "at" and len(f) == 3}
        neighbours = []
        for other, entry in self.memory.objects.items():
            if other == item or entry.position is None or goal_of.get(other, place) != place:
                continue
            if self.memory.place_of(other) != place or not self.memory.confirmed(other):
                continue
            neighbours.append((float(np.linalg.norm(entry.position[:2] - middle[:2])), other))
        for _, other in sorted(neighbours):
            cls = self.memory.objects[other].cls
            found, _ = self._home_with_room(
                ctx, other, cls, homes(task, other, [place], self.memory)
            )
            if found is None:
                continue
            home, why = found
            self._log_rehome(
                other,
                place,
                home,
                f"{other} goes to {home} instead of {place} to make room there for {item} ({why})",
            )
            self._put_back(ctx, item)
            old, new = (("at", other, place), True), (("at", other, home), True)
            self._deferred[(("at", item, place), True)] = new
            if old not in goals:
                return (*goals, new)
            return tuple(new if g == old else g for g in goals)
        return None

    def _put_back(self, ctx: SkillContext, item: str) -> None:
        """Put the held item back where the last pickup of it took it from (if that was a place)."""
        if self.world.holding() != item:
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
        self._sync()
        self._learn(result.observations)
        at = result.outcome.position
        self._look(at if at is not None else np.asarray(self.memory.symbols.get(origin).mean))
        self.log.add(
            "put-back",
            object=item,
            place=origin,
            success=result.success,
            message=result.outcome.message,
            time=self.world.time(),
        )

    def _execute(
        self,
        steps: Sequence[PlanStep],
        model: ActionModel,
        goals: Sequence[Goal],
        plan_number: int,
    ) -> Discrepancy | None:
        """Run a plan's steps; return the first discrepancy (None when all went as expected)."""
        ctx = SkillContext(self.world, self.memory, self.rng, self.settings.place_attempts)
        for index, step in enumerate(steps):
            before = self.memory.facts()
            missing, unexpected = model.unsatisfied(before, step)
            if missing or unexpected:
                return Discrepancy(
                    index,
                    "precondition",
                    missing,
                    unexpected,
                    str(step),
                    "the step does not apply to the believed state",
                )
            skill = self.skills.get(step.action)
            result = run_skill(ctx, skill, step.args)
            changes = self._sync()
            self._learn(result.observations)
            look_at = self._target(step, result.outcome.position)
            perception = self._look(look_at)
            expected = model.apply(before, step) if result.success else before
            believed = self.memory.facts()
            record = self.log.add(
                "step",
                plan=plan_number,
                index=index,
                action=step.action,
                args=list(step.args),
                skill=skill.kind.value,
                success=result.success,
                reason=None if result.outcome.reason is None else result.outcome.reason.value,
                message=result.outcome.message,
                stand=result.stand,
                candidates=[c.to_json() for c in result.candidates],
                position=None
                if result.outcome.position is None
                else result.outcome.position.tolist(),
                perceived=[
                    _perception_summary(p, self.memory) for p in (*result.perceptions, perception)
                ],
                changes=changes,
                time=self.world.time(),
            )
            if (
                not result.success
                and skill.kind is SkillKind.PLACE
                and result.outcome.position is None
                and result.candidates
                and not any(c.accepted for c in result.candidates)
            ):
                item, location = skill.arg("item", step.args), skill.arg("location", step.args)
                if item is not None and location is not None:
                    self._failed = (item, location)
            if (
                not result.success
                and skill.kind is SkillKind.PICK
                and result.outcome.reason is FailureReason.NOT_FOUND
            ):
                self._lost = skill.arg("item", step.args)
            state = "ok" if result.success else f"failed: {record['reason']}: {record['message']}"
            self._say(f"    {index + 1}. {step} {state}")
            if not result.success:
                after = model.apply(before, step)
                exp_missing = frozenset(f for f in after - believed if f[0] != "accessible")
                exp_unexpected = frozenset(f for f in believed - after if f[0] != "accessible")
                return Discrepancy(
                    index,
                    "failure",
                    exp_missing,
                    exp_unexpected,
                    str(step),
                    f"{record['reason']}: {result.outcome.message}",
                )
            # The step's own effects must show; other changes matter only where the
            # look-ahead finds that they break the rest of the plan.
            found = effect_check(index, str(step), before, expected, believed)
            if found is not None:
                return found
            ahead = look_ahead(model, believed, steps[index + 1 :], index + 1, goals)
            if ahead is not None:
                return ahead
        return None


def initial_memory(
    world: World,
    symbols: Any,
    *,
    spatial: Any = None,
    kb: Any = None,
    hands: tuple[str, ...] = ("hand",),
) -> WorldMemory:
    """Return the world memory at the start of an episode.

    Each object of the spatial memory is where its latest observation puts it; the
    prior over places comes from the spatial memory and the knowledge base; container
    symbols are tied to the world's nearest articulations, whose states are read.
    """
    memory = WorldMemory(symbols, prior=memory_prior(spatial, symbols, kb), hands=hands)
    if spatial is not None:
        for name, observation in sorted(spatial.latest_observations().items()):
            memory.add_object(
                name, observation.label, position=observation.mean, time=observation.time
            )
    memory.tie_doors(world.articulations())
    held = world.holding()
    if held is not None:
        memory.picked(held)
    return memory


def require_success(report: EpisodeReport) -> EpisodeReport:
    """Return report when it reached its goal; raise EpisodeFailedError otherwise."""
    if not report.success:
        raise EpisodeFailedError(report)
    return report


def goals_of(problem: Any) -> tuple[Goal, ...]:
    """Return the goal literals of a PDDL problem (a conjunction of atoms and negated atoms)."""
    from groundsym.pddl.ast import And, Atom, Not

    out: list[Goal] = []

    def walk(formula: Any) -> None:
        if formula is None:
            return
        if isinstance(formula, And):
            for part in formula.parts:
                walk(part)
        elif isinstance(formula, Atom):
            out.append(((formula.predicate, *formula.args), True))
        elif isinstance(formula, Not) and isinstance(formula.arg, Atom):
            out.append(((formula.arg.predicate, *formula.arg.args), False))
        else:
            raise ExecutionError(
                f"the executive monitors goals made of atoms and negated atoms, got {formula!r}"
            )

    walk(problem.goal)
    return tuple(out)


def goal_texts(goals: Sequence[Goal]) -> list[str]:
    """Return the goals as PDDL literals (what make_problem takes as a goal list)."""
    return [fact_text(f, p) for f, p in goals]


class PddlBackend:
    """Problems from the world memory (executive.problems), plans from Fast Downward.

    Holds one :class:`executive.planner.Planner` for the episode's replans; the plan's
    expected states come from unified-planning's SequentialSimulator on the same task
    the planner got.
    """

    def __init__(
        self,
        domain: Any,
        symbols: Any,
        *,
        memory: Any = None,
        kb: Any = None,
        items: Sequence[str] | None = None,
        planner: Any = None,
    ) -> None:
        from .planning import Planner

        self.domain = domain
        self.symbols = symbols
        self.memory = memory
        self.kb = kb
        self.items = items
        # a kept planner (warm translator, direct search) makes every replan cheap
        self.planner = planner if planner is not None else Planner()
        self.problem: Any = None
        self.first_problem: Any = None

    def close(self) -> None:
        """Stop the planner's helper process, if any."""
        self.planner.close()

    def _problem(self, memory: WorldMemory, task: str | Sequence[str]) -> Any:
        from .problems import make_problem

        return make_problem(
            self.domain,
            memory.to_world_state(),
            task,
            memory=self.memory,
            symbols=self.symbols,
            kb=self.kb,
            items=self.items,
        )

    def goals(self, task: str | Sequence[Goal], memory: WorldMemory) -> tuple[Goal, ...]:
        """Return the goal literals of the task for the believed state."""
        if not isinstance(task, str):
            return tuple(task)
        return goals_of(self._problem(memory, task))

    def homes(
        self, task: str | Sequence[Goal], item: str, full: Sequence[str], memory: WorldMemory
    ) -> list[tuple[str, str]]:
        """Return the other homes of a stow-away item whose home is full, most likely first.

        Only the stow-away task chooses homes, so only its goals move: the symbols other
        than the table and the places found full, ranked as :func:`home_of` ranks them
        (by memory, then by the knowledge base). Other tasks get an empty list.
        """
        from .problems import TABLE, ProblemError, home_of

        if task != "stow-away":
            return []
        candidates = [n for n in self.symbols.names() if n != TABLE and n not in set(full)]
        entry = memory.objects.get(item)
        cls = entry.cls if entry is not None else class_of(item)
        ranked: list[tuple[str, str]] = []
        while candidates:
            try:
                home, why = home_of(
                    cls, candidates, memory=self.memory, symbols=self.symbols, kb=self.kb
                )
            except ProblemError:
                break
            ranked.append((home, why))
            candidates.remove(home)
        return ranked

    def plan(self, memory: WorldMemory, goals: Sequence[Goal], timeout: float) -> Planned:
        """Return a plan from the believed state to the goals, with its simulator."""
        problem = self._problem(memory, goal_texts(goals))
        self.problem = problem
        if self.first_problem is None:
            self.first_problem = problem
        result = self.planner.solve(self.domain, problem, timeout=timeout)
        if not result.solved:
            return Planned(result.status, (), None, result.message, result.seconds)
        model = up_model(self.domain, problem)
        steps = tuple(PlanStep(s.action, tuple(s.args)) for s in result.steps)
        return Planned("solved", steps, model, result.message, result.seconds)


def up_model(domain: Any, problem: Any) -> ActionModel:
    """Return the state progression of a groundsym domain and problem (via for_planner)."""
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    from groundsym.pddl import for_planner

    from .monitor import UPActionModel

    get_environment().credits_stream = None
    task = for_planner(domain, problem)
    up_problem = PDDLReader().parse_problem_string(task.domain_text, task.problem_text)
    names = task.names

    def back(kind: str, name: str) -> str:
        method = getattr(names, kind, None)
        if method is None:
            return name
        return str(method(name))

    actions = {back("action", a.name): a.name for a in up_problem.actions}
    predicates = {back("predicate", f.name): f.name for f in up_problem.fluents}
    objects = {back("object", o.name): o.name for o in up_problem.all_objects}
    return UPActionModel(up_problem, actions=actions, predicates=predicates, objects=objects)
