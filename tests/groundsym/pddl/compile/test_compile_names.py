"""names: one namespace for the planner, and every renamed name mapped back."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from groundsym.pddl import (
    Diagnostic,
    NameMap,
    PlannerTask,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    write_domain,
    write_problem,
)
from groundsym.pddl.compile import Renaming, choose_names, rename
from groundsym.pddl.compile.names import fresh_name, renaming_warnings

ROOT = Path(__file__).resolve().parents[4]

ReadWithUp = Callable[[PlannerTask], object]


def test_the_kitchen_clashes_are_renamed_and_mapped_back() -> None:
    domain = load_domain(ROOT / "domains/kitchen.pddl")
    task = for_planner(domain, load_problem(ROOT / "problems/set-table-1.pddl", domain))
    assert task.names.predicates == {"open-p": "open"}
    assert task.names.types == {"hand-t": "hand"}
    assert task.names.predicate("open-p") == "open"
    assert task.names.type("hand-t") == "hand"
    assert task.names.to_planner("predicates", "open") == "open-p"
    assert task.names.step("PUTDOWN", ("cup-1", "table", "hand")) == (
        "putdown",
        ("cup-1", "table", "hand"),
    )
    assert "(open-p ?c - container)" in task.domain_text
    assert "(:action open\n" in task.domain_text
    assert "hand - hand-t" in task.problem_text
    # Each clash is said once: where the parser found it (the rename is in task.names).
    messages = [w.message for w in task.warnings]
    assert sum("'open'" in m for m in messages) == 1
    assert sum("'hand'" in m for m in messages) == 1
    assert any(m.startswith("action 'open' has the name of a predicate") for m in messages)
    assert not any("is called 'open-p'" in m for m in messages)


def test_a_fresh_name_avoids_names_already_taken() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types thing)"
        " (:predicates (open ?x - thing) (open-p ?x - thing))"
        " (:action open :parameters (?x - thing) :precondition (open-p ?x) :effect (open ?x)))"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects a - thing) (:init (open-p a)) (:goal (open a)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert task.names.predicates == {"open-p2": "open"}
    assert "(open-p2 ?x - thing)" in task.domain_text


def test_fresh_name_counts_up_past_taken_names_and_takes_its_own() -> None:
    taken = {"open-p", "open-p2"}
    assert fresh_name("open", "p", taken) == "open-p3"
    assert taken == {"open-p", "open-p2", "open-p3"}


def test_an_action_named_like_an_object_and_an_object_like_a_function(
    read_with_up: ReadWithUp,
) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing :action-costs) (:types t)"
        " (:predicates (p ?x - t)) (:functions (total-cost) - number (dist ?x - t) - number)"
        " (:action close :parameters (?x - t)"
        " :effect (and (p ?x) (increase (total-cost) (dist ?x)))))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects close dist - t)"
        " (:init (= (total-cost) 0) (= (dist close) 2) (= (dist dist) 1))"
        " (:goal (and (p close) (p dist))) (:metric minimize (total-cost)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert task.names.actions == {"close-a": "close"}
    assert task.names.objects == {"dist-o": "dist"}
    assert task.names.step("close-a", ("dist-o",)) == ("close", ("dist",))
    assert "(= (dist dist-o) 1)" in task.problem_text
    up_problem = read_with_up(task)
    assert {a.name for a in up_problem.actions} == {"close-a"}  # type: ignore[attr-defined]


def test_choose_names_and_rename_are_pure_and_map_back() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types hand)"
        " (:predicates (free ?h - hand) (hand ?h - hand))"
        " (:action grab :parameters (?h - hand) :precondition (hand ?h) :effect (free ?h)))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects grab hand - hand) (:init (hand grab))"
        " (:goal (free grab)))",
        domain=domain,
    )
    renaming = choose_names(domain, problem)
    assert renaming.predicates == {"hand": "hand-p"}
    assert renaming.types == {"hand": "hand-t"}
    assert renaming.actions == {"grab": "grab-a"}
    assert {"hand-p", "hand-t", "grab-a", "free", "grab", "hand"} <= renaming.taken
    new_domain, new_problem = rename(domain, problem, renaming)
    assert "(:action grab-a\n    :parameters (?h - hand-t)" in write_domain(new_domain)
    assert "(hand-p grab)" in write_problem(new_problem)
    assert domain.predicate("hand") is not None and problem.objects[0].types == ("hand",)
    names = renaming.names()
    assert names.step("grab-a", ("grab",)) == ("grab", ("grab",))
    assert names.to_planner("types", "hand") == "hand-t"


def test_a_renaming_is_said_once_unless_the_parser_said_it() -> None:
    renaming = Renaming(actions={"close": "close-a"}, objects={"dist": "dist-o"})
    parser_said = Diagnostic("object 'dist' has the name of a function", "p.pddl", 1, 2)
    (said,) = renaming_warnings(renaming, (parser_said,), "d.pddl")
    assert said.path == "d.pddl"
    assert said.message == (
        "action 'close' is called 'close-a' in the planner's task (unified-planning needs "
        "distinct names for types, predicates, functions, actions and objects)"
    )


def test_a_name_not_in_the_map_is_unchanged_and_lower_case() -> None:
    names = NameMap(actions={"take-cup": "take"})
    assert names.action("TAKE-CUP") == "take"
    assert names.object("Cup-1") == "cup-1"
    assert names.to_planner("objects", "cup-1") == "cup-1"
