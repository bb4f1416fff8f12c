"""One task in a world: the world memory, the PDDL backend and the executive, run once.

:func:`run_task` builds the world memory, the PDDL backend and the executive for one
task (``set-table``, ``stow-away`` or goal literals) and runs it in a
:class:`~groundsym.world.World`. It never sees a ground truth: the composition root that
holds the simulator wraps it in :class:`~groundsym.world.WorldOnly` and judges the
result itself (:mod:`executive.cli.judge`).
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
class TaskRun:
    """One task as the executive ran it: its report, its log, the first problem and plan.

    ``doors`` ties each container symbol to the articulation that closes it (by the
    map's geometry), as the executive used it.
    """

    report: EpisodeReport
    log: EpisodeLog
    doors: dict[str, str]
    problem_text: str | None = None
    plan_text: str | None = None


def run_task(
    world: World,
    domain: Domain,
    symbols: Symbols,
    task: str | Sequence[Goal],
    *,
    spatial: SpatialMemory | None = None,
    learn: Callable[[Sequence[Observation]], object] | None = None,
    kb: KnowledgeBase | None = None,
    settings: ExecutiveSettings | None = None,
    seed: int = 0,
    items: Sequence[str] | None = None,
    say: Say = _quiet,
    planner: Planner | None = None,
) -> TaskRun:
    """Return the run of one task (``set-table``, ``stow-away`` or goals) in a world.

    The robot's pickups and putdowns go to ``learn`` (e.g. the long-term memory's
    ``add``). Nothing here reads a ground truth.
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
    problem = None if backend.first_problem is None else write_problem(backend.first_problem)
    plans = executive.log.events("plan")
    plan_text = "".join(s + "\n" for s in plans[0]["steps"]) if plans else None
    return TaskRun(report, executive.log, dict(memory.doors), problem, plan_text)
