"""The ground action model with derived predicates: Fast Downward's axioms, recursive ones too."""

from __future__ import annotations

from pathlib import Path

from groundsym.pddl import load_domain, load_problem, parse_domain, parse_problem
from groundsym.pddl.plan import PlanStep
from groundsym.pddl.semantics import Semantics

DATA = Path(__file__).resolve().parents[3] / "tests/data/pddl"


def test_a_recursive_derived_predicate_holds_by_its_least_fixpoint() -> None:
    domain = load_domain(DATA / "recursive-domain.pddl")
    problem = load_problem(DATA / "recursive-problem.pddl", domain)
    semantics = Semantics(domain)
    assert semantics.supports(problem)
    assert semantics.validate(problem, (PlanStep("go", ("hall", "pantry")),)) is None
    assert semantics.validate(problem, (PlanStep("go", ("pantry", "hall")),)) == (
        "step 1 (go pantry hall) is not applicable (its precondition is false)"
    )
    model = semantics.model(problem)
    assert model.derived_facts(model.initial_state()) == {
        ("reachable", "hall", "kitchen"),
        ("reachable", "kitchen", "pantry"),
        ("reachable", "hall", "pantry"),
    }


def test_a_derived_predicate_read_under_a_negation_waits_for_its_stratum() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :derived-predicates :negative-preconditions)"
        " (:predicates (edge ?a ?b) (path ?a ?b) (cut ?a ?b) (done))"
        " (:derived (path ?a ?b) (or (edge ?a ?b) (exists (?c) (and (edge ?a ?c) (path ?c ?b)))))"
        " (:derived (cut ?a ?b) (not (path ?a ?b)))"
        " (:action finish :parameters (?a ?b) :precondition (cut ?a ?b) :effect (done)))"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects x y z)"
        " (:init (edge x y) (edge y z)) (:goal (done)))",
        domain=domain,
    )
    semantics = Semantics(domain)
    assert semantics.supports(problem)
    # (cut x z) would hold if (path x z) were read before the recursion reached it
    assert semantics.validate(problem, (PlanStep("finish", ("x", "z")),)) is not None
    assert semantics.validate(problem, (PlanStep("finish", ("z", "x")),)) is None


def test_derived_predicates_that_are_not_stratified_are_not_taken() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :derived-predicates)"
        " (:predicates (p) (q) (done))"
        " (:derived (p) (not (q))) (:derived (q) (not (p)))"
        " (:action a :parameters () :precondition (p) :effect (done)))"
    )
    problem = parse_problem("(define (problem x) (:domain d) (:goal (done)))", domain=domain)
    assert not Semantics(domain).supports(problem)
