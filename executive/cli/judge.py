"""The judge beside the composition root: one task run through the wall, judged by the truth.

The command line and the benchmarks hold the simulated kitchen. :func:`judged_task`
hands the executive only :class:`groundsym.world.WorldOnly` of it (no ``truth``, no
bodies), runs the task (:func:`executive.task.run_task`), and then — here, outside the
executive — reads the kitchen's ground truth and judges the goals
(:func:`executive.evaluation.judge`). The verdict is added to the episode log.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from groundsym.pddl import Domain
from groundsym.pddl.plan import Goal
from groundsym.region import Symbols
from groundsym.world import World, WorldOnly

from ..episode import EpisodeLog
from ..evaluation import Truth, Verdict, judge
from ..execution.report import EpisodeReport
from ..task import TaskRun, run_task


class JudgedWorld(World, Protocol):
    """A world with a ground truth the judge may read (the simulated kitchen)."""

    @property
    def truth(self) -> Truth:
        """Return the true state of the world."""
        ...


@dataclass(frozen=True, slots=True)
class TaskResult:
    """One task: the executive's run and the ground truth's verdict on it."""

    run: TaskRun
    verdict: Verdict

    @property
    def report(self) -> EpisodeReport:
        """Return the executive's report."""
        return self.run.report

    @property
    def log(self) -> EpisodeLog:
        """Return the episode log (with the verdict as its last record)."""
        return self.run.log

    @property
    def problem_text(self) -> str | None:
        """Return the first PDDL problem the executive planned, or None."""
        return self.run.problem_text

    @property
    def plan_text(self) -> str | None:
        """Return the first plan, one action a line, or None."""
        return self.run.plan_text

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


def judged_task(
    kitchen: JudgedWorld,
    domain: Domain,
    symbols: Symbols,
    task: str | Sequence[Goal],
    **options: Any,
) -> TaskResult:
    """Run one task through the wall (:class:`WorldOnly`) and judge it by the kitchen's truth.

    ``options`` are those of :func:`executive.task.run_task` (spatial, learn, kb,
    settings, seed, items, say, planner).
    """
    run = run_task(WorldOnly(kitchen), domain, symbols, task, **options)
    verdict = judge(kitchen.truth, symbols, run.report.goals, run.doors)
    run.log.add("verdict", **verdict.to_json())
    return TaskResult(run, verdict)


__all__ = ["JudgedWorld", "TaskResult", "judged_task"]
