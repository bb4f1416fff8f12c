"""What the executive needs of problem generation and planning, and the PDDL backend giving it.

A :class:`TaskBackend` turns a task into goal literals and plans from the believed
state; a backend that is also :class:`Rehoming` can give a stow-away item another home.
:class:`PddlBackend` makes problems from the world memory (:mod:`executive.problems`)
and plans them with Fast Downward; the plan's expected states come from groundsym's
ground action model (:class:`groundsym.pddl.semantics.Semantics`, the one the planner
checks plans with) on the same trees, or, for a task outside its fragment, from
unified-planning (:func:`~executive.execution.up_model.up_model`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from groundsym.errors import ExecutionError
from groundsym.pddl.ast import And, Atom, Domain, Formula, Not, Problem
from groundsym.pddl.plan import Goal, PlanStep
from groundsym.pddl.semantics import Semantics
from groundsym.region import Symbols

from ..planning.planner import Status
from ..world_memory import WorldMemory, class_of
from .monitor import ActionModel
from .up_model import up_model

if TYPE_CHECKING:
    from ..planning import Planner
    from ..problems import KnowledgeLike, MemoryLike


@dataclass(frozen=True, slots=True)
class Planned:
    """A plan for the believed state: status, steps, the model that progresses it, message."""

    status: Status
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


def goals_of(problem: Problem) -> tuple[Goal, ...]:
    """Return the goal literals of a PDDL problem (a conjunction of atoms and negated atoms)."""
    out: list[Goal] = []

    def walk(formula: Formula | None) -> None:
        if formula is None:
            return
        if isinstance(formula, And):
            for part in formula.parts:
                walk(part)
        elif isinstance(formula, Atom):
            out.append(Goal((formula.predicate, *formula.args), True))
        elif isinstance(formula, Not) and isinstance(formula.arg, Atom):
            out.append(Goal((formula.arg.predicate, *formula.arg.args), False))
        else:
            raise ExecutionError(
                f"the executive monitors goals made of atoms and negated atoms, got {formula!r}"
            )

    walk(problem.goal)
    return tuple(out)


def goal_texts(goals: Sequence[Goal]) -> list[str]:
    """Return the goals as PDDL literals (what make_problem takes as a goal list)."""
    return [str(goal) for goal in goals]


class PddlBackend:
    """Problems from the world memory (executive.problems), plans from Fast Downward.

    Holds one :class:`executive.planning.Planner` for the episode's replans; the plan's
    expected states come from the domain's ground action model on the problem the
    planner got (in the domain's own names).
    """

    def __init__(
        self,
        domain: Domain,
        symbols: Symbols,
        *,
        memory: MemoryLike | None = None,
        kb: KnowledgeLike | None = None,
        items: Sequence[str] | None = None,
        planner: Planner | None = None,
    ) -> None:
        from ..planning import Planner

        self.domain = domain
        self.semantics = Semantics(domain)
        self.symbols = symbols
        self.memory = memory
        self.kb = kb
        self.items = items
        # a kept planner (warm translator, direct search) makes every replan cheap
        self.planner = planner if planner is not None else Planner()
        self.problem: Problem | None = None
        self.first_problem: Problem | None = None

    def close(self) -> None:
        """Stop the planner's helper process, if any."""
        self.planner.close()

    def _problem(self, memory: WorldMemory, task: str | Sequence[str]) -> Problem:
        from ..problems import make_problem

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
        from ..problems import TABLE, ProblemError, home_of, standing_now

        if task != "stow-away":
            return []
        candidates = [n for n in self.symbols.names() if n != TABLE and n not in set(full)]
        entry = memory.objects.get(item)
        cls = entry.cls if entry is not None else class_of(item)
        ranked: list[tuple[str, str]] = []
        standing = standing_now(memory.to_world_state(), cls, candidates)
        while candidates:
            try:
                home, why = home_of(
                    cls,
                    candidates,
                    memory=self.memory,
                    symbols=self.symbols,
                    kb=self.kb,
                    standing=standing,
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
        model = (
            self.semantics.model(problem)
            if self.semantics.supports(problem)
            else up_model(self.domain, problem)
        )
        steps = tuple(PlanStep(s.action, tuple(s.args)) for s in result.steps)
        return Planned(Status.SOLVED, steps, model, result.message, result.seconds)
