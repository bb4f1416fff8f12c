"""End to end in the PyBullet kitchen: set-table and stow-away, judged by the ground truth.

As in ``groundsym demo``: the robot learns in the kitchen it then works in (the
operator's demonstrations, grounding with the scripted teacher), then sets the table
and stows everything away again.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.physics]


@pytest.fixture(scope="module")
def planner() -> Iterator[Any]:
    from executive.planning import Planner

    with Planner(backend="direct") as p:
        yield p


def learn_and_work(seed: int, planner: Any, faults: str | None = None) -> tuple[Any, list[Any]]:
    """Return the symbols and, for set-table then stow-away, (result, truth after it).

    Faults, if any, start after the demonstrations (the operator's chores are nominal).
    """
    from executive.cli.demo import DEMO_EPISODES, DEMO_LOCATIONS
    from executive.cli.judge import judged_task
    from executive.task import shipped_domain
    from groundsym.grounding import ground
    from groundsym.grounding.teacher import OracleTeacher, confirm
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory
    from groundsym.pddl import extend_domain, load_domain
    from sim.faults import FaultSettings
    from sim.kitchen import Kitchen
    from sim.operator import explore

    kb = KnowledgeBase.default()
    results: list[Any] = []
    with Kitchen(seed=seed) as kitchen:
        observations = explore(kitchen, DEMO_EPISODES, np.random.default_rng([seed, 11]))
        oracle = OracleTeacher(dict(kitchen.truth.places))
        memory = SpatialMemory()
        memory.add_many(observations)
        table = confirm(ground(memory, kb, DEMO_LOCATIONS), oracle, everything=True)
        domain = extend_domain(load_domain(shipped_domain()), table.symbols)
        if faults:
            kitchen.faults = FaultSettings.parse(faults)
        for task in ("set-table", "stow-away"):
            result = judged_task(
                kitchen,
                domain,
                table,
                task,
                spatial=memory,
                learn=memory.add_many,
                kb=kb,
                seed=seed,
                planner=planner,
            )
            results.append((result, kitchen.truth))
            if not result.success:
                break  # nothing to stow away when the table was not set
        results.append(list(kitchen.fault_log))
    return table, results


def test_set_table_then_stow_away_reach_their_goals_in_the_truth(planner: Any) -> None:
    symbols, results = learn_and_work(0, planner)
    assert {"fridge", "table", "counter"} <= set(symbols.names())
    assert len(results) == 3, results[0][0].summary()
    (set_table, truth1), (stow_away, truth2), _ = results
    assert set_table.success, set_table.summary()
    table_place = truth1.place_at(symbols.get("table").mean)
    items = [g.fact[1] for g in set_table.report.goals if g.positive and g.fact[0] == "at"]
    assert len(items) >= 3
    assert all(truth1.place_of(item) == table_place for item in items)
    assert stow_away.success, stow_away.summary()
    assert all(truth2.place_of(item) != table_place for item in items)
    assert not any(truth2.open.values())
    # The robot kept learning: each pickup and putdown it made went into memory.
    made = [
        s for s in set_table.log.events("step") if s["success"] and s["skill"] in ("pick", "place")
    ]
    assert made and set_table.log.events("end")[0]["learned"] >= len(made)


def test_slipping_grasps_are_recovered(planner: Any) -> None:
    _, results = learn_and_work(0, planner, faults="slip=0.5")
    *episodes, fired = results
    set_table = episodes[0][0]
    assert set_table.success, set_table.summary()
    assert any(f.startswith("slip") for f in fired), fired
    slipped = [s for s in set_table.log.events("step") if s["reason"] == "slipped"]
    assert set_table.report.replans >= len(slipped)
