"""One task in a world with a ground truth: the executive's report and the truth's verdict.

:func:`run_task` builds the world memory, the PDDL backend and the executive for one
task (``set-table``, ``stow-away`` or goal literals) and runs it; the caller passes the
world's ground truth, which judges the goals (:func:`executive.evaluation.judge`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from groundsym.observation import Observation
from groundsym.pddl import Domain
from groundsym.pddl.plan import Goal
from groundsym.region import Symbols
from groundsym.world import World

from .episode import EpisodeLog
from .evaluation import Truth, Verdict, judge
from .execution.backend import PddlBackend
from .execution.loop import Executive, initial_memory
from .execution.report import EpisodeReport
from .execution.settings import ExecutiveSettings
from .signature import kitchen_signature
from .world_memory import NearestSymbols, OntologyKnowledge

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory

    from .planning import Planner

Say = Callable[[str], None]


def shipped_domain() -> Path:
    """Return the path of the shipped kitchen domain (domains/kitchen.pddl)."""
    return Path(__file__).resolve().parents[1] / "domains" / "kitchen.pddl"


def _quiet(_: str) -> None:
    return None


@dataclass(frozen=True, slots=True)
class TaskResult:
    """One task in a world with a ground truth: the executive's report and the truth's verdict."""

    report: EpisodeReport
    verdict: Verdict
    log: EpisodeLog
    problem_text: str | None = None
    plan_text: str | None = None

    @property
    def success(self) -> bool:
        """Return True when the ground truth agrees the goals were reached."""
        return self.verdict.success

    def summary(self) -> str:
        """Return the summary line with the truth's verdict."""
        truth = (
            "truth agrees" if self.verdict.success else "truth: " + "; ".join(self.verdict.failures)
        )
        return f"{self.report.summary} [{truth}]"


def run_task(
    world: World,
    domain: Domain,
    symbols: Symbols,
    task: str | Sequence[Goal],
    *,
    truth: Callable[[], Truth],
    spatial: SpatialMemory | None = None,
    learn: Callable[[Sequence[Observation]], object] | None = None,
    kb: KnowledgeBase | None = None,
    settings: ExecutiveSettings | None = None,
    seed: int = 0,
    items: Sequence[str] | None = None,
    say: Say = _quiet,
    planner: Planner | None = None,
) -> TaskResult:
    """Return the result of one task (``set-table``, ``stow-away`` or goals) in a world.

    ``truth`` returns the world's ground truth when the episode has ended (the
    simulator's, for the verdict); the robot's pickups and putdowns go to ``learn``
    (e.g. the long-term memory's ``add``).
    """
    from groundsym.pddl import write_problem

    from .planning import Planner

    own = planner is None
    planner = planner if planner is not None else Planner(backend="direct")
    located = NearestSymbols(symbols)
    knowledge = None if kb is None else OntologyKnowledge(kb)
    try:
        memory = initial_memory(world, located, spatial=spatial, kb=knowledge)
        backend = PddlBackend(
            domain, located, memory=spatial, kb=knowledge, items=items, planner=planner
        )
        executive = Executive(
            world,
            memory,
            backend,
            kitchen_signature(domain),
            settings=settings or ExecutiveSettings(),
            rng=np.random.default_rng([seed, 7]),
            learn=learn,
            progress=say,
        )
        report = executive.run(task)
    finally:
        if own:
            planner.close()
    verdict = judge(truth(), symbols, report.goals, memory.doors)
    executive.log.add("verdict", **verdict.to_json())
    problem = None if backend.first_problem is None else write_problem(backend.first_problem)
    plans = executive.log.events("plan")
    plan_text = "".join(s + "\n" for s in plans[0]["steps"]) if plans else None
    return TaskResult(report, verdict, executive.log, problem, plan_text)
