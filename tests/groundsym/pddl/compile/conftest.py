"""Shared fixtures of the compiler tests: unified-planning reads what for_planner writes."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from unified_planning.io import PDDLReader

from groundsym.pddl import PlannerTask


@pytest.fixture
def read_with_up(tmp_path: Path) -> Callable[[PlannerTask], object]:
    """Return a function that has unified-planning read a planner task's texts."""

    def read(task: PlannerTask) -> object:
        (tmp_path / "d.pddl").write_text(task.domain_text)
        (tmp_path / "p.pddl").write_text(task.problem_text)
        return PDDLReader().parse_problem(str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"))

    return read
