"""The judge beside the composition root: one task run through the wall, judged by the truth.

The command line and the benchmarks hold the simulated kitchen. :func:`judged_task`
fixes the household's goals from the kitchen's ground truth before the task starts
(:func:`executive.evaluation.household_goals`), hands the executive only
:class:`groundsym.world.WorldOnly` of the kitchen (no ``truth``, no bodies), runs the
task (:func:`executive.task.run_task`), and then — here, outside the executive — reads
the truth again and judges: the household's goals (success, placed elsewhere or
failure), the executive's own goals, and the grounding check. The log gets a
``household`` record (the goals) before the run's records end and a ``verdict`` record
last.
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
from ..evaluation import (
    FAILURE,
    SUCCESS,
    HouseholdVerdict,
    Truth,
    Verdict,
    grounding_check,
    household_goals,
    judge,
    judge_household,
)
from ..execution.report import EpisodeReport
from ..task import TaskRun, run_task


class JudgedWorld(World, Protocol):
    """A world with a ground truth and household homes the judge may read (the kitchen)."""

    @property
    def truth(self) -> Truth:
        """Return the true state of the world."""
        ...

    def stow_homes(self, label: str) -> tuple[str, ...]:
        """Return the household's homes of a class but the table, heaviest first."""
        ...


@dataclass(frozen=True, slots=True)
class TaskResult:
    """One task: the executive's run and the ground truth's verdict on it."""

    run: TaskRun
    verdict: Verdict
    household: HouseholdVerdict | None = None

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
        """Return True when the household's goals hold (the executive's own, for goal lists)."""
        if self.household is not None:
            return self.household.success
        return self.verdict.success

    @property
    def outcome(self) -> str:
        """Return ``success``, ``placed elsewhere`` or ``failure``."""
        if self.household is not None:
            return self.household.outcome
        return SUCCESS if self.verdict.success else FAILURE

    @property
    def cause(self) -> str:
        """Return why the truth disagrees ("" on success)."""
        if self.household is not None:
            return self.household.cause
        return "; ".join(self.verdict.failures)

    def summary(self) -> str:
        """Return the summary line with the truth's verdict."""
        if self.household is not None:
            word = "household: " + self.household.outcome
        else:
            word = "truth agrees" if self.verdict.success else "truth disagrees"
        cause = self.cause
        return f"{self.report.summary} [{word}{': ' + cause if cause else ''}]"


def judged_task(
    kitchen: JudgedWorld,
    domain: Domain,
    symbols: Symbols,
    task: str | Sequence[Goal],
    **options: Any,
) -> TaskResult:
    """Run one task through the wall (:class:`WorldOnly`) and judge it by the kitchen's truth.

    ``set-table`` and ``stow-away`` are judged by the household's goals, fixed from the
    truth now; a list of goals by those goals. ``options`` are those of
    :func:`executive.task.run_task` (spatial, learn, kb, settings, seed, items, say,
    planner).
    """
    goals = None
    if isinstance(task, str):
        goals = household_goals(kitchen.truth, kitchen.stow_homes, task, options.get("items"))
    run = run_task(WorldOnly(kitchen), domain, symbols, task, **options)
    truth = kitchen.truth
    verdict = judge(truth, symbols, run.report.goals, run.doors)
    household = None if goals is None else judge_household(truth, goals, rehomed(run.log))
    record: dict[str, Any] = {"executive_goals": verdict.to_json()}
    if household is not None and goals is not None:
        run.log.add("household", **goals.to_json())
        record = {**household.to_json(), **record}
    else:
        record = {**verdict.to_json(), **record}
    run.log.add("verdict", **record, grounding=grounding_check(truth, symbols))
    return TaskResult(run, verdict, household)


def rehomed(log: EpisodeLog) -> dict[str, str]:
    """Return {object: its new home} for every re-homing the executive logged (last wins)."""
    return {
        str(r["object"]): str(r["new"])
        for r in log.events("rehome")
        if r.get("new") is not None and r.get("object") is not None
    }


__all__ = ["JudgedWorld", "TaskResult", "judged_task"]
