"""The episode benchmark is deterministic: same seeds, same logs; on Dask, same outcomes."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.physics]


@pytest.fixture(scope="module")
def planner() -> Iterator[Any]:
    from executive.planning import Planner

    with Planner(backend="direct") as p:
        yield p


def logs_of(seed: int, planner: Any) -> list[str]:
    """Return the normalised logs (wall times out) of set-table then stow-away in a kitchen."""
    from benchmarks.episode_logs import normalised
    from benchmarks.episodes import TASKS, prepared_robot, run_prepared
    from sim.kitchen import Kitchen

    robot = prepared_robot(0)
    memory = robot.memory.copy()
    out = []
    with Kitchen(seed=seed) as kitchen:
        for task in TASKS:
            result = run_prepared(robot, kitchen, memory, task, seed, planner)
            out.append(normalised(result.log.to_text()))
    return out


def test_the_same_seeds_give_byte_identical_episode_logs(planner: Any) -> None:
    first, second = logs_of(3, planner), logs_of(3, planner)
    assert first == second
    assert '"event": "household"' in first[0] and '"event": "verdict"' in first[1]
    assert logs_of(4, planner) != first  # another layout is another episode


def test_episodes_on_a_dask_worker_give_the_serial_outcomes() -> None:
    from benchmarks.episodes import Job, run_jobs

    jobs = [Job(0, "nominal", 5)]
    robots = [(0, None)]
    serial_robots, serial = run_jobs(jobs, robots)
    dask_robots, on_dask = run_jobs(jobs, robots, workers=1)

    def timeless(outcomes: list[Any]) -> list[Any]:
        return [dataclasses.replace(o, wall=0.0) for o in outcomes]

    assert len(serial) == 2 and timeless(serial) == timeless(on_dask)
    assert [dataclasses.replace(r, seconds=0.0) for r in serial_robots] == [
        dataclasses.replace(r, seconds=0.0) for r in dask_robots
    ]
