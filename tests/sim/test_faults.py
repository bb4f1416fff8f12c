"""Fault settings parse from the command line; every fault fires, reproducibly from its seed."""

from __future__ import annotations

import pytest

from groundsym.errors import InputError
from groundsym.world import FailureReason
from sim.faults import FaultSettings, FaultSpecError
from sim.kitchen import Kitchen


def test_parse_every_fault() -> None:
    text = "slip=0.2,displace=0.1,door=0.1,clutter=3,missing=0.1,miss=0.3"
    settings = FaultSettings.parse(text)
    assert settings == FaultSettings(
        slip=0.2, displace=0.1, door=0.1, clutter=3, missing=0.1, miss=0.3
    )
    assert settings.any
    assert FaultSettings.parse(str(settings)) == settings


def test_no_faults() -> None:
    assert FaultSettings.parse("") == FaultSettings.parse("none") == FaultSettings()
    assert not FaultSettings().any
    assert str(FaultSettings()) == "none"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("slp=0.2", "unknown fault 'slp' (known: clutter, clutter_place, displace, door, "
                    "miss, missing, slip). Did you mean 'slip'?"),
        ("slip", "expected NAME=VALUE in the fault specification, got 'slip' (names: slip, "
                 "displace, door, clutter, missing, clutter_place, miss)"),
        ("miss=2", "fault miss must be a probability between 0 and 1, got 2.0"),
        ("slip=lots", "fault slip must be a number, got 'lots' (e.g. slip=0.1)"),
        ("slip=1.5", "fault slip must be a probability between 0 and 1, got 1.5"),
        ("clutter=2.5", "fault clutter must be a whole number of objects, got '2.5'"),
        ("clutter=50", "fault clutter must be a whole number of objects from 0 to 20, got 50"),
        ("door=0.1,door=0.2", "fault door is given twice in the fault specification"),
    ],
)  # fmt: skip
def test_bad_specifications_say_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(FaultSpecError) as err:
        FaultSettings.parse(text)
    assert str(err.value) == message
    assert isinstance(err.value, InputError)


def _log(faults: str, seed: int) -> tuple[list[str], dict[str, str | None]]:
    with Kitchen(seed=seed, faults=FaultSettings.parse(faults)) as kitchen:
        truth = kitchen.truth
        return list(kitchen.fault_log), {n: truth.place_of(n) for n in truth.objects}


@pytest.mark.physics
@pytest.mark.slow
def test_missing_objects_are_moved_elsewhere_reproducibly() -> None:
    log, places = _log("missing=0.4", seed=3)
    assert log and all(entry.startswith("missing: ") for entry in log)
    for entry in log:
        name, place = entry.removeprefix("missing: ").split(" moved to ")
        assert places[name] == place
    assert _log("missing=0.4", seed=3) == (log, places)
    assert _log("missing=0.4", seed=4)[0] != log


@pytest.mark.physics
def test_clutter_stands_on_the_table() -> None:
    log, places = _log("clutter=2", seed=5)
    extra = [entry.removeprefix("clutter: ").split(" on ")[0] for entry in log]
    assert len(extra) == 2 and len(places) == 16
    assert all(places[name] == "table" for name in extra)


@pytest.mark.physics
def test_a_slipping_object_falls_back_where_it_came_from() -> None:
    with Kitchen(seed=2, faults=FaultSettings(slip=1.0)) as kitchen:
        assert kitchen.move_to("shelf").success
        assert kitchen.pick("cup", kitchen.truth.position("cup-1")).success
        moved = kitchen.move_to("table")
        assert moved.reason == FailureReason.SLIPPED
        assert moved.message == "cup-1 slipped out of the hand and fell back"  # it held it
        assert kitchen.current_stand() == "shelf"  # the base did not leave
        assert kitchen.holding() is None
        assert kitchen.truth.place_of("cup-1") == "shelf"
        assert kitchen.fault_log[0].startswith("slip: cup-1 dropped at ")


@pytest.mark.physics
def test_a_door_is_closed_behind_the_robot() -> None:
    with Kitchen(seed=2, faults=FaultSettings(door=1.0)) as kitchen:
        kitchen.move_to("fridge")
        assert kitchen.open("fridge-door").success
        assert kitchen.truth.open["fridge-door"]  # not while the robot stands at it
        kitchen.move_to("table")
        assert not kitchen.truth.open["fridge-door"]
        assert kitchen.fault_log == ["door: fridge-door closed at 10.6 s"]


@pytest.mark.physics
def test_a_person_displaces_an_object_reproducibly() -> None:
    def run() -> tuple[list[str], dict[str, str | None]]:
        with Kitchen(seed=2, faults=FaultSettings(displace=1.0)) as kitchen:
            kitchen.move_to("shelf")
            truth = kitchen.truth
            return list(kitchen.fault_log), {n: truth.place_of(n) for n in truth.objects}

    log, places = run()
    assert len(log) == 1 and log[0].startswith("displace: ")
    name, rest = log[0].removeprefix("displace: ").split(" moved to ")
    assert places[name] == rest.split(" at ")[0]
    assert run() == (log, places)


@pytest.mark.physics
def test_a_person_never_takes_an_object_from_behind_a_closed_door() -> None:
    with Kitchen(seed=2, faults=FaultSettings(displace=1.0)) as kitchen:
        truth = kitchen.truth
        shut_in = {
            n for n in truth.objects if truth.place_of(n) in ("fridge", "cupboard", "drawer")
        }
        assert shut_in and not any(truth.open.values())
        for stand in ("shelf", "table", "counter", "shelf2", "table", "shelf"):
            kitchen.move_to(stand)
        moved = [
            line.removeprefix("displace: ").split(" moved to ")[0] for line in kitchen.fault_log
        ]
        assert len(moved) == 6
        assert not shut_in & set(moved)
