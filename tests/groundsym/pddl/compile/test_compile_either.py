"""either: either types compiled to a common supertype, or to one copy per type."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from groundsym.pddl import (
    PlannerTask,
    UnsupportedFeatureError,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    read_text,
    write_domain,
    write_problem,
)
from groundsym.pddl.compile import compile_either

ROOT = Path(__file__).resolve().parents[4]
DATA = ROOT / "tests/data/pddl"

ReadWithUp = Callable[[PlannerTask], object]


def test_either_is_compiled_to_the_common_supertype_where_sound() -> None:
    domain = load_domain(DATA / "constants-domain.pddl")
    task = for_planner(domain, load_problem(DATA / "constants-problem.pddl", domain))
    assert "either" not in task.domain_text
    # the type place is also an action's name: the planner gets it as place-t
    assert ":parameters (?d - dish ?p - place-t ?h - hand)" in task.domain_text
    assert task.names.type("place-t") == "place"
    assert any(
        w.message == "(either cup plate) is given to the planner as its common supertype 'dish'"
        for w in task.warnings
    )


def test_either_becomes_one_action_per_type_where_the_supertype_has_other_objects(
    read_with_up: ReadWithUp,
) -> None:
    domain = load_domain(DATA / "constants-domain.pddl")
    text = read_text(DATA / "constants-problem.pddl").replace(
        "plate-1 - plate", "plate-1 - plate\n    bowl-1 - dish"
    )
    problem = parse_problem(text, "bowls.pddl", domain=domain)
    task = for_planner(domain, problem)
    assert dict(task.names.actions) == {"take-cup": "take", "take-plate": "take"}
    assert ":action take-cup\n    :parameters (?d - cup ?p - place-t ?h - hand)" in (
        task.domain_text
    )
    assert "(holding ?h - hand ?d - dish)" in task.domain_text
    assert (
        "action 'take' is given to the planner as 'take-cup' (one copy per type of its "
        "either parameters)"
    ) in [w.message for w in task.warnings]
    up_problem = read_with_up(task)
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    with OneshotPlanner(name="fast-downward") as planner:
        plan = planner.solve(up_problem).plan
    steps = [
        task.names.step(a.action.name, [str(p) for p in a.actual_parameters]) for a in plan.actions
    ]
    assert ("take", ("cup-1", "table", "right-hand")) in steps
    assert all(name != "take-cup" for name, _ in steps)


def test_an_either_quantifier_becomes_one_per_type_where_needed() -> None:
    domain = load_domain(DATA / "constants-domain.pddl")
    problem = parse_problem(
        "(define (problem q) (:domain fixed-kitchen) (:objects c - cup b - dish t - place)"
        " (:init (at c t) (empty right-hand))"
        " (:goal (exists (?d - (either cup plate)) (at ?d top-shelf))))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert (
        "(:goal (or (exists (?d - cup) (at ?d top-shelf)) (exists (?d - plate) (at ?d top-shelf))))"
    ) in task.problem_text


def test_either_objects_are_refused() -> None:
    domain = load_domain(DATA / "constants-domain.pddl")
    problem = parse_problem(
        "(define (problem q) (:domain fixed-kitchen)\n (:objects c - (either cup plate))"
        " (:init) (:goal (empty right-hand)))",
        "q.pddl",
        domain=domain,
    )
    with pytest.raises(UnsupportedFeatureError) as caught:
        for_planner(domain, problem)
    assert str(caught.value) == (
        "q.pddl:2:12: object 'c' has an either type: give it a single type\n"
        "     (:objects c - (either cup plate)) (:init) (:goal (empty right-hand)))\n"
        "               ^"
    )


def test_either_in_a_predicate_is_always_widened(read_with_up: ReadWithUp) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types cup plate bowl - dish)"
        " (:predicates (clean ?d - (either cup plate)))"
        " (:action wash :parameters (?d - cup) :effect (clean ?d)))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects c - cup b - bowl) (:init) (:goal (clean c)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert "(clean ?d - dish)" in task.domain_text
    assert any("(either cup plate)" in w.message for w in task.warnings)
    read_with_up(task)


_BOWLS = (
    "(define (domain d) (:requirements :typing) (:types cup plate bowl - dish)"
    " (:predicates (clean ?d - dish))"
    " (:action wash :parameters (?d - (either cup plate)) :effect (clean ?d)))"
)


def test_compile_either_returns_the_copies_and_leaves_its_input_alone() -> None:
    domain = parse_domain(_BOWLS)
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects c - cup b - bowl) (:init) (:goal (clean c)))",
        domain=domain,
    )
    compiled = compile_either(domain, problem, {"wash-cup"})
    assert dict(compiled.copies) == {"wash-cup2": "wash", "wash-plate": "wash"}
    assert compiled.supertypes == ()
    assert ":action wash-cup2\n    :parameters (?d - cup)" in write_domain(compiled.domain)
    assert compiled.problem == problem
    assert [a.name for a in domain.actions] == ["wash"]
    assert domain.actions[0].parameters[0].types == ("cup", "plate")


def test_compile_either_gives_each_sound_either_its_supertype_in_the_order_met() -> None:
    domain = parse_domain(_BOWLS.replace("bowl - dish", "- dish"))
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects c - cup) (:init)"
        " (:goal (forall (?x - (either plate cup)) (clean ?x))))",
        domain=domain,
    )
    compiled = compile_either(domain, problem, ())
    assert compiled.supertypes == ((("cup", "plate"), "dish"), (("plate", "cup"), "dish"))
    assert compiled.copies == {}
    assert "(forall (?x - dish) (clean ?x))" in write_problem(compiled.problem)


def test_an_action_needing_too_many_copies_is_refused() -> None:
    types = " ".join(f"t{i}" for i in range(5))
    params = " ".join(f"?x{i} - (either t0 t1 t2 t3 t4)" for i in range(2))
    domain = parse_domain(
        f"(define (domain d) (:requirements :typing) (:types {types} other)"
        f" (:predicates (p ?x - object)) (:action a :parameters ({params}) :effect (p ?x0)))",
        "d.pddl",
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects o - other) (:init) (:goal (p o)))",
        domain=domain,
    )
    with pytest.raises(UnsupportedFeatureError) as caught:
        compile_either(domain, problem, ())
    assert caught.value.message == (
        "action 'a' would need 25 copies to give its either parameters to the planner "
        "(at most 16); declare common types for them"
    )
