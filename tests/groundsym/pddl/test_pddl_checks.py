"""Tolerated oddities: accepted with a warning at file:line:col, cleaned for the planner."""

from __future__ import annotations

from pathlib import Path

import pytest

from groundsym.errors import SemanticError
from groundsym.pddl import (
    UnsupportedFeatureError,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
)

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests/data/pddl"


def test_a_self_subtype_is_a_warning_with_its_place() -> None:
    path = ROOT / "tests/data/pddl/regions-domain.pddl"
    domain = load_domain(path)
    assert [str(w) for w in domain.warnings] == [
        f"{path}:8:11: warning: type 'region' is listed as a subtype of itself; read as a type "
        "of its own (the planner gets it without the self-reference)\n"
        "        robot region container - region\n"
        "              ^"
    ]
    assert domain.type_parents()["region"] == ("object",)
    assert domain.supertypes("container") == ("container", "region", "object")


def test_the_kitchen_action_named_like_a_predicate_is_a_warning() -> None:
    domain = load_domain(ROOT / "domains/kitchen.pddl")
    assert [w.message for w in domain.warnings] == [
        "action 'open' has the name of a predicate, which unified-planning refuses; "
        "the planner gets the predicate renamed"
    ]
    assert (domain.warnings[0].line, domain.warnings[0].column) == (34, 12)


def test_an_object_named_like_its_type_is_a_warning() -> None:
    domain = load_domain(ROOT / "domains/kitchen.pddl")
    problem = load_problem(ROOT / "tests/data/pddl/hands-problem.pddl", domain)
    assert [(w.message, w.line, w.column) for w in problem.warnings] == [
        (
            "object 'hand' has the name of a type, which unified-planning refuses; "
            "the planner gets the type renamed",
            9,
            5,
        )
    ]


def test_a_variable_of_a_disjoint_type_is_a_warning_and_a_wider_one_is_not() -> None:
    text = (
        "(define (domain d) (:requirements :typing) (:types item place - object box - place)\n"
        " (:predicates (at ?x - item ?p - place) (open ?b - box))\n"
        " (:action a :parameters (?x - item ?p - place)\n"
        "  :precondition (and (open ?p) (open ?x)) :effect (at ?x ?p)))"
    )
    domain = parse_domain(text, "d.pddl")
    assert [str(w) for w in domain.warnings] == [
        "d.pddl:4:38: warning: argument 1 of 'open' must be of type box; '?x' is of type item "
        "(in action 'a'), so the atom can never hold\n"
        "      :precondition (and (open ?p) (open ?x)) :effect (at ?x ?p)))\n"
        "                                         ^"
    ]


def test_unknown_and_unplannable_requirements_are_warnings_and_dropped_for_the_planner() -> None:
    domain = parse_domain(
        "(define (domain d)\n  (:requirements :strips :stripss :numeric-fluents)\n"
        "  (:predicates (p)) (:action a :parameters () :effect (p)))",
        "d.pddl",
    )
    assert [(w.line, w.column) for w in domain.warnings] == [(2, 26), (2, 35)]
    assert domain.warnings[0].message.startswith("unknown requirement ':stripss' (known: ")
    assert domain.warnings[0].message.endswith(". Did you mean ':strips'? (ignored)")
    assert domain.warnings[1].message == (
        "requirement ':numeric-fluents' is not one Fast Downward takes; the planner gets the "
        "task without it"
    )
    problem = parse_problem("(define (problem q) (:domain d) (:init) (:goal (p)))", domain=domain)
    task = for_planner(domain, problem)
    assert "(:requirements :strips)" in task.domain_text


def test_an_object_redeclaring_a_constant_of_the_same_type_is_refused() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types place)"
        " (:constants table - place) (:predicates (clean ?p - place)))"
    )
    with pytest.raises(SemanticError) as caught:
        parse_problem(
            "(define (problem q) (:domain d) (:objects table - place) (:init) "
            "(:goal (clean table)))",
            "q.pddl",
            domain=domain,
        )
    assert str(caught.value) == (
        "q.pddl:1:43: object 'table' - place re-declares the domain's constant 'table' - "
        "place: remove it from :objects (Fast Downward refuses a name declared twice)\n"
        "    (define (problem q) (:domain d) (:objects table - place) (:init) (:goal (clean "
        "table)))\n"
        "                                              ^"
    )


