"""How an episode ended: its status, its report, and the error an unreached goal raises."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

from groundsym.errors import ExecutionError
from groundsym.pddl.plan import Goal

from ..episode import summary_line
from .monitor import Discrepancy


class EpisodeStatus(enum.StrEnum):
    """How an episode can end."""

    REACHED = "reached"
    UNSOLVABLE = "unsolvable"
    PLANNER_TIMEOUT = "planner-timeout"
    PLANNER_ERROR = "planner-error"
    REPLAN_BOUND = "replan-bound"
    NO_PROGRESS = "no-progress"
    STEP_BOUND = "step-bound"


@dataclass(frozen=True, slots=True)
class EpisodeReport:
    """How an episode ended: status, whether the robot believes it reached its goal, why not."""

    task: str
    status: EpisodeStatus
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
            "goals": [str(g) for g in self.goals],
            "unmet": [str(g) for g in self.unmet],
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


class EpisodeFailedError(ExecutionError):
    """An episode ended without reaching its goal; ``report`` says what failed and why."""

    def __init__(self, report: EpisodeReport) -> None:
        self.report = report
        super().__init__(report.message)


def require_success(report: EpisodeReport) -> EpisodeReport:
    """Return report when it reached its goal; raise EpisodeFailedError otherwise."""
    if not report.success:
        raise EpisodeFailedError(report)
    return report
