"""Problems from a world state: set-table, stow-away, goal lists, extended domains."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from executive.problems import (
    ProblemError,
    home_of,
    make_problem,
    parse_goal,
    set_table_goals,
)
from groundsym.errors import UnknownNameError
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.pddl import (
    And,
    Atom,
    Domain,
    Not,
    Problem,
    extend_domain,
    load_domain,
    parse_domain,
    parse_problem,
    write_domain,
    write_problem,
)
from groundsym.snapshot import ObjectState, WorldState
from groundsym.symbols import LocationSymbol, SymbolTable

KITCHEN = Path(__file__).parents[2] / "domains" / "kitchen.pddl"

#: name -> (function, centre, members of the region)
PLACES = {
    "fridge": ("in", (0.0, 0.0, 1.0), {"milk": 3.0}),
    "cupboard": ("in", (1.0, 0.0, 1.5), {"cup": 2.0, "plate": 2.0}),
    "drawer": ("in", (1.5, 0.0, 0.8), {"knife": 1.0}),
    "table": ("on", (2.0, 1.0, 0.78), {"cup": 4.0, "milk": 1.0}),
    "counter": ("on", (0.5, 1.0, 0.9), {}),
    "shelf": ("on", (3.0, 0.0, 1.6), {"cereal": 1.0}),
}


def kitchen_symbols() -> SymbolTable:
    symbols = []
    for index, (name, (function, mean, members)) in enumerate(PLACES.items()):
        symbols.append(
            LocationSymbol(
                name,
                0.9,
                function,
                np.ones(1),
                np.array([mean]),
                np.array([np.eye(3) * 0.05**2]),
                members,
                f"c{index}",
            )
        )
    return SymbolTable(tuple(symbols))


def centre(place: str) -> np.ndarray:
    return np.array(PLACES[place][1])


def breakfast_on_the_table() -> WorldState:
    return WorldState(
        (
            ObjectState("cereal-1", "cereal", "table", centre("table")),
            ObjectState("cup-1", "cup", "table", centre("table")),
            ObjectState("milk-1", "milk", "table", centre("table")),
            ObjectState("plate-1", "plate", "counter", centre("counter")),
        ),
        {"fridge": False, "cupboard": True, "drawer": False},
        {"hand": None},
    )


@pytest.fixture(scope="module")
def domain() -> Domain:
    return load_domain(KITCHEN)


def goals_of(problem: Problem) -> list[str]:
    goal = problem.goal
    parts = goal.parts if isinstance(goal, And) else (goal,)
    out = []
    for part in parts:
        if isinstance(part, Not):
            assert isinstance(part.arg, Atom)
            out.append(f"(not ({' '.join((part.arg.predicate, *part.arg.args))}))")
        else:
            assert isinstance(part, Atom)
            out.append(f"({' '.join((part.predicate, *part.args))})")
    return out


def facts(problem: Problem) -> set[str]:
    return {f"({' '.join((a.predicate, *a.args))})" for a in problem.facts()}


def test_set_table_states_every_fact_of_the_world_and_parses_back(domain: Domain) -> None:
    state = WorldState(
        (
            ObjectState("cup-1", "cup", "cupboard"),
            ObjectState("cup-2", "cup", "table"),
            ObjectState("milk-1", "milk", "fridge"),
            ObjectState("knife-1", "knife", None),
        ),
        {"fridge": True, "cupboard": False},
        {"hand": "knife-1"},
    )
    problem = make_problem(domain, state, "set-table", symbols=kitchen_symbols())
    # the cup already on the table is the one chosen; plate and cereal are not in the state
    assert goals_of(problem) == ["(at cup-2 table)", "(at knife-1 table)", "(at milk-1 table)"]
    assert facts(problem) == {
        "(at cup-1 cupboard)",
        "(at cup-2 table)",
        "(at milk-1 fridge)",
        "(holding hand knife-1)",
        "(open fridge)",
        "(accessible fridge)",
        "(accessible table)",
        "(accessible counter)",
        "(accessible shelf)",
    }
    types = {o.name: o.type for o in problem.objects}
    assert types["fridge"] == "container" and types["shelf"] == "surface"
    assert types["hand"] == "hand" and types["cup-1"] == "item"
    again = parse_problem(write_problem(problem), domain=domain)
    assert again == problem


def test_named_items_must_exist_and_may_be_objects_or_classes() -> None:
    state = breakfast_on_the_table()
    goals = set_table_goals(state, ["plate-1", "cup"])
    assert [str(g.args) for g in goals if isinstance(g, Atom)] == [
        "('plate-1', 'table')",
        "('cup-1', 'table')",
    ]
    with pytest.raises(ProblemError) as error:
        set_table_goals(state, ["spoon"])
    assert str(error.value) == (
        "no object or class 'spoon' in the world state (classes: cereal, cup, milk, plate; "
        "objects: cereal-1, cup-1, milk-1, plate-1); add it to memory or choose another item"
    )


def test_stow_away_sends_each_item_home_and_closes_every_container(domain: Domain) -> None:
    problem = make_problem(
        domain,
        breakfast_on_the_table(),
        "stow-away",
        symbols=kitchen_symbols(),
        kb=KnowledgeBase.default(),
    )
    # cup: the symbols' members (table excluded, it is being cleared); milk: fridge;
    # cereal: shelf; the plate on the counter stays where it is
    assert goals_of(problem) == [
        "(at cereal-1 shelf)",
        "(at cup-1 cupboard)",
        "(at milk-1 fridge)",
        "(not (open fridge))",
        "(not (open cupboard))",
        "(not (open drawer))",
    ]
    assert "(open cupboard)" in facts(problem) and "(accessible cupboard)" in facts(problem)


def test_home_is_where_memory_holds_the_class_most_else_the_knowledge_base() -> None:
    symbols = kitchen_symbols()
    memory = SpatialMemory()
    for place, count in (("shelf", 3), ("fridge", 1)):
        for i in range(count):
            memory.add(
                Observation.isotropic(
                    "milk", centre(place) + 0.001 * i, 0.01, "putdown", object=f"m-{place}-{i}"
                )
            )
    places = ["fridge", "cupboard", "shelf"]
    kb = KnowledgeBase.default()
    assert home_of("milk", places, memory=memory, symbols=symbols, kb=kb) == (
        "shelf",
        "memory holds milk most at shelf",
    )
    # memory never saw cereal: the knowledge base's best among the candidates
    assert home_of("cereal", places, memory=memory, symbols=symbols, kb=kb) == (
        "cupboard",
        "the knowledge base puts cereal most likely at cupboard",
    )
    with pytest.raises(ProblemError) as error:
        home_of("plate", places, memory=memory, symbols=symbols, kb=kb)
    assert str(error.value) == (
        "no home for 'plate': memory holds none at fridge, cupboard, shelf and the knowledge "
        "base knows nothing of it; give a spatial memory and a knowledge base, or name the goals"
    )


def cups_found_at(memory: SpatialMemory, place: str, count: int) -> None:
    """Add the pickups of count cups (c-1, c-2, ...) found 10 cm apart at the place."""
    for i in range(count):
        position = centre(place) + np.array([0.1 * i, 0.0, 0.0])
        memory.add(Observation.isotropic("cup", position, 0.01, "pickup", object=f"c-{i + 1}"))


def test_one_cup_found_in_a_drawer_does_not_make_the_drawer_its_home() -> None:
    # A cup was put on the shelf once; later one was found in the drawer (the newer, so
    # the heavier by memory alone). The knowledge base, worth one observation, keeps
    # the shelf; two cups found in the drawer outweigh it.
    symbols = kitchen_symbols()
    kb = KnowledgeBase.default()
    places = ["drawer", "shelf", "fridge"]
    for found, home in ((1, "shelf"), (2, "drawer")):
        memory = SpatialMemory()
        memory.add(Observation.isotropic("cup", centre("shelf"), 0.01, "putdown", object="c-0"))
        cups_found_at(memory, "drawer", found)
        chosen, why = home_of("cup", places, memory=memory, symbols=symbols, kb=kb)
        assert chosen == home, why
        if home == "shelf":
            assert why == "memory and the knowledge base put cup most likely at shelf " + (
                "(memory alone: drawer)"
            )


@pytest.mark.parametrize(("found", "home"), [(1, "shelf"), (2, "counter")])
def test_where_a_class_was_seen_standing_breaks_a_tie_of_its_pickups(found: int, home: str) -> None:
    # A cup seen on the shelf four times and picked up there, put on the table, later
    # found on the counter (the newer pickup; the knowledge base favours the counter
    # too). The sightings, worth half an observation, keep the shelf; two cups found on
    # the counter outweigh them.
    symbols = kitchen_symbols()
    kb = KnowledgeBase.default()
    places = ["shelf", "counter", "drawer", "fridge"]
    memory = SpatialMemory()
    for _ in range(4):
        memory.add(Observation.isotropic("cup", centre("shelf"), 0.01, "seen", object="c-1"))
    memory.add(Observation.isotropic("cup", centre("shelf"), 0.01, "pickup", object="c-1"))
    memory.add(Observation.isotropic("cup", centre("table"), 0.01, "putdown", object="c-1"))
    cups_found_at(memory, "counter", found)
    chosen, why = home_of("cup", places, memory=memory, symbols=symbols, kb=kb)
    assert chosen == home, why
    if home == "shelf":
        assert (
            why == "memory and its sightings put cup most likely at shelf (memory alone: counter)"
        )


def test_the_shopping_unpacked_on_the_counter_does_not_make_the_counter_its_home() -> None:
    # Three times the milk was taken from the fridge, put down on the counter twice (the
    # shopping unpacked, then moved aside) and put back: the counter holds twice the
    # fridge's support observations, all of them stops in the same task run, so the
    # fridge is the home.
    symbols = kitchen_symbols()
    memory = SpatialMemory()
    for i in range(3):
        for place, action in (
            ("fridge", "pickup"),
            ("counter", "putdown"),
            ("counter", "pickup"),
            ("counter", "putdown"),
            ("counter", "pickup"),
            ("fridge", "putdown"),
        ):
            position = centre(place) + np.array([0.02 * i, 0.0, 0.0])
            memory.add(
                Observation.isotropic(
                    "milk", position, 0.01, action, object="milk-1", task="shopping"
                )
            )
        memory.add(Observation.isotropic("cup", centre("shelf"), 0.01, "seen", task="breakfast"))
    assert len(memory.transit()) == 12
    chosen, why = home_of("milk", ["counter", "fridge", "shelf"], memory=memory, symbols=symbols)
    assert chosen == "fridge" and why == "memory holds milk most at fridge"
    # A class only ever stopped with on the counter: the stops are all memory has.
    for action in ("putdown", "pickup"):
        memory.add(
            Observation.isotropic(
                "juice", centre("counter"), 0.01, action, object="juice-1", task="shopping"
            )
        )
    assert home_of("juice", ["counter", "fridge", "shelf"], memory=memory, symbols=symbols) == (
        "counter",
        "memory holds juice most at counter",
    )


def test_a_class_never_handled_goes_where_it_was_seen_standing() -> None:
    # The wine was never picked up or put down; it was seen on the shelf twice. The
    # knowledge base alone would put it in the fridge.
    symbols = kitchen_symbols()
    kb = KnowledgeBase.default()
    places = ["fridge", "cupboard", "shelf"]
    assert home_of("wine", places, kb=kb)[0] == "fridge"
    memory = SpatialMemory()
    for i in range(2):
        position = centre("shelf") + np.array([0.05 * i, 0.0, 0.0])
        memory.add(Observation.isotropic("wine", position, 0.01, "seen", object="wine-1"))
    assert home_of("wine", places, memory=memory, symbols=symbols, kb=kb) == (
        "shelf",
        "memory saw wine most at shelf",
    )
    # One putdown anywhere among the candidates and the support mixture decides.
    memory.add(Observation.isotropic("wine", centre("cupboard"), 0.01, "putdown", object="w-2"))
    assert home_of("wine", places, memory=memory, symbols=symbols, kb=kb)[0] == "cupboard"


def test_a_class_memory_holds_nowhere_goes_where_others_of_it_stand_now() -> None:
    # Memory never held a pot, nor saw one; the knowledge base alone would say counter.
    # The robot sees the first pot standing on the shelf now: the second goes there too.
    symbols = kitchen_symbols()
    kb = KnowledgeBase.default()
    places = ["fridge", "cupboard", "shelf", "counter"]
    memory = SpatialMemory()
    memory.add(Observation.isotropic("cup", centre("shelf"), 0.01, "putdown", object="cup-1"))
    assert home_of("pot", places, memory=memory, symbols=symbols, kb=kb)[0] == "counter"
    standing = {"fridge": 0, "cupboard": 0, "shelf": 1, "counter": 0}
    assert home_of("pot", places, memory=memory, symbols=symbols, kb=kb, standing=standing) == (
        "shelf",
        "memory holds no pot; most of them stand at shelf now",
    )
    # Where memory holds the class, what stands where now does not count.
    memory.add(Observation.isotropic("pot", centre("cupboard"), 0.01, "putdown", object="pot-1"))
    assert (
        home_of("pot", places, memory=memory, symbols=symbols, kb=kb, standing=standing)[0]
        == "cupboard"
    )


def test_an_extended_domain_never_has_its_constants_declared_again(domain: Domain) -> None:
    symbols = kitchen_symbols()
    extended = parse_domain(write_domain(extend_domain(domain, symbols)))
    problem = make_problem(extended, breakfast_on_the_table(), ["(at cup-1 fridge)"])
    assert sorted(o.name for o in problem.objects) == [
        "cereal-1",
        "cup-1",
        "hand",
        "milk-1",
        "plate-1",
    ]
    assert "(accessible shelf)" in facts(problem)  # constants still get their facts
    assert "(accessible fridge)" not in facts(problem)
    assert parse_problem(write_problem(problem), domain=extended) == problem


def test_goal_lists_are_parsed_and_checked(domain: Domain) -> None:
    assert parse_goal("(not (open fridge))") == Not(Atom("open", ("fridge",)))
    assert parse_goal("at cup-1 table") == Atom("at", ("cup-1", "table"))
    with pytest.raises(
        ProblemError, match=r"got '\(or \(a b\)\)' \(not an atom or a negated atom\)"
    ):
        parse_goal("(or (a b))")
    with pytest.raises(ProblemError) as error:
        parse_goal("(at cup-1 table")
    assert str(error.value) == (
        "expected a goal like '(at cup-1 table)' or '(not (open fridge))', "
        "got '(at cup-1 table' (unexpected end of file: expected ')', a name or a ?variable "
        "(a parenthesis is not closed))"
    )
    with pytest.raises(UnknownNameError) as unknown:
        make_problem(domain, breakfast_on_the_table(), ["(at cup-1 fridg)"])
    assert str(unknown.value).startswith("unknown location 'fridg' (known: ")
    assert str(unknown.value).endswith(". Did you mean 'fridge'?")
    with pytest.raises(UnknownNameError) as task:
        make_problem(domain, breakfast_on_the_table(), "set-tabel")
    assert str(task.value) == (
        "unknown task 'set-tabel' (known: set-table, stow-away). Did you mean 'set-table'?"
    )


def test_set_table_declares_the_table_while_nothing_is_on_it(domain: Domain) -> None:
    state = WorldState(
        (ObjectState("milk-1", "milk", "fridge"),), {"fridge": False}, {"hand": None}
    )
    problem = make_problem(domain, state, "set-table", kb=KnowledgeBase.default())
    assert {o.name: o.type for o in problem.objects} == {
        "milk-1": "item",
        "fridge": "container",
        "table": "surface",
        "hand": "hand",
    }
    assert facts(problem) == {"(at milk-1 fridge)", "(handempty hand)", "(accessible table)"}


def test_stow_away_clears_what_was_seen_on_the_table_not_what_a_prior_put_there(
    domain: Domain,
) -> None:
    seen = np.array(PLACES["table"][1])
    state = WorldState(
        objects=(
            ObjectState("cup-1", "cup", "table", seen),
            ObjectState("milk-1", "milk", "table", None),  # believed there, never seen
        ),
        open={"fridge": False, "cupboard": False, "drawer": False},
        holding={"hand": None},
    )
    problem = make_problem(
        domain, state, "stow-away", symbols=kitchen_symbols(), kb=KnowledgeBase.default()
    )
    assert [g for g in goals_of(problem) if g.startswith("(at")] == ["(at cup-1 cupboard)"]
    # Without any position (a world written by hand), every object at the table counts.
    blind = WorldState(
        objects=tuple(ObjectState(o.name, o.cls, o.at) for o in state.objects),
        open=state.open,
        holding=state.holding,
    )
    problem = make_problem(
        domain, blind, "stow-away", symbols=kitchen_symbols(), kb=KnowledgeBase.default()
    )
    assert [g for g in goals_of(problem) if g.startswith("(at")] == [
        "(at cup-1 cupboard)",
        "(at milk-1 fridge)",
    ]
