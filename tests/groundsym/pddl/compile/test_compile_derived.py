"""derived: derived predicates inlined where they are used; recursive ones refused."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from groundsym.pddl import (
    PlannerTask,
    UnsupportedFeatureError,
    for_planner,
    inline_derived,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    write_formula,
)
from groundsym.pddl.compile.derived import inlined_warning

ROOT = Path(__file__).resolve().parents[4]
DATA = ROOT / "tests/data/pddl"

ReadWithUp = Callable[[PlannerTask], object]


def test_derived_predicates_are_inlined_for_the_planner(read_with_up: ReadWithUp) -> None:
    domain = load_domain(DATA / "derived-domain.pddl")
    task = for_planner(domain, load_problem(DATA / "derived-problem.pddl", domain))
    assert ":derived" not in task.domain_text
    assert "reachable" not in task.domain_text
    assert "(or (open ?y) (not (exists (?c-1 - container) (= ?c-1 ?y))))" in task.domain_text
    assert str(task.warnings[0]) == (
        f"{DATA / 'derived-domain.pddl'}: warning: derived predicate 'reachable' inlined into "
        "the preconditions and goal that use them (unified-planning takes no :derived)"
    )
    assert domain.derived  # the trees given are left as they are
    up_problem = read_with_up(task)
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    with OneshotPlanner(name="fast-downward") as planner:
        result = planner.solve(up_problem)
    assert [a.action.name for a in result.plan.actions] == ["pick", "put"]


def test_inlining_renames_bound_variables_apart_and_joins_definitions() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing :derived-predicates) (:types t)"
        " (:predicates (p ?x - t) (q ?x ?y - t) (r ?x - t))"
        " (:derived (r ?x - t) (exists (?y - t) (q ?x ?y)))"
        " (:derived (r ?z - t) (p ?z))"
        " (:action a :parameters (?y - t) :precondition (r ?y) :effect (p ?y)))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects o - t) (:init) (:goal (r o)))", domain=domain
    )
    inlined, goal_problem = inline_derived(domain, problem)
    action = inlined.actions[0]
    assert write_formula(action.precondition) == (  # type: ignore[arg-type]
        "(or (exists (?y-1 - t) (q ?y ?y-1)) (p ?y))"
    )
    assert write_formula(goal_problem.goal) == "(or (exists (?y-2 - t) (q o ?y-2)) (p o))"  # type: ignore[arg-type]
    assert inlined.derived == () and inlined.predicate("r") is None
    assert str(inlined_warning(domain)) == (
        "<input>: warning: derived predicate 'r' inlined into the preconditions and goal that "
        "use them (unified-planning takes no :derived)"
    )


def test_a_domain_without_derived_predicates_is_returned_as_it_is() -> None:
    domain = load_domain(DATA / "adl-domain.pddl")
    problem = load_problem(DATA / "adl-problem.pddl", domain)
    assert inline_derived(domain, problem) == (domain, problem)


def test_recursive_derived_predicates_are_refused_with_a_clear_message() -> None:
    domain = load_domain(DATA / "recursive-domain.pddl")
    problem = load_problem(DATA / "recursive-problem.pddl", domain)
    with pytest.raises(UnsupportedFeatureError) as caught:
        for_planner(domain, problem)
    assert str(caught.value) == (
        f"{DATA / 'recursive-domain.pddl'}:10:3: derived predicate 'reachable' is recursive "
        "(reachable -> reachable): unified-planning cannot plan with it and it cannot be "
        "inlined; plan with the direct backend, which gives it to Fast Downward as it is\n"
        "      (:derived (reachable ?a ?b - place)\n"
        "      ^"
    )
    assert caught.value.exit_code == 2


def test_without_inlining_derived_predicates_stay_for_fast_downward() -> None:
    domain = load_domain(DATA / "recursive-domain.pddl")
    problem = load_problem(DATA / "recursive-problem.pddl", domain)
    task = for_planner(domain, problem, inline_derived=False)
    assert "(:derived (reachable ?a ?b - place)" in task.domain_text
    assert ":derived-predicates" in task.domain_text
    assert task.domain is not None and task.domain.derived == domain.derived
    assert not any("inlined" in w.message for w in task.warnings)


def test_the_inlining_warning_counts_many_predicates_and_names_the_first() -> None:
    names = [f"d{i}" for i in range(7)]
    domain = parse_domain(
        "(define (domain d) (:requirements :derived-predicates) (:predicates (p) "
        + " ".join(f"({n})" for n in names)
        + ") "
        + " ".join(f"(:derived ({n}) (p))" for n in names)
        + ")"
    )
    assert inlined_warning(domain).message == (
        "7 derived predicates ('d0', 'd1', 'd2', 'd3', 'd4', and 2 more) inlined into the "
        "preconditions and goal that use them (unified-planning takes no :derived)"
    )
