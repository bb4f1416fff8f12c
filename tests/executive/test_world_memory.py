"""The world memory: beliefs over symbols, search by belief, doors, the hand, PDDL facts."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KITCHEN
from scripted_world import (
    CAMERA_HEIGHT,
    DoorMove,
    at,
    box_symbols,
    kitchen_places,
    look_at,
    perspective,
    world,
)

from executive.execution.loop import initial_memory
from executive.signature import kitchen_signature
from executive.skills import SkillContext, articulate, pick
from executive.world_memory import (
    ELSEWHERE,
    MISS_FACTOR,
    PRIOR_FLOOR,
    ObjectBelief,
    WorldMemory,
    class_of,
    fused,
    memory_prior,
    spread_of,
)
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.pddl import load_domain
from groundsym.world import Perception, View

SIGNATURE = kitchen_signature(load_domain(KITCHEN))


def milk_prior(cls: str) -> dict[str, float]:
    return {"fridge": 0.6, "counter": 0.3, "table": 0.1} if cls == "milk" else {}


def test_class_of_strips_the_instance_number() -> None:
    assert class_of("milk-1") == "milk"
    assert class_of("ice-cream-12") == "ice-cream"
    assert class_of("shelf2") == "shelf2"


def test_belief_is_normalised_and_validated() -> None:
    b = ObjectBelief("milk-1", "milk", {"fridge": 3.0, "table": 1.0})
    assert b.belief == {"fridge": 0.75, "table": 0.25}
    assert b.place == "fridge"
    with pytest.raises(ValueError, match="belief of milk-1 must be non-negative"):
        ObjectBelief("milk-1", "milk", {"fridge": float("nan")})
    with pytest.raises(ValueError, match="an object needs a name and a class"):
        ObjectBelief("", "milk", {})


def test_an_object_at_a_position_is_at_the_symbol_holding_it() -> None:
    places = kitchen_places()
    wm = WorldMemory(box_symbols(places), prior=milk_prior)
    assert wm.add_object("milk-1", position=at(places, "counter")).place == "counter"
    # Outside every region: a spot of its own, the prior kept for when it is gone from it.
    milk = wm.add_object("milk-2", position=[50.0, 50.0, 0.0])
    assert milk.place == ELSEWHERE and milk.spot and milk.confirmed
    assert max(milk.belief, key=lambda k: milk.belief[k]) == "fridge"
    facts = wm.facts(SIGNATURE)
    assert ("at", "milk-2", ELSEWHERE) in facts and ("accessible", ELSEWHERE) in facts
    assert wm.to_world_state().get("milk-2").at == ELSEWHERE
    # Without a position the class prior decides.
    assert wm.add_object("milk-3").place == "fridge"


def test_an_object_gone_from_its_spot_falls_back_to_the_prior() -> None:
    places = kitchen_places()
    wm = WorldMemory(box_symbols(places), prior=milk_prior)
    spot = np.array([3.0, 0.2, 0.8])  # between the table and the counter, no region's
    wm.add_object("milk-1", position=spot)
    seen_elsewhere = Perception((), views=())
    assert wm.perceived(seen_elsewhere) == []  # nothing was in view: still there
    assert wm.place_of("milk-1") == ELSEWHERE
    change = wm.missed("milk-1", ELSEWHERE)
    assert (change.before, change.after, change.why) == (ELSEWHERE, "fridge", "not-seen")
    entry = wm.objects["milk-1"]
    assert not entry.spot and entry.position is None and not entry.confirmed
    assert ("accessible", ELSEWHERE) not in wm.facts(SIGNATURE)


def test_facts_give_the_pddl_state() -> None:
    w = world({"milk-1": "fridge", "cup-1": "table"})
    wm = WorldMemory(box_symbols(w.places))
    for name, pos in w.positions.items():
        wm.add_object(name, position=pos)
    wm.tie_doors(w.articulations())
    assert wm.doors == {"fridge": "fridge-door", "cupboard": "cupboard-door"}
    facts = wm.facts(SIGNATURE)
    assert ("at", "milk-1", "fridge") in facts and ("at", "cup-1", "table") in facts
    assert ("handempty", "hand") in facts
    assert ("accessible", "table") in facts and ("accessible", "fridge") not in facts
    wm.open["fridge"] = True
    wm.picked("cup-1")
    facts = wm.facts(SIGNATURE)
    assert ("open", "fridge") in facts and ("accessible", "fridge") in facts
    assert ("holding", "hand", "cup-1") in facts
    assert not any(f[0] == "at" and f[1] == "cup-1" for f in facts)
    state = wm.to_world_state()
    assert state.holding == {"hand": "cup-1"} and state.open["fridge"] is True
    assert state.get("cup-1").at is None and state.get("milk-1").at == "fridge"


def test_not_seen_where_in_view_moves_the_belief_to_the_next_place() -> None:
    w = world({"cup-1": "fridge"})
    wm = WorldMemory(box_symbols(w.places), prior=milk_prior)
    wm.add_object("milk-1", at="fridge")
    wm.tie_doors(w.articulations())
    w.doors_open["fridge-door"] = True
    wm.open["fridge"] = True
    w.move_to("fridge-stand")
    changes = wm.perceived(w.perceive())
    assert [(c.object, c.before, c.after, c.why) for c in changes] == [
        ("cup-1", None, "fridge", "seen"),
        ("milk-1", "fridge", "counter", "not-seen"),
    ]
    # All the mass was at the fridge: the prior (without the fridge) refills the rest.
    belief = wm.objects["milk-1"].belief
    assert belief["fridge"] == pytest.approx(MISS_FACTOR)
    floor = PRIOR_FLOOR / 4  # four places left besides the fridge
    counter = (1 - PRIOR_FLOOR) * 0.75 + floor
    assert belief["counter"] == pytest.approx((1 - MISS_FACTOR) * counter)
    assert belief["table"] == pytest.approx((1 - MISS_FACTOR) * ((1 - PRIOR_FLOOR) * 0.25 + floor))
    assert belief["shelf"] == pytest.approx((1 - MISS_FACTOR) * floor)


def test_a_closed_door_proves_nothing() -> None:
    w = world({})
    wm = WorldMemory(box_symbols(w.places), prior=milk_prior)
    wm.add_object("milk-1", at="fridge")
    wm.tie_doors(w.articulations())
    w.move_to("fridge-stand")
    perception = w.perceive()
    assert perception.views  # the robot looked at the fridge's door
    assert wm.perceived(perception) == []
    assert wm.objects["milk-1"].belief == {"fridge": 1.0}


def test_a_place_out_of_view_proves_nothing() -> None:
    w = world({})
    wm = WorldMemory(box_symbols(w.places), prior=milk_prior)
    wm.add_object("milk-1", at="counter")
    w.move_to("table-stand")
    assert wm.perceived(w.perceive()) == []
    assert wm.place_of("milk-1") == "counter"


def test_seen_objects_follow_their_observation() -> None:
    places = kitchen_places()
    wm = WorldMemory(box_symbols(places))
    wm.add_object("cup-1", at="table")
    seen = Observation.isotropic("cup", at(places, "shelf"), 0.01, object="cup-1")
    changes = wm.perceived(Perception((seen,)))
    assert [(c.before, c.after) for c in changes] == [("table", "shelf")]


def test_memory_prior_mixes_memory_and_knowledge_base() -> None:
    places = kitchen_places()
    symbols = box_symbols(places)

    class Mixture:
        weights = np.array([1.0, 1.0, 2.0])
        means = np.array([at(places, "counter"), at(places, "counter"), at(places, "shelf")])

    class Memory:
        def mixture(self, label: str) -> Mixture:
            if label != "cup":
                raise KeyError(label)
            return Mixture()

    kb = KnowledgeBase.default()
    prior = memory_prior(Memory(), symbols, kb, memory_share=0.5)
    cup = prior("cup")
    p_kb = kb.p_restricted("cup", list(symbols.names()))
    total = sum(p_kb.values())
    # Memory: half the cup's weight on the counter, half on the shelf.
    assert cup["shelf"] == pytest.approx(0.5 * 0.5 + 0.5 * p_kb["shelf"] / total)
    assert cup["counter"] == pytest.approx(0.5 * 0.5 + 0.5 * p_kb["counter"] / total)
    assert cup["table"] == pytest.approx(0.5 * p_kb["table"] / total)
    assert sum(cup.values()) == pytest.approx(1.0)
    milk = prior("milk")  # no memory of milk: the knowledge base alone
    assert max(milk, key=milk.__getitem__) == "fridge"
    assert sum(milk.values()) == pytest.approx(1.0)


def test_doors_start_believed_closed_and_follow_only_what_is_seen() -> None:
    w = world({})
    w.doors_open["fridge-door"] = True  # truly open from the start
    wm = WorldMemory(box_symbols(w.places))
    wm.tie_doors(w.articulations())
    assert wm.door_open == {"fridge-door": False, "cupboard-door": False}
    assert wm.open == {"fridge": False, "cupboard": False}
    w.move_to("table-stand")
    wm.perceived(w.perceive())
    assert wm.open["fridge"] is False  # out of view: still believed closed
    w.move_to("fridge-stand")
    perception = w.perceive()
    assert perception.seen_open("fridge-door") is True
    assert wm.saw_doors(perception) == {"fridge-door": True}
    assert wm.open["fridge"] is True and wm.accessible("fridge")
    assert wm.saw_doors(perception) == {}  # nothing new


def test_a_door_closed_out_of_view_is_believed_open_until_the_robot_sees_it() -> None:
    # The robot opens the fridge, then picks the cup at the table; meanwhile a person
    # closes the fridge behind its back.
    w = world({"cup-1": "table"}, door_moves=[DoorMove(2, "fridge-door")])
    wm = WorldMemory(box_symbols(w.places))
    wm.add_object("cup-1", position=w.positions["cup-1"])
    wm.tie_doors(w.articulations())
    ctx = SkillContext(w, wm, np.random.default_rng(0))
    assert articulate(ctx, "fridge", True).success
    assert pick(ctx, "cup-1", "table", "hand").success
    assert "person closed fridge-door" in w.trace and not w.doors_open["fridge-door"]
    wm.perceived(w.perceive())  # from the table: the fridge is not in view
    assert wm.open["fridge"] is True and ("open", "fridge") in wm.facts(SIGNATURE)
    w.move_to("fridge-stand")
    wm.perceived(w.perceive())
    assert wm.open["fridge"] is False and wm.door_open["fridge-door"] is False
    assert ("open", "fridge") not in wm.facts(SIGNATURE)


def test_a_refusal_as_closed_marks_the_door_of_that_stands_furniture_closed() -> None:
    places = kitchen_places()
    w = world({})
    wm = WorldMemory(box_symbols(places))
    wm.tie_doors(w.articulations())
    wm.believe_door("fridge-door", True)
    assert wm.refused_closed("table-stand", at(places, "table")) is None  # no door there
    assert wm.open["fridge"] is True
    assert wm.refused_closed("fridge-stand", at(places, "fridge")) == "fridge-door"
    assert wm.open["fridge"] is False and not wm.accessible("fridge")


def test_a_seen_objects_position_keeps_the_spread_of_its_observation() -> None:
    places = kitchen_places()
    wm = WorldMemory(box_symbols(places))
    cov = np.diag([0.03**2, 0.01**2, 0.05**2])  # the height's spread is not the floor's
    wm.saw(Observation("cup", at(places, "table"), cov, object="cup-1"))
    assert wm.objects["cup-1"].spread == pytest.approx(0.03)
    assert wm.objects["cup-1"].to_json()["spread"] == pytest.approx(0.03)
    assert spread_of(np.eye(3) * 0.02**2) == pytest.approx(0.02)
    with pytest.raises(
        ValueError, match=r"spread of cup-1 must be a number of metres ≥ 0, got -0.1"
    ):
        ObjectBelief("cup-1", "cup", {"table": 1.0}, spread=-0.1)
    with pytest.raises(ValueError, match="spread of cup-1 must be a number"):
        ObjectBelief("cup-1", "cup", {"table": 1.0}, spread=float("nan"))


def _table_view(plate: np.ndarray, hidden: bool) -> Perception:
    """A look at the table from its stand; hidden: only the plate's centre pixel is in view."""
    eye = np.array([plate[0], plate[1] - 0.8, CAMERA_HEIGHT])
    view = View(look_at(eye, plate), perspective(), np.full((64, 64), 50.0))
    if hidden:
        # Something nearer the camera covers all but the pixel the plate's centre is at.
        cam = view.view @ np.append(plate, 1.0)
        ndc = (view.projection @ cam)[:3] / (view.projection @ cam)[3]
        row, col = int((1 - ndc[1]) / 2 * 64), int((ndc[0] + 1) / 2 * 64)
        depth = np.full((64, 64), 0.3)
        depth[row, col] = 50.0
        view = View(view.view, view.projection, depth)
    return Perception((), views=(view,))


