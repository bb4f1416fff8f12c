"""The worlds the project ships keep the World contract (groundsym.world_check.check_world).

The PyBullet kitchen and the scripted world of the executive's tests are each probed
through the protocol alone, beside a twin built from the same seed; the instance names
come from each world's truth, which only the test (never the robot) reads.
"""

from __future__ import annotations

import pytest

from groundsym.world_check import check_world


@pytest.mark.physics
@pytest.mark.slow
def test_kitchen_meets_the_world_contract() -> None:
    from sim.kitchen import Kitchen

    with Kitchen(seed=3) as kitchen, Kitchen(seed=3) as twin:
        names = tuple(name for name, _ in kitchen.objects())
        stands = tuple(s.name for s in kitchen.stands())
        report = check_world(kitchen, twin=twin, names=names, seed_note="Kitchen(seed=3)")
        assert kitchen.holding() is None or not report.put_back
    assert report.stands == stands  # every stand of the map can be reached
    assert report.perceived, "the robot saw nothing from any stand"
    assert set(report.perceived) <= set(names)
    assert report.twin


def test_scripted_world_meets_the_world_contract() -> None:
    from tests.executive.scripted_world import world

    objects = {"milk-1": "fridge", "cup-1": "table", "plate-1": "table", "jam-1": "cupboard"}
    scripted, twin = world(objects), world(objects)
    report = check_world(scripted, twin=twin, names=tuple(objects), seed_note="scripted world")
    assert report.stands == tuple(s.name for s in scripted.stands())
    assert set(report.perceived) == {"cup-1", "plate-1"}  # the fridge and cupboard are closed
    assert report.picked in report.perceived
    assert report.put_back
    assert scripted.holding() is None
    assert scripted.truth() == {
        "milk-1": "fridge",
        "cup-1": "table",
        "plate-1": "table",
        "jam-1": "cupboard",
    }
