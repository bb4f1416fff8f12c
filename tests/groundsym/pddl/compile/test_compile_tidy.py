"""tidy: what the planner needs no more of is dropped."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from groundsym.pddl import (
    PlannerTask,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    write_domain,
    write_problem,
)
from groundsym.pddl.compile import tidy

ROOT = Path(__file__).resolve().parents[4]
DATA = ROOT / "tests/data/pddl"

ReadWithUp = Callable[[PlannerTask], object]


def test_a_self_subtype_reaches_the_planner_without_the_self_reference(
    read_with_up: ReadWithUp,
) -> None:
    domain = load_domain(DATA / "regions-domain.pddl")
    task = for_planner(domain, load_problem(DATA / "regions-problem.pddl", domain))
    assert "region - region" not in task.domain_text
    assert "robot - region\n    region - object\n    container - region" in task.domain_text
    up_problem = read_with_up(task)
    region = up_problem.user_type("region")  # type: ignore[attr-defined]
    assert region.father is None


def test_tidy_drops_unknown_requirements_negative_facts_and_repeated_types() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing :numeric-fluents)"
        " (:types box box - thing thing)"
        " (:predicates (open ?b - box)) (:action shut :parameters (?b - box) :effect (open ?b)))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects b - box) (:init (not (open b)) (open b))"
        " (:goal (open b)))",
        domain=domain,
    )
    new_domain, new_problem = tidy(domain, problem)
    assert new_domain.requirements == (":typing",)
    assert "(:types\n    box - thing\n    thing)" in write_domain(new_domain)
    assert "(:init\n    (open b))" in write_problem(new_problem)
    assert new_domain.warnings == new_problem.warnings == ()
    assert len(problem.init) == 2
