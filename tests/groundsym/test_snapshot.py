"""World states: world.json round trips, consistency checks, snapshots of memory."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from groundsym.errors import UnknownNameError
from groundsym.observation import Observation
from groundsym.snapshot import (
    ObjectState,
    WorldFileError,
    WorldState,
    WorldStateError,
    snapshot,
)
from groundsym.symbols import LocationSymbol, SymbolTable

PLACES = {
    "fridge": ("in", (0.0, 0.0, 1.0)),
    "cupboard": ("in", (1.0, 0.0, 1.5)),
    "table": ("on", (2.0, 1.0, 0.78)),
}


def kitchen_symbols() -> SymbolTable:
    """One 5 cm Gaussian per place."""
    symbols = []
    for index, (name, (function, mean)) in enumerate(PLACES.items()):
        symbols.append(
            LocationSymbol(
                name,
                0.9,
                function,
                np.ones(1),
                np.array([mean]),
                np.array([np.eye(3) * 0.05**2]),
                {},
                f"c{index}",
            )
        )
    return SymbolTable(tuple(symbols))


class FakeMemory:
    def __init__(self, latest: Mapping[str, Observation]) -> None:
        self.latest = dict(latest)

    def latest_observations(self) -> dict[str, Observation]:
        return dict(self.latest)


def seen(cls: str, name: str, at: tuple[float, float, float]) -> Observation:
    return Observation.isotropic(cls, np.array(at), 0.01, "putdown", object=name)


def state() -> WorldState:
    return WorldState(
        (
            ObjectState("cup-1", "cup", "table", np.array([2.0, 1.0, 0.8])),
            ObjectState("milk-1", "milk", None, None),
        ),
        {"fridge": True, "cupboard": False},
        {"hand": "milk-1"},
    )


def test_world_json_round_trips_through_a_file(tmp_path: Path) -> None:
    path = tmp_path / "world.json"
    state().save(path)
    document = json.loads(path.read_text())
    assert document["objects"][0] == {
        "name": "cup-1",
        "class": "cup",
        "at": "table",
        "position": [2.0, 1.0, 0.8],
    }
    assert document["holding"] == {"hand": "milk-1"}
    assert WorldState.load(path) == state()
    assert [p.name for p in tmp_path.iterdir()] == ["world.json"]  # no temporary file left


def test_snapshot_puts_each_object_at_the_symbol_holding_its_latest_observation() -> None:
    memory = FakeMemory(
        {
            "milk-1": seen("milk", "milk-1", (0.01, 0.0, 1.0)),
            "cup-1": seen("cup", "cup-1", (2.0, 1.02, 0.78)),
            "spoon-1": seen("spoon", "spoon-1", (5.0, 5.0, 0.0)),
        }
    )
    world = snapshot(memory, kitchen_symbols())
    assert [(o.name, o.cls, o.at) for o in world.objects] == [
        ("cup-1", "cup", "table"),
        ("milk-1", "milk", "fridge"),
        ("spoon-1", "spoon", None),
    ]
    assert world.get("cup-1").position == pytest.approx([2.0, 1.02, 0.78])
    assert dict(world.open) == {"fridge": False, "cupboard": False}
    assert dict(world.holding) == {"hand": None}


def test_snapshot_takes_open_containers_and_held_objects_from_the_caller() -> None:
    memory = FakeMemory({"milk-1": seen("milk", "milk-1", (0.0, 0.0, 1.0))})
    world = snapshot(
        memory,
        kitchen_symbols(),
        hands=("left", "right"),
        open={"fridge": True},
        holding={"left": "milk-1"},
    )
    assert world.get("milk-1").at is None
    assert dict(world.holding) == {"left": "milk-1", "right": None}
    assert world.open["fridge"] is True
    with pytest.raises(UnknownNameError) as error:
        snapshot(memory, kitchen_symbols(), open={"fridg": True})
    assert str(error.value) == (
        "unknown container 'fridg' (known: cupboard, fridge). Did you mean 'fridge'?"
    )


def test_snapshot_of_a_real_spatial_memory() -> None:
    from groundsym.memory import SpatialMemory

    memory = SpatialMemory()
    memory.add(seen("milk", "milk-1", (2.0, 1.0, 0.78)))
    memory.add(seen("milk", "milk-1", (0.0, 0.0, 1.0)))  # later: back in the fridge
    world = snapshot(memory, kitchen_symbols())
    assert [(o.name, o.at) for o in world.objects] == [("milk-1", "fridge")]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda: WorldState(
                (ObjectState("cup-1", "cup", "table"), ObjectState("cup-1", "cup", "shelf")),
                {},
                {"hand": None},
            ),
            "object 'cup-1' is listed twice; each object once",
        ),
        (
            lambda: WorldState((ObjectState("cup-1", "cup", "table"),), {}, {"hand": "cup-1"}),
            "'cup-1' is held by 'hand' but also at 'table'; a held object has no location "
            "(set its 'at' to null)",
        ),
        (
            lambda: WorldState((), {}, {"hand": "cup-1"}),
            "hand 'hand' holds 'cup-1', which is not among the objects (none); add it to objects",
        ),
        (
            lambda: WorldState((), {}, {}),
            'a world state needs at least one hand, e.g. {"hand": null}',
        ),
        (
            lambda: ObjectState("Cup 1", "cup"),
            "an object's name must be a lower-case PDDL name (a letter, then letters, digits, "
            "'-' or '_'), got 'Cup 1'",
        ),
        (
            lambda: ObjectState("cup-1", "cup", "table", np.array([1.0, np.nan, 0.0])),
            "the position of 'cup-1' must be 3 finite numbers (m), got [1.0, nan, 0.0]",
        ),
        (
            lambda: WorldState((), {"fridge": "yes"}, {"hand": None}),
            "open['fridge'] must be true or false, got 'yes'",
        ),
    ],
)
def test_inconsistent_states_are_refused(make: object, message: str) -> None:
    with pytest.raises(WorldStateError) as error:
        make()  # type: ignore[operator]
    assert str(error.value) == message


def test_a_malformed_world_file_is_reported_at_its_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "world.json"
    path.write_text('{"objects": [\n  {"name": "cup-1" "class": "cup"}\n]}\n')
    with pytest.raises(WorldFileError) as error:
        WorldState.load(path)
    assert str(error.value) == (
        f"{path}:2:20: expected a JSON world state, expecting ',' delimiter\n"
        '      {"name": "cup-1" "class": "cup"}\n'
        "                       ^"
    )


def test_a_world_file_with_a_wrong_field_names_the_field(tmp_path: Path) -> None:
    path = tmp_path / "world.json"
    path.write_text(json.dumps({"objects": [{"name": "cup-1", "class": "cup", "on": "x"}]}))
    with pytest.raises(WorldFileError) as error:
        WorldState.load(path)
    assert str(error.value) == (
        f"{path}: objects[0] has unknown field 'on' (known: at, class, name, position)"
    )
    with pytest.raises(WorldFileError) as error:
        WorldState.load(tmp_path / "missing.json")
    assert str(error.value) == (
        f"{tmp_path / 'missing.json'}: no such world state file; "
        "make one with `groundsym world snapshot`"
    )
