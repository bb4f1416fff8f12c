"""The kitchen implements the World protocol: stands, articulations, actions, checks, truth."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from groundsym.world import FailureReason, World
from sim.kitchen import Kitchen

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def kitchen() -> Iterator[Kitchen]:
    with Kitchen(seed=0) as k:
        yield k


def test_the_kitchen_is_a_world(kitchen: Kitchen) -> None:
    assert isinstance(kitchen, World)
    assert {s.name for s in kitchen.stands()} == {
        "fridge", "counter", "cupboard", "shelf", "shelf2", "table"
    }  # fmt: skip
    assert {(a.name, a.kind, a.stand, a.is_open) for a in kitchen.articulations()} == {
        ("fridge-door", "door", "fridge", False),
        ("cupboard-door", "door", "cupboard", False),
        ("drawer", "drawer", "counter", False),
    }


def test_every_object_starts_in_its_place(kitchen: Kitchen) -> None:
    truth = kitchen.truth
    expected = {o.name: o.place for o in kitchen.scene.objects}
    assert {name: truth.place_of(name) for name in truth.objects} == expected


def test_pick_from_the_fridge_and_put_on_the_table() -> None:
    with Kitchen(seed=1) as k:
        assert k.pick("milk-1").reason == FailureReason.UNREACHABLE  # from the table stand
        assert k.move_to("fridge").success
        closed = k.pick("milk-1")
        assert closed.reason == FailureReason.CLOSED
        assert k.open("fridge-door").success
        picked = k.pick("milk-1")
        assert picked.success, picked.message
        assert k.holding() == "milk-1"
        assert [o.action for o in picked.observations] == ["pickup"]
        assert k.move_to("table").success
        check = k.check_placement("milk", np.array([0.1, -0.35, 0.9]))
        assert check.ok, check.message
        assert check.position is not None
        placed = k.place(check.position)
        assert placed.success, placed.message
        assert placed.position is not None
        assert np.linalg.norm(placed.position - check.position) < 0.005
        assert k.truth.place_of("milk-1") == "table"
        assert k.holding() is None
        assert k.time() > 10.0  # two base moves of ~2.6 m at 0.5 m/s
