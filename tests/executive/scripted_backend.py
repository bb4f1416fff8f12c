"""A task backend with scripted plans: the executive's loop without Fast Downward.

Each call to :meth:`ScriptedBackend.plan` returns the next scripted plan (step texts
such as ``"(pickup cup-1 shelf hand)"``) with the state progression of the problem
made from the believed state (unified-planning's simulator, no planner); when the
scripts run out, or a script is ``None``, the plan is "unsolvable".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from executive.execution.backend import Planned, goal_texts, goals_of
from executive.execution.up_model import up_model
from executive.planning import Status
from executive.problems import make_problem
from executive.world_memory import WorldMemory
from groundsym.pddl import Domain
from groundsym.pddl.plan import Goal, read_plan


@dataclass(slots=True)
class ScriptedBackend:
    """A TaskBackend returning scripted plans, one per call, and their models."""

    domain: Domain
    symbols: Any
    scripts: Sequence[Sequence[str] | None]
    kb: Any = None
    message: str = "scripted"
    #: the goals of every call to plan, in order
    asked: list[tuple[Goal, ...]] = field(default_factory=list)

    def goals(self, task: str | Sequence[Goal], memory: WorldMemory) -> tuple[Goal, ...]:
        """Return the goal literals of a task (made as the PDDL backend makes them)."""
        if not isinstance(task, str):
            return tuple(task)
        problem = make_problem(
            self.domain, memory.to_world_state(), task, symbols=self.symbols, kb=self.kb
        )
        return goals_of(problem)

    def plan(self, memory: WorldMemory, goals: Sequence[Goal], timeout: float) -> Planned:
        """Return the next scripted plan with the model of the believed state's problem."""
        self.asked.append(tuple(goals))
        number = len(self.asked)
        script = self.scripts[number - 1] if number <= len(self.scripts) else None
        if script is None:
            return Planned(Status.UNSOLVABLE, message=f"no plan scripted for call {number}")
        problem = make_problem(
            self.domain, memory.to_world_state(), goal_texts(goals), symbols=self.symbols
        )
        steps = read_plan("\n".join(script))
        return Planned(Status.SOLVED, steps, up_model(self.domain, problem), self.message)
