"""The central executive: plan, dispatch each step as a skill, monitor, replan.

Bottom-up, the world memory becomes a PDDL problem (through the problem generator);
top-down, each plan step becomes a skill in the :class:`~groundsym.world.World`. After
every step the robot looks, the world memory follows what it saw, and the monitor
compares the believed state with the state the plan expects (progressed by the
domain's ground action model, the one that checks plans); it also runs the rest of
the plan from the believed state (the look-ahead), so a displaced object is noticed
before the robot reaches for it. A discrepancy regenerates the problem from the world
memory and replans, with the goals fixed when the episode started — except that a
stow-away item whose home has no room left (its putdown found no pose there twice) is
given its next most likely home (:mod:`.rehoming`; a ``rehome`` record in the log), and
that the last sweep of a stow-away looks at the table too: an object seen there only
now (hidden behind another at the start) gets its goal then (a ``found`` record).
Replanning is bounded, and the same discrepancy coming back without any goal gained
ends the episode (no progress), so an episode never loops. An episode that cannot
reach its goal ends with a report of what failed and why. Every pickup and putdown the
robot performs is added to the spatial memory.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from groundsym.observation import Observation
from groundsym.pddl.plan import Goal, PlanStep, fact_text
from groundsym.region import Symbols
from groundsym.world import FailureReason, World

from ..episode import EpisodeLog
from ..planning.planner import Status
from ..problems import TABLE, ProblemError
from ..signature import KitchenSignature
from ..skills import KITCHEN_SKILLS, SkillContext, SkillKind, SkillMap, run_skill
from ..world_memory import OntologyKnowledge, WorldMemory, memory_prior, spread_of
from .backend import Planned, TaskBackend
from .monitor import (
    ActionModel,
    Discrepancy,
    DiscrepancyKind,
    effect_check,
    goals_unmet,
    look_ahead,
    observable,
)
from .rehoming import Rehomer
from .report import EpisodeReport, EpisodeStatus
from .senses import Senses, perception_summary
from .settings import ExecutiveSettings
from .state import EpisodeState

if TYPE_CHECKING:
    from groundsym.memory import SpatialMemory

#: The tasks that clear a place, and the place: the last sweep looks there too, and an
#: object seen there that has no goal yet gets one.
CLEARS: Final = {"stow-away": TABLE}
#: Failures that happen by chance: coming back is no sign of a dead end (the replan
#: bound still holds).
CHANCE = ("slipped", "grasp-failed")
#: The episode status of each planner status other than "solved".
PLANNER_STATUS = {
    Status.UNSOLVABLE: EpisodeStatus.UNSOLVABLE,
    Status.TIMEOUT: EpisodeStatus.PLANNER_TIMEOUT,
}


@dataclass(slots=True)
class Executive:
    """Runs episodes in a world: plan, dispatch, monitor, replan (see the module docstring).

    ``signature`` names the domain's predicates (``executive.signature.kitchen_signature``);
    ``learn`` receives the robot's own pickup/putdown observations after every step
    (e.g. ``LongTermMemory.add``, which commits them); ``progress`` receives one line
    per event for a person watching.
    """

    world: World
    memory: WorldMemory
    backend: TaskBackend
    signature: KitchenSignature
    skills: SkillMap = KITCHEN_SKILLS
    settings: ExecutiveSettings = field(default_factory=ExecutiveSettings)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    learn: Callable[[Sequence[Observation]], Any] | None = None
    log: EpisodeLog = field(default_factory=EpisodeLog)
    progress: Callable[[str], None] | None = None
    learned: int = 0
    _senses: Senses = field(init=False, repr=False)
    _rehomer: Rehomer = field(init=False, repr=False)
    _observable: frozenset[str] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._observable = observable(self.signature)
        self._connect()

    def _connect(self) -> None:
        """Build the senses and the re-homing policy on the executive's current parts."""
        self._senses = Senses(
            self.world, self.memory, self.log, self.rng, self.settings, self._learn, self._say
        )
        self._rehomer = Rehomer(
            self.memory,
            self._senses,
            self.skills,
            self.settings,
            self.rng,
            self.signature,
            self._say,
        )

    def _say(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text)

    def _learn(self, observations: Sequence[Observation]) -> None:
        own = [o for o in observations if o.action in ("pickup", "putdown")]
        if own and self.learn is not None:
            self.learn(own)
            self.learned += len(own)

    def _facts(self) -> frozenset[tuple[str, ...]]:
        return self.memory.facts(self.signature)

    # -- the episode -----------------------------------------------------------------------

    def run(self, task: str | Sequence[Goal], *, name: str | None = None) -> EpisodeReport:
        """Return the report of one episode towards the task's goals (the log is in self.log)."""
        started = time.monotonic()
        self._connect()  # the world, memory or log may have been replaced since the last episode
        t0 = self.world.time()
        label = name or (task if isinstance(task, str) else "goals")
        state = EpisodeState(label, first_record=len(self.log.records))
        self._begin(task, state, t0)
        while True:
            believed = self._facts()
            if not goals_unmet(believed, state.goals):
                returned = self._rehomer.return_set_aside(state)
                if returned is not None:  # set aside during the last plan: back it goes
                    state.goals = returned
                    continue
                if self._look_again(task, state):
                    continue
                break
            if state.plans > 0 and not self._replan(state):
                break
            active = self._rehomer.active(state)
            planned = self._plan(state, active, believed)
            if planned is None or planned.model is None:
                break
            state.swept = False
            discrepancy = self._execute(planned.steps, planned.model, active, state)
            state.steps = self._steps_so_far(state)
            if discrepancy is None:
                continue
            if not self._after(task, state, discrepancy):
                break
        return self._finish(state, started, t0)

    def _begin(self, task: str | Sequence[Goal], state: EpisodeState, t0: float) -> None:
        """Look before the episode (around, or ahead) and fix its goals.

        A task that clears a place (:data:`CLEARS`) also keeps a goal for every object the
        memory held there before the first look that the look found nowhere: the cup
        the robot set on the table is still to be put away when someone took it off the
        table before the robot looked (it is searched for like any object not found
        where believed). One seen elsewhere meanwhile is no longer the task's. Such a
        goal is dropped (a ``dropped`` record) once its object is searched for in vain
        ``survey_after`` + 1 times: the memory's table may be old news.
        """
        self._senses.sync()
        start = self.log.add(
            "start", task=state.task, goals=[], memory=self.memory.to_json(), time=t0
        )
        before: tuple[Goal, ...] = ()
        if isinstance(task, str) and task in CLEARS:
            try:
                before = self.backend.goals(task, self.memory)
            except ProblemError:  # memory holds nothing there
                before = ()
        if self.settings.survey:
            self._senses.survey()
        elif self.world.current_stand() is not None:
            self._senses.look(None)
        try:
            state.goals = self.backend.goals(task, self.memory)
        except ProblemError:
            if not before:
                raise
            state.goals = before  # all of it gone from there since
        have = {g.fact[1] for g in self._at_goals(state.goals)}
        gone = tuple(
            g for g in self._at_goals(before) if g.fact[1] not in have and self._lost(g.fact[1])
        )
        if gone:
            state.goals = state.goals + gone
            state.unfound = {g.fact[1]: g for g in gone}
            start["not_found"] = [str(g) for g in gone]
        start["goals"] = [str(g) for g in state.goals]
        start["believed"] = self.memory.to_json()
        self._say(
            f"{state.task}: {len(state.goals)} goal(s): " + " ".join(str(g) for g in state.goals)
        )
        state.best_unmet = len(goals_unmet(self._facts(), state.goals))

    def _steps_so_far(self, state: EpisodeState) -> int:
        return sum(1 for r in self.log.records[state.first_record :] if r["event"] == "step")

    def _look_again(self, task: str | Sequence[Goal], state: EpisodeState) -> bool:
        """Return True after a look at goals believed met but not confirmed, or a last sweep.

        False when there is nothing left to look at, or the step bound is reached. The
        sweep of a task that clears a place (:data:`CLEARS`) looks at that place too.
        """
        pending = self._unconfirmed(state.goals)
        if not pending and state.swept:
            return False
        if state.looks + state.steps >= self.settings.max_steps:
            state.end(
                EpisodeStatus.STEP_BOUND,
                f"gave up after {state.steps} steps and {state.looks} looks",
            )
            return False
        if pending:
            state.looks += self._senses.verify(pending)
        else:
            # A last look at every goal place: a person may have moved things.
            state.swept = True
            places = self._goal_places(state.goals)
            cleared = CLEARS.get(task) if isinstance(task, str) else None
            if cleared is not None and cleared not in places:
                places.append(cleared)
            state.looks += self._senses.sweep(places)
            if cleared is not None:
                self._found(str(task), state)
        return True

    def _found(self, task: str, state: EpisodeState) -> None:
        """Give every object now seen at the cleared place that has no goal yet its goal."""
        try:
            fresh = self.backend.goals(task, self.memory)
        except ProblemError:  # nothing is at the place any more
            return
        have = {g.fact[1] for g in self._at_goals(state.goals)}
        new = tuple(g for g in self._at_goals(fresh) if g.fact[1] not in have)
        if not new:
            return
        state.goals = state.goals + new
        state.swept = False  # once they are away, a last look again
        state.best_unmet = len(goals_unmet(self._facts(), state.goals))
        self.log.add("found", goals=[str(g) for g in new], time=self.world.time())
        self._say("  found: " + " ".join(str(g) for g in new))

    def _replan(self, state: EpisodeState) -> bool:
        """Return True when one more plan is allowed (and log why); False at the replan bound."""
        if state.replans >= self.settings.max_replans:
            state.end(
                EpisodeStatus.REPLAN_BOUND, f"gave up after {state.replans} replans (the bound)"
            )
            return False
        state.replans += 1
        last = state.discrepancies
        why = last[-1].describe() if last else "the goal is not reached"
        self.log.add("replan", replans=state.replans, why=why, time=self.world.time())
        self._say(f"  replan {state.replans}: {why}")
        return True

    def _plan(
        self, state: EpisodeState, active: tuple[Goal, ...], believed: frozenset[tuple[str, ...]]
    ) -> Planned | None:
        """Return a plan for the active goals, or None (the episode ends) when there is none."""
        planned = self.backend.plan(self.memory, active, self.settings.planner_timeout)
        state.plans += 1
        self.log.add(
            "plan",
            plan=state.plans,
            status=planned.status,
            steps=[str(s) for s in planned.steps],
            seconds=round(planned.seconds, 4),
            message=planned.message,
            state=sorted(fact_text(f) for f in believed),
        )
        if planned.status != Status.SOLVED or planned.model is None:
            state.end(
                PLANNER_STATUS.get(planned.status, EpisodeStatus.PLANNER_ERROR),
                f"no plan from the believed state: {planned.message}",
            )
            return None
        self._say(f"  plan {state.plans}: {len(planned.steps)} steps ({planned.seconds:.2f} s)")
        return planned

    def _after(
        self, task: str | Sequence[Goal], state: EpisodeState, discrepancy: Discrepancy
    ) -> bool:
        """Return True when the episode replans after a discrepancy; False when it ends."""
        state.discrepancies.append(discrepancy)
        self.log.add("discrepancy", plan=state.plans, **discrepancy.to_json())
        self._drop_unfound(state, discrepancy)
        self._search_again(state)
        returned = self._rehomer.return_set_aside(state)
        if returned is not None:
            state.goals = returned
        moved = self._rehomer.rehome(self.backend, task, state)
        if moved is not None:
            state.goals = moved
            state.signatures.clear()
            state.best_unmet = len(goals_unmet(self._facts(), state.goals)) + 1
        self._wait_for_obstacle(state)
        if self._no_progress(state, discrepancy):
            return False
        if state.steps >= self.settings.max_steps:
            state.end(EpisodeStatus.STEP_BOUND, f"gave up after {state.steps} steps (the bound)")
            return False
        return True

    def _wait_for_obstacle(self, state: EpisodeState) -> None:
        """Defer the goal of an item whose pick would hit an object that has a goal of its own.

        The world refused the pick because the hand, or the item in it, would hit the
        object it named; when that object has an unmet goal elsewhere, the item's goal
        waits until it is met (a ``wait`` record), so the plan moves the obstacle first
        (the bread behind the wine on the table: the wine goes home, then the bread).
        """
        blocked, state.blocked = state.blocked, None
        if blocked is None:
            return
        item, obstacle = blocked
        believed = self._facts()
        goal_of = {g.fact[1]: g for g in self._at_goals(state.goals)}
        mine, theirs = goal_of.get(item), goal_of.get(obstacle)
        if mine is None or theirs is None or mine in state.deferred:
            return
        if not goals_unmet(believed, [mine]) or not goals_unmet(believed, [theirs]):
            return
        if state.deferred.get(theirs) == mine:
            return  # each blocks the other: waiting would deadlock
        state.deferred[mine] = theirs
        self.log.add(
            "wait",
            object=item,
            goal=str(theirs),
            text=f"{item} waits for {obstacle} to go first: picking it would hit {obstacle}",
            time=self.world.time(),
        )
        self._say(f"  {item} waits for {obstacle}")

    def _drop_unfound(self, state: EpisodeState, discrepancy: Discrepancy) -> None:
        """Drop the goal of an object of :attr:`EpisodeState.unfound` searched in vain too often.

        A search in vain is a pick that did not find it, or a discrepancy that misses it
        where the plan had it; the goal goes after ``survey_after`` + 1 of them.
        """
        at = self.signature.at
        missed = {f[1] for f in discrepancy.missing if len(f) == 3 and f[0] == at}
        if state.lost is not None:
            missed.add(state.lost)
        for name in sorted(missed & state.unfound.keys()):
            state.misses[name] = state.misses.get(name, 0) + 1
            if state.misses[name] <= self.settings.survey_after:
                continue
            goal = state.unfound.pop(name)
            state.goals = tuple(g for g in state.goals if g != goal)
            state.best_unmet = len(goals_unmet(self._facts(), state.goals))
            state.signatures.clear()
            text = f"{name} was not found in {state.misses[name]} searches"
            self.log.add("dropped", goal=str(goal), text=text, time=self.world.time())
            self._say(f"  dropped {goal}: {text}")

    def _search_again(self, state: EpisodeState) -> None:
        """Look around from every stand once, when a pick searched in vain survey_after times."""
        lost, state.lost = state.lost, None
        if lost is None:
            return
        state.searches[lost] = state.searches.get(lost, 0) + 1
        if state.searches[lost] == self.settings.survey_after and not state.resurveyed:
            # Searched in vain where it was believed, twice: it may be at a spot
            # no symbol stands for. Look around from every stand once more.
            state.resurveyed = True
            self.log.add("resurvey", object=lost, time=self.world.time())
            self._say(f"  {lost} not found where believed: looking around again")
            self._senses.survey()
            state.signatures.clear()

    def _no_progress(self, state: EpisodeState, discrepancy: Discrepancy) -> bool:
        """Return True (the episode ends) when the discrepancy came back with no goal gained."""
        now_unmet = len(goals_unmet(self._facts(), state.goals))
        if now_unmet < state.best_unmet:
            state.best_unmet = now_unmet
            state.signatures.clear()
        signature = discrepancy.signature()
        if discrepancy.kind is DiscrepancyKind.FAILURE and discrepancy.message.startswith(CHANCE):
            signature = (*signature, len(state.discrepancies))  # chance, not a dead end
        seen = state.signatures[signature] = state.signatures.get(signature, 0) + 1
        if seen < self.settings.no_progress:
            return False
        state.end(
            EpisodeStatus.NO_PROGRESS,
            f"the same discrepancy came back {seen} times "
            f"with no goal gained ({discrepancy.describe()})",
        )
        return True

    def _finish(self, state: EpisodeState, started: float, t0: float) -> EpisodeReport:
        """Return the episode's report (after closing what the skills opened, on success)."""
        goals = state.goals
        if state.status is EpisodeStatus.REACHED:
            self._close_extra()
        final = self._facts()
        unconfirmed = {Goal((self.signature.at, o, p)) for o, p in self._unconfirmed(goals)}
        unmet = tuple(g for g in goals if g in unconfirmed) + goals_unmet(final, goals)
        success = state.status is EpisodeStatus.REACHED and not unmet
        message = state.message
        if not success:
            missing = ", ".join(str(g) for g in unmet) or "none"
            last = ""
            if state.discrepancies and state.status is not EpisodeStatus.NO_PROGRESS:
                last = f"; last discrepancy: {state.discrepancies[-1].describe()}"
            message = f"goals not reached: {missing}: {message}{last}"
        report = EpisodeReport(
            task=state.task,
            status=state.status,
            success=success,
            message=message,
            goals=goals,
            unmet=unmet,
            steps=self._steps_so_far(state),
            replans=state.replans,
            plans=state.plans,
            discrepancies=tuple(state.discrepancies),
            wall=time.monotonic() - started,
            world_time=self.world.time() - t0,
            rehomed=tuple(
                r["text"]
                for r in self.log.records[state.first_record :]
                if r["event"] == "rehome" and r["new"] is not None
            ),
        )
        self.log.add("end", **report.to_json(), learned=self.learned, memory=self.memory.to_json())
        self._say("  " + report.summary)
        return report

    # -- goals and what is left to check ----------------------------------------------------

    def _lost(self, name: str) -> bool:
        """Return whether the memory has no position for the named object (seen nowhere)."""
        belief = self.memory.objects.get(name)
        return belief is not None and belief.position is None

    def _at_goals(self, goals: Sequence[Goal]) -> list[Goal]:
        at = self.signature.at
        return [g for g in goals if g.positive and g.fact[0] == at and len(g.fact) == 3]

    def _goal_places(self, goals: Sequence[Goal]) -> list[str]:
        return sorted({g.fact[2] for g in self._at_goals(goals)})

    def _unconfirmed(self, goals: Sequence[Goal]) -> list[tuple[str, str]]:
        """Return the (object, place) at-goals believed, not seen or placed there in this task."""
        return [
            (g.fact[1], g.fact[2])
            for g in self._at_goals(goals)
            if self.memory.place_of(g.fact[1]) == g.fact[2]
            and not self.memory.confirmed_now(g.fact[1])
        ]

    def _close_extra(self) -> None:
        """Close what the skills opened outside the plan (a drawer no symbol stands for).

        Only what the robot still believes open: one seen closed since needs nothing.
        """
        for name in sorted(self.memory.opened_extra):
            stand = self.memory.door_stands.get(name)
            if stand is None or not self.memory.door_open.get(name, False):
                self.memory.opened_extra.discard(name)
                continue
            if self.world.holding() is not None:
                continue
            if self.world.current_stand() != stand:
                self.world.move_to(stand)
            outcome = self.world.close(name)
            if outcome.success:
                self.memory.believe_door(name, False)
            self.log.add(
                "close",
                articulation=name,
                success=outcome.success,
                message=outcome.message,
                time=self.world.time(),
            )
            if outcome.success:
                self.memory.opened_extra.discard(name)

    # -- one plan ----------------------------------------------------------------------------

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

    def _execute(
        self,
        steps: Sequence[PlanStep],
        model: ActionModel,
        goals: Sequence[Goal],
        state: EpisodeState,
    ) -> Discrepancy | None:
        """Run a plan's steps; return the first discrepancy (None when all went as expected)."""
        ctx = SkillContext(self.world, self.memory, self.rng, self.settings.place_attempts)
        for index, step in enumerate(steps):
            before = self._facts()
            missing, unexpected = model.unsatisfied(before, step)
            if missing or unexpected:
                return Discrepancy(
                    index,
                    DiscrepancyKind.PRECONDITION,
                    missing,
                    unexpected,
                    str(step),
                    "the step does not apply to the believed state",
                )
            skill = self.skills.get(step.action)
            result = run_skill(ctx, skill, step.args)
            changes = self._senses.sync()
            self._learn(result.observations)
            look_at = self._target(step, result.outcome.position)
            perception = self._senses.look(look_at)
            expected = model.apply(before, step) if result.success else before
            believed = self._facts()
            record = self.log.add(
                "step",
                plan=state.plans,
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
                    perception_summary(p, self.memory) for p in (*result.perceptions, perception)
                ],
                changes=changes,
                time=self.world.time(),
            )
            if not result.success and skill.kind is SkillKind.PLACE and result.no_room:
                item, location = skill.arg("item", step.args), skill.arg("location", step.args)
                if item is not None and location is not None:
                    state.failed = (item, location)
            if (
                not result.success
                and skill.kind is SkillKind.PICK
                and result.outcome.reason is FailureReason.NOT_FOUND
            ):
                state.lost = skill.arg("item", step.args)
            if (
                not result.success
                and skill.kind is SkillKind.PICK
                and result.outcome.reason is FailureReason.COLLISION
                and result.outcome.obstacle is not None
            ):
                item = skill.arg("item", step.args)
                if item is not None and item != result.outcome.obstacle:
                    state.blocked = (item, result.outcome.obstacle)
            outcome = "ok" if result.success else f"failed: {record['reason']}: {record['message']}"
            self._say(f"    {index + 1}. {step} {outcome}")
            if not result.success:
                after = model.apply(before, step)
                derived = self.signature.accessible
                return Discrepancy(
                    index,
                    DiscrepancyKind.FAILURE,
                    frozenset(f for f in after - believed if f[0] != derived),
                    frozenset(f for f in believed - after if f[0] != derived),
                    str(step),
                    f"{record['reason']}: {result.outcome.message}",
                )
            # The step's own effects must show; other changes matter only where the
            # look-ahead finds that they break the rest of the plan.
            found = effect_check(
                index, str(step), before, expected, believed, observable=self._observable
            )
            if found is not None:
                return found
            ahead = look_ahead(model, believed, steps[index + 1 :], index + 1, goals)
            if ahead is not None:
                return ahead
        return None


def initial_memory(
    world: World,
    symbols: Symbols,
    *,
    spatial: SpatialMemory | None = None,
    kb: OntologyKnowledge | None = None,
    hands: tuple[str, ...] = ("hand",),
) -> WorldMemory:
    """Return the world memory at the start of an episode.

    Each object of the spatial memory is where its latest observation puts it, a place
    remembered, not yet confirmed in this task (:attr:`WorldMemory.remembered`); the
    prior over places comes from the spatial memory and the knowledge base; container
    symbols are tied to the map's nearest articulations by geometry, every door and
    drawer believed closed until the robot sees it or operates it.
    """
    memory = WorldMemory(symbols, prior=memory_prior(spatial, symbols, kb), hands=hands)
    if spatial is not None:
        for name, observation in sorted(spatial.latest_observations().items()):
            memory.add_object(
                name,
                observation.label,
                position=observation.mean,
                time=observation.time,
                spread=spread_of(observation.cov),
            )
            memory.remembered.add(name)
    memory.tie_doors(world.articulations())
    held = world.holding()
    if held is not None:
        memory.picked(held)
    return memory
