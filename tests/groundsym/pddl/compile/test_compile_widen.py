"""widen: a predicate used with wider terms than declared takes the wider type."""

from __future__ import annotations

from pathlib import Path

from groundsym.pddl import (
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    write_domain,
)
from groundsym.pddl.compile import widen_predicates

ROOT = Path(__file__).resolve().parents[4]
DATA = ROOT / "tests/data/pddl"


def test_predicates_used_with_wider_terms_are_widened_for_the_planner() -> None:
    domain = load_domain(DATA / "adl-domain.pddl")
    task = for_planner(domain, load_problem(DATA / "adl-problem.pddl", domain))
    assert "(open ?c - location)" in task.domain_text
    assert any("predicate 'open' takes ?c - location" in w.message for w in task.warnings)


def test_widen_predicates_says_where_and_gives_object_untyped() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types cup place)\n"
        " (:predicates (clean ?c - cup) (at ?x - object ?p - place))"
        " (:action wipe :parameters (?p - place) :effect (clean ?p)))",
        "d.pddl",
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects t - place) (:init) (:goal (at t t)))",
        domain=domain,
    )
    widened = widen_predicates(domain, problem)
    assert "(clean ?c)\n" in write_domain(widened.domain)
    at = widened.domain.predicate("at")
    assert at is not None and [x.types for x in at.parameters] == [(), ("place",)]
    (warning,) = widened.warnings
    assert str(warning) == (
        "d.pddl:2:22: warning: predicate 'clean' takes ?c - object in the planner's task "
        "(declared cup, used with wider terms)\n"
        "     (:predicates (clean ?c - cup) (at ?x - object ?p - place)) (:action wipe "
        ":parameters (?p - place) :effect (clean ?p)))\n"
        "                         ^"
    )
    assert domain.predicate("clean").parameters[0].types == ("cup",)  # type: ignore[union-attr]
