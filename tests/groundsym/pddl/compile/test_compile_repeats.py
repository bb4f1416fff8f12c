"""repeats: a declaration written twice, and an object re-declaring a constant, given once."""

from __future__ import annotations

from collections.abc import Callable

from groundsym.pddl import PlannerTask, for_planner, parse_domain, parse_problem
from groundsym.pddl.compile import drop_repeats

ReadWithUp = Callable[[PlannerTask], object]


def test_objects_redeclaring_constants_are_given_once(read_with_up: ReadWithUp) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types place thing)"
        " (:constants table - place) (:predicates (at ?x - thing ?p - place))"
        " (:action put :parameters (?x - thing ?p - place) :effect (at ?x ?p)))"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects cup - thing table - place) (:init)"
        " (:goal (at cup table)))",
        check=False,  # the checks refuse it, as Fast Downward does; the compiler still copes
    )
    task = for_planner(domain, problem)
    assert task.problem_text.count("table") == 1  # only in the goal
    assert "(:objects\n    cup - thing)" in task.problem_text
    read_with_up(task)


def test_drop_repeats_keeps_the_first_of_each_name() -> None:
    action = " (:action put :parameters (?x - thing) :effect (at ?x))"
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types thing) (:constants k - thing)"
        f" (:predicates (at ?x - thing) (at ?x - thing)){action}{action})"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects a b a - thing k - thing) (:init)"
        " (:goal (at a)))",
        check=False,
    )
    new_domain, new_problem = drop_repeats(domain, problem)
    assert [p.name for p in new_domain.predicates] == ["at"]
    assert [a.name for a in new_domain.actions] == ["put"]
    assert [o.name for o in new_problem.objects] == ["a", "b"]
    assert len(domain.actions) == 2 and len(problem.objects) == 4
