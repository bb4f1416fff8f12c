"""A new place at run time: demonstrations start using a second shelf; the symbol is added;
the next stow-away puts things there (scripted world, the real command line and symbols)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scripted_world import Place, ScriptedWorld, kitchen_places, place

from executive.cli import main
from executive.execution.backend import PddlBackend
from executive.execution.loop import Executive, initial_memory
from executive.planning import Planner
from executive.signature import kitchen_signature
from executive.task import shipped_domain
from groundsym.knowledge import KnowledgeBase
from groundsym.observation import Observation
from groundsym.pddl import extend_domain, load_domain
from groundsym.pddl.plan import Goal
from groundsym.store import open_memory
from groundsym.symbols import SymbolTable

HOMES = {"milk": "fridge", "cereal": "cupboard", "pot": "counter", "plate": "shelf"}


def demonstrations(
    places: dict[str, Place], rng: np.random.Generator, homes: dict[str, str], t0: float = 0.0
) -> list[Observation]:
    """Return each class put down and picked up at its home 12 times, then cup and milk on
    the table."""
    out = []
    t = t0
    for _ in range(12):
        for cls, home in homes.items():
            box = places[home]
            for action in ("putdown", "pickup"):
                xy = rng.uniform(box.lo[:2] + 0.05, box.hi[:2] - 0.05)
                mean = [float(xy[0]), float(xy[1]), float(box.lo[2] + 0.05)]
                t += 1.0
                out.append(Observation.isotropic(cls, mean, 0.02, action, "chores", t, f"{cls}-1"))
    table = places["table"]
    for k, cls in enumerate(("cup", "milk")):
        mean = [float(table.centre[0] - 0.15 + 0.3 * k), 0.2, float(table.lo[2] + 0.05)]
        out.append(
            Observation.isotropic(cls, mean, 0.02, "putdown", "breakfast", t + 1, f"{cls}-1")
        )
    return out


def truth_file(places: dict[str, Place], path: Path) -> None:
    boxes = {n: {"min": p.lo.tolist(), "max": p.hi.tolist()} for n, p in places.items()}
    path.write_text(json.dumps(boxes))


@pytest.mark.slow
def test_a_second_shelf_becomes_a_symbol_and_the_next_stow_away_uses_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    places = {p.name: p for p in (*kitchen_places(), place("shelf2", 10.0, z=1.0))}
    rng = np.random.default_rng(5)
    memory, symbols = tmp_path / "m.db", tmp_path / "symbols.json"
    locations = "fridge,table,cupboard,shelf,counter"
    with open_memory(memory, create=True) as store:
        store.add(demonstrations(places, rng, {**HOMES, "cup": "shelf"}))
    ground = ["ground", "--memory", str(memory), "--locations", locations, "-o", str(symbols)]
    assert main(ground) == 0
    assert "shelf2" not in SymbolTable.load(symbols).names()

    # The household starts keeping cups on a second shelf; the robot takes part.
    with open_memory(memory) as store:
        store.add(demonstrations(places, rng, {"cup": "shelf2"}, t0=1000.0))
    assert main(ground) == 0
    assert main(["symbols", "add", "shelf2", "--like", "shelf", "--symbols", str(symbols)]) == 0
    truth = tmp_path / "truth.json"
    truth_file(places, truth)
    assert main(["symbols", "confirm", "--symbols", str(symbols), "--oracle", str(truth)]) == 0
    capsys.readouterr()
    table = SymbolTable.load(symbols)
    assert "shelf2" in table.names()
    assert places["shelf2"].holds(table.get("shelf2").mean)

    # The next stow-away: the cup goes to the second shelf, the milk to the fridge.
    with open_memory(memory) as store:
        latest = store.memory.latest_observations()
        w = ScriptedWorld(
            tuple(places.values()),
            {n: np.array(o.mean) for n, o in latest.items() if n in ("cup-1", "milk-1")},
        )
        domain = extend_domain(load_domain(shipped_domain()), table.symbols)
        kb = KnowledgeBase.default()
        wm = initial_memory(w, table, kb=kb)
        for name in ("cup-1", "milk-1"):
            wm.add_object(name, position=latest[name].mean)
        with Planner(backend="direct") as planner:
            backend = PddlBackend(domain, table, memory=store.memory, kb=kb, planner=planner)
            report = Executive(w, wm, backend, kitchen_signature(domain), learn=store.add).run(
                "stow-away"
            )
        assert report.success, report.message
        assert Goal(("at", "cup-1", "shelf2")) in report.goals
        assert w.truth()["cup-1"] == "shelf2" and w.truth()["milk-1"] == "fridge"
        assert store.memory.latest_observations()["cup-1"].action == "putdown"