@pytest.mark.parametrize(
    ("hidden", "size_known", "lowered"),
    [(False, True, True), (True, True, False), (True, False, True)],
)
def test_a_spot_mostly_hidden_behind_a_nearer_object_proves_nothing(
    hidden: bool, size_known: bool, lowered: bool
) -> None:
    # The robot put the plate down behind a cereal box: from the table's stand its centre
    # shows between the box and the milk, the rest of it does not, and perception misses
    # it. Its last known position was not really in view.
    places = kitchen_places()
    wm = WorldMemory(box_symbols(places), prior=milk_prior)
    plate = at(places, "table")
    wm.add_object("plate-1", position=plate, spread=0.005)
    if size_known:
        wm.sizes["plate"] = np.array([0.24, 0.24, 0.022])
    entry = wm.objects["plate-1"]
    perception = _table_view(plate, hidden)
    assert perception.covers(plate)  # the centre alone was in view either way
    assert wm.in_sight(entry, perception) is lowered
    wm.perceived(perception)
    assert (wm.place_of("plate-1") == "table") is not lowered
    assert wm.confirmed("plate-1") is not lowered


def test_a_vague_sighting_near_a_known_position_is_averaged_a_far_one_replaces_it() -> None:
    places = kitchen_places()
    put = at(places, "table")
    wm = WorldMemory(box_symbols(places))
    wm.add_object("plate-1", position=put, spread=0.005)
    old = wm.objects["plate-1"]
    # Mostly hidden, the plate is seen 10 cm off with a 10 cm spread: it stays put.
    vague = Observation.isotropic("plate", put + np.array([-0.1, 0.0, 0.0]), 0.1, object="plate-1")
    position, spread = fused(old, vague)
    assert float(np.linalg.norm(position - put)) < 0.001
    assert spread == pytest.approx(0.005)
    wm.saw(vague)
    assert float(np.linalg.norm(wm.objects["plate-1"].position - put)) < 0.001
    # Seen sharply 20 cm off, it has moved: the sighting replaces the position.
    moved = Observation.isotropic("plate", put + np.array([0.2, 0.0, 0.0]), 0.01, object="plate-1")
    position, spread = fused(wm.objects["plate-1"], moved)
    assert np.allclose(position, put + np.array([0.2, 0.0, 0.0])) and spread == pytest.approx(0.01)
    # Two sharp sightings 1 cm apart are averaged by their variances.
    again = Observation.isotropic("plate", put + np.array([0.21, 0.0, 0.0]), 0.01, object="plate-1")
    wm.saw(moved)
    position, spread = fused(wm.objects["plate-1"], again)
    assert position[0] == pytest.approx(put[0] + 0.205)
    assert spread == pytest.approx(0.01 / np.sqrt(2))


def test_places_from_the_long_term_memory_are_remembered_until_seen_or_handled() -> None:
    w = world({"cup-1": "shelf", "milk-1": "fridge"})
    places = w.places
    spatial = SpatialMemory()
    for name, where in (("cup-1", "table"), ("milk-1", "fridge")):
        spatial.add(
            Observation.isotropic(class_of(name), at(places, where), 0.01, "putdown", object=name)
        )
    wm = initial_memory(w, box_symbols(places), spatial=spatial)
    assert wm.place_of("cup-1") == "table" and wm.confirmed("cup-1")
    assert wm.remembered == {"cup-1", "milk-1"}
    assert not wm.confirmed_now("cup-1")
    wm.perceived(
        Perception((Observation.isotropic("cup", at(places, "shelf"), 0.01, object="cup-1"),))
    )
    assert wm.confirmed_now("cup-1") and wm.remembered == {"milk-1"}
    wm.picked("milk-1")
    assert wm.remembered == set()
