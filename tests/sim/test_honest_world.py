"""The kitchen tells the robot only what it could sense (groundsym.world's honest protocol).

Picks at a believed pose, noisy own observations, doors and drawers as map geometry whose
state is seen, the map's placement check, the miss fault, and messages that name only
objects the robot has perceived.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from groundsym.errors import UnknownNameError
from groundsym.world import GRASP_TOLERANCE, FailureReason, WorldOnly
from sim.bullet import p
from sim.faults import FaultSettings
from sim.kitchen import Kitchen
from sim.objects import object_class
from sim.sight import redact

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def kitchen() -> Iterator[Kitchen]:
    """A kitchen for checks that change nothing in it."""
    with Kitchen(seed=0) as k:
        yield k


def _at(position: np.ndarray) -> str:
    return f"({position[0]:.2f}, {position[1]:.2f}, {position[2]:.2f})"


def test_the_kitchen_passes_through_world_only(kitchen: Kitchen) -> None:
    world = WorldOnly(kitchen)
    assert {s.name for s in world.stands()} == {s.name for s in kitchen.stands()}
    assert not hasattr(world, "truth") and not hasattr(world, "pick_named")


def test_a_blind_pick_at_a_stale_pose_finds_nothing() -> None:
    with Kitchen(seed=0) as k:
        assert k.move_to("shelf").success
        seen = {o.object: o.mean for o in k.perceive().observations}
        believed = seen["cup-1"]
        # A person moves the cup to the table while the robot is not looking.
        table = k.truth.places["table"]
        spot = k.check_placement("cup", np.array([0.0, -0.35, table.lo[2] + 0.1]))
        assert spot.ok and spot.position is not None
        body = k.things["cup-1"].body
        p.resetBasePositionAndOrientation(
            body, spot.position.tolist(), (0, 0, 0, 1), physicsClientId=k.client
        )
        picked = k.pick("cup", believed)
        assert (picked.success, picked.reason) == (False, FailureReason.NOT_FOUND)
        assert picked.message == f"nothing to grasp at {_at(believed)}"
        assert k.holding() is None
        # Where it really is, within the tolerance, the same pick succeeds (from the table).
        assert k.move_to("table").success
        off = spot.position + np.array([0.0, 0.8, 0.0]) * GRASP_TOLERANCE
        assert k.pick("cup", off).success
        assert k.holding() == "cup-1"


def test_a_pick_of_the_wrong_class_fails_and_names_only_what_was_seen() -> None:
    with Kitchen(seed=0) as k:
        assert k.move_to("counter").success
        bowl = k.truth.position("bowl-1")
        blind = k.pick("cup", bowl)
        assert blind.reason == FailureReason.GRASP_FAILED
        assert blind.message == f"no cup to grasp at {_at(bowl)}: the fingers closed on an object"
        assert "bowl-1" not in k.perceived_names
        seen = {o.object: o.mean for o in k.perceive().observations}
        assert "bowl-1" in seen and "bowl-1" in k.perceived_names
        looked = k.pick("cup", seen["bowl-1"])
        assert looked.reason == FailureReason.GRASP_FAILED
        assert looked.message.endswith(": the fingers closed on bowl-1")
        assert k.holding() is None
        assert k.move_to("table").success  # out of view once the base has moved
        again = k.move_to("counter")
        assert again.success
        assert k.pick("cup", bowl).message.endswith("closed on an object")


def test_a_put_down_names_a_neighbour_only_once_it_was_seen() -> None:
    with Kitchen(seed=0) as k:
        assert k.move_to("shelf").success
        assert k.pick("cup", k.truth.position("cup-1")).success
        assert k.move_to("counter").success
        bowl = k.truth.position("bowl-1")
        blind = k.place(bowl + np.array([0.0, 0.0, 0.05]))
        assert blind.reason == FailureReason.OCCUPIED
        assert blind.message == "cannot put cup-1 down: an object is there"  # it holds cup-1
        k.perceive()
        seen = k.place(bowl + np.array([0.0, 0.0, 0.05]))
        assert seen.message == "cannot put cup-1 down: bowl-1 is there"
        assert k.perceived_names >= {"cup-1", "bowl-1"}
        assert "milk-1" not in k.perceived_names  # shut in the fridge all along


def test_redact_replaces_whole_names_only() -> None:
    assert redact("cup-1 is in the way of cup-10", ["cup-1"]) == (
        "an object is in the way of cup-10"
    )
    assert redact("too close to milk-1", ["milk-1", "milk"]) == "too close to an object"
    assert redact("moved to table", []) == "moved to table"


def test_own_observations_are_drawn_from_the_covariance_they_state(kitchen: Kitchen) -> None:
    thing = kitchen.things["cup-1"]
    truth = kitchen.truth.position("cup-1")
    hand = kitchen._hand
    observations = [(hand.observation(thing, truth, "pickup"), truth) for _ in range(500)]
    with Kitchen(seed=1) as k:
        assert k.move_to("shelf").success
        for _ in range(3):
            before = k.truth.position("cup-1")
            picked = k.pick("cup", before)
            assert picked.success, picked.message
            (pickup,) = picked.observations
            assert picked.position is not None
            assert np.array_equal(picked.position, pickup.mean)
            assert not np.array_equal(pickup.mean, before)
            observations.append((pickup, before))
            spot = k.check_placement("cup", before)
            assert spot.ok and spot.position is not None, spot.message
            placed = k.place(spot.position)
            assert placed.success, placed.message
            (putdown,) = placed.observations
            assert placed.position is not None and np.array_equal(placed.position, putdown.mean)
            observations.append((putdown, k.truth.position("cup-1")))
    squared = [
        float((o.mean - true) @ np.linalg.solve(o.cov, o.mean - true)) for o, true in observations
    ]
    assert len(squared) >= 506
    assert np.mean(squared) == pytest.approx(3.0, rel=0.1)


def test_articulations_are_map_geometry_and_their_state_is_seen() -> None:
    with Kitchen(seed=0) as k:
        before = k.articulations()
        truth = k.truth
        assert all(not hasattr(a, "is_open") for a in before)
        for a in before:
            assert k.move_to(a.stand).success
            behind = truth.places[a.name if a.kind == "drawer" else a.stand].centre
            for is_open in (False, True):
                for target in (None, behind):
                    seen = k.perceive(target)
                    assert seen.seen_open(a.name) is is_open, (a.name, target, is_open)
                if not is_open:
                    assert k.open(a.name).success
            assert k.close(a.name).success
            # The map did not move with the door: the handle closed, as before.
            k.open(a.name)
            after = {b.name: b for b in k.articulations()}
            assert np.array_equal(after[a.name].position, a.position)
            k.close(a.name)
        assert k.move_to("shelf").success
        assert k.perceive().articulations == ()  # no door in view: none reported


def test_the_map_ignores_objects_and_takes_every_door_open() -> None:
    with Kitchen(seed=0) as k:
        milk = k.truth.position("milk-1")  # in the shut fridge, and the milk is there
        on_map = k.check_on_map("juice", milk)
        assert on_map.ok, on_map.message
        assert on_map.message == "reachable from fridge"
        assert on_map.support == "fridge"
        assert not k.check_placement("juice", milk).ok  # the truth: shut, and taken
        assert k.move_to("counter").success
        assert k.open("drawer").success
        knife = k.truth.position("knife-1")
        assert k.close("drawer").success
        real = k.check_placement("knife", knife)  # the drawer is shut: its bottom is not there
        assert (real.ok, real.reason) == (False, FailureReason.NOT_SUPPORTED)
        inside = k.check_on_map("knife", knife)
        assert inside.ok, inside.message
        assert inside.position is not None and abs(inside.position[2] - knife[2]) < 0.01
        assert inside.support == "counter"  # the drawer is the counter's


def test_the_map_check_snaps_onto_the_surface_and_refuses_the_floor(kitchen: Kitchen) -> None:
    table = kitchen.truth.places["table"]
    check = kitchen.check_on_map("cup", np.array([0.0, -0.35, table.lo[2] + 0.2]))
    assert check.ok and check.position is not None
    assert check.position[2] == pytest.approx(table.lo[2] + 0.0475, abs=0.003)
    assert check.support == "table"
    floor = kitchen.check_on_map("cup", np.array([0.0, -1.4, 0.3]))
    assert (floor.supported, floor.reason, floor.support) == (
        False,
        FailureReason.NOT_SUPPORTED,
        "",
    )
    far = kitchen.check_on_map("cup", np.array([0.0, 0.15, table.lo[2] + 0.05]))
    assert far.supported and far.free and not far.reachable
    assert far.reason == FailureReason.UNREACHABLE and far.support == "table"
    bad = kitchen.check_on_map("cup", np.array([0.0, np.nan, 0.8]))
    assert (bad.ok, bad.reason) == (False, FailureReason.UNKNOWN)
    assert bad.message == "bad position array([0. , nan, 0.8])"


def test_model_size_is_the_class_shape(kitchen: Kitchen) -> None:
    size = kitchen.model_size("cup")
    assert size.shape == (3,) and not size.flags.writeable
    assert np.array_equal(size, object_class("cup").size)
    with pytest.raises(UnknownNameError, match="unknown object class 'spoon'"):
        kitchen.model_size("spoon")


def test_a_miss_rate_of_one_hides_every_object_but_not_the_doors() -> None:
    with Kitchen(seed=0) as k:
        assert k.move_to("counter").success
        plain = k.perceive()
        assert {o.object for o in plain.observations} >= {"bowl-1", "plate-1", "pot-1"}
        k.faults = FaultSettings(miss=1.0)
        blind = k.perceive()
        assert blind.observations == ()
        assert blind.views and blind.seen_open("drawer") is False
        assert sum(entry.startswith("miss: ") for entry in k.fault_log) == len(plain.observations)


def test_misses_drop_detections_and_change_nothing_else() -> None:
    with (
        Kitchen(seed=0, faults=FaultSettings(miss=0.0)) as none,
        Kitchen(seed=0, faults=FaultSettings(miss=0.5)) as some,
    ):
        dropped = 0
        for stand in ("counter", "shelf"):
            assert none.move_to(stand).success and some.move_to(stand).success
            for _ in range(2):
                full = {o.object: o.mean for o in none.perceive().observations}
                part = {o.object: o.mean for o in some.perceive().observations}
                assert set(part) <= set(full)
                assert all(np.array_equal(mean, full[name]) for name, mean in part.items())
                dropped += len(full) - len(part)
        assert none.fault_log == []
        assert dropped > 0 and len(some.fault_log) == dropped
        assert none.truth.time == some.truth.time