def test_identical_repeats_are_read_once_and_given_to_the_planner_once(tmp_path: Path) -> None:
    from unified_planning.io import PDDLReader

    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types place)\n"
        " (:constants table - place table - place)\n"
        " (:predicates (clean ?p - place) (clean ?p - place))\n"
        " (:action wipe :parameters (?p - place) :effect (clean ?p))\n"
        " (:action wipe :parameters (?p - place) :effect (clean ?p)))",
        "d.pddl",
    )
    assert [(w.message, w.line) for w in domain.warnings] == [
        ("constant 'table' is declared twice (first at line 2); read once", 2),
        ("predicate 'clean' is declared twice (first at line 3); read once", 3),
        ("action 'wipe' is written twice, the same way (first at line 4); read once", 5),
    ]
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects shelf shelf - place) (:init)"
        " (:goal (clean shelf)))",
        domain=domain,
    )
    assert [w.message for w in problem.warnings] == [
        "object 'shelf' is declared twice (first at line 1); read once"
    ]
    task = for_planner(domain, problem)
    for text in (task.domain_text, task.problem_text):
        for name in ("table - place", "(clean ?p - place)", ":action wipe", "shelf - place"):
            assert text.count(name) <= 1
    (tmp_path / "d.pddl").write_text(task.domain_text)
    (tmp_path / "p.pddl").write_text(task.problem_text)
    PDDLReader().parse_problem(str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"))


def test_sections_out_of_order_are_warnings_and_reach_the_planner_in_order() -> None:
    domain = load_domain(ROOT / "tests/data/pddl/unordered-domain.pddl")
    assert [(w.line, w.message) for w in domain.warnings] == [
        (
            5,
            ":requirements comes after :predicates; PDDL's order is :requirements, :types, "
            ":constants, :predicates, :functions, then the actions (read anyway; the planner "
            "gets them in that order)",
        ),
        (
            6,
            ":types comes after :predicates; PDDL's order is :requirements, :types, "
            ":constants, :predicates, :functions, then the actions (read anyway; the planner "
            "gets them in that order)",
        ),
        (
            11,
            ":constants comes after :action; PDDL's order is :requirements, :types, "
            ":constants, :predicates, :functions, then the actions (read anyway; the planner "
            "gets them in that order)",
        ),
    ]
    problem = load_problem(ROOT / "tests/data/pddl/unordered-problem.pddl", domain)
    assert [(w.line, w.column) for w in problem.warnings] == [(4, 3), (5, 3)]
    text = for_planner(domain, problem).domain_text
    assert text.index(":requirements") < text.index(":types") < text.index(":constants")
    assert text.index(":constants") < text.index(":predicates") < text.index(":action")


def test_a_second_section_of_a_kind_is_read_as_one() -> None:
    domain = parse_domain(
        "(define (domain d)\n (:predicates (p))\n (:predicates (q))\n"
        " (:action a :parameters () :precondition (p) :effect (q)))",
        "d.pddl",
    )
    assert [p.name for p in domain.predicates] == ["p", "q"]
    assert [str(w) for w in domain.warnings] == [
        "d.pddl:3:2: warning: a second :predicates section (the first at line 2); read as one\n"
        "     (:predicates (q))\n"
        "     ^"
    ]


def test_what_fast_downward_reads_is_read_with_warnings(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    domain = load_domain("tests/data/pddl/tolerated-domain.pddl")
    assert [str(w) for w in domain.warnings] == [
        "tests/data/pddl/tolerated-domain.pddl:5:36: warning: '-compressor' has no space "
        "after the dash: read as '- compressor' (Fast Downward refuses it as written; the "
        "planner gets it with the space)\n"
        "      (:predicates (fits ?s - screw ?c -compressor)\n"
        "                                       ^",
        "tests/data/pddl/tolerated-domain.pddl:6:25: warning: parameter '?obj' is given "
        "twice in predicate 'in'; read as two parameters (the planner gets the second one "
        "renamed)\n"
        "                   (in ?obj ?obj)\n"
        "                            ^",
    ]
    fits = domain.predicate("fits")
    assert fits is not None and fits.parameters[1].types == ("compressor",)
    problem = load_problem("tests/data/pddl/tolerated-problem.pddl", domain)
    task = for_planner(domain, problem)
    assert "(in ?obj ?obj-2)" in task.domain_text
    assert "?c - compressor" in task.domain_text


def test_a_glued_dash_in_objects_is_a_warning() -> None:
    domain = parse_domain("(define (domain d) (:types box) (:predicates (full ?b - box)))")
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects b1 -box) (:init) (:goal (full b1)))",
        domain=domain,
    )
    assert [w.message for w in problem.warnings] == [
        "'-box' has no space after the dash: read as '- box' (Fast Downward refuses it as "
        "written; the planner gets it with the space)"
    ]
    assert problem.objects[0].types == ("box",)


def test_action_costs_under_numeric_fluents_are_taken() -> None:
    domain = load_domain(DATA / "numeric-costs-domain.pddl")
    assert [w.message for w in domain.warnings] == [
        "requirement ':numeric-fluents' is not one Fast Downward takes; the planner gets "
        "the task without it"
    ]
    assert (domain.warnings[0].line, domain.warnings[0].column) == (3, 26)


def test_a_problem_asking_for_an_unsupported_requirement_is_refused() -> None:
    domain = parse_domain("(define (domain d) (:predicates (p)))")
    with pytest.raises(UnsupportedFeatureError) as caught:
        parse_problem(
            "(define (problem q) (:domain d)\n  (:requirements :preferences) (:goal (p)))",
            "q.pddl",
            domain=domain,
        )
    assert str(caught.value) == (
        "q.pddl:2:18: groundsym supports STRIPS, typing, ADL, derived predicates and action "
        "costs; ':preferences' (line 2) is not supported\n"
        "      (:requirements :preferences) (:goal (p)))\n"
        "                     ^"
    )


def test_an_action_without_an_effect_is_refused_as_fast_downward_refuses_it() -> None:
    text = (
        "(define (domain d) (:requirements :strips) (:predicates (p))\n"
        "  (:action noop :parameters () :precondition (p)))"
    )
    with pytest.raises(SemanticError) as error:
        parse_domain(text, "d.pddl")
    assert str(error.value) == (
        "d.pddl:2:12: action 'noop' has no :effect; give it one (':effect (and)' for none)\n"
        "      (:action noop :parameters () :precondition (p)))\n"
        "               ^"
    )
