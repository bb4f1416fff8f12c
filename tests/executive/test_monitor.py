"""Monitoring: expected states by unified-planning's simulator, discrepancies as evidence."""

from __future__ import annotations

from pathlib import Path

import pytest

from executive.execution.backend import goals_of
from executive.execution.monitor import (
    Discrepancy,
    DiscrepancyKind,
    compare,
    effect_check,
    goals_unmet,
    look_ahead,
    observable,
)
from executive.execution.up_model import up_model
from executive.problems import make_problem
from executive.signature import KitchenSignature
from groundsym.pddl import load_domain
from groundsym.pddl.plan import Goal, PlanStep, fact_text
from groundsym.snapshot import ObjectState, WorldState

DOMAIN = Path(__file__).parents[2] / "domains" / "kitchen.pddl"

START = frozenset(
    {
        ("at", "milk-1", "fridge"),
        ("at", "cup-1", "table"),
        ("handempty", "hand"),
        ("accessible", "table"),
        ("accessible", "counter"),
    }
)


@pytest.fixture(scope="module")
def model():  # type: ignore[no-untyped-def]
    domain = load_domain(DOMAIN)
    state = WorldState(
        (
            ObjectState("milk-1", "milk", "fridge"),
            ObjectState("cup-1", "cup", "table"),
            ObjectState("plate-1", "plate", "counter"),
        ),
        {"fridge": False},
        {"hand": None},
    )
    problem = make_problem(domain, state, ["(at milk-1 table)"])
    assert goals_of(problem) == (Goal(("at", "milk-1", "table")),)
    return up_model(domain, problem)


#: The predicates the kitchen's perception and proprioception tell.
SEEN = frozenset({"at", "holding", "handempty", "open"})

PLAN = (
    PlanStep("open", ("fridge", "hand")),
    PlanStep("pickup", ("milk-1", "fridge", "hand")),
    PlanStep("putdown", ("milk-1", "table", "hand")),
)


def test_the_simulator_progresses_the_state_in_original_names(model) -> None:  # type: ignore[no-untyped-def]
    # The kitchen domain has an action and a predicate both called "open": the model maps.
    after = model.apply(START, PLAN[0])
    assert after - START == {("open", "fridge"), ("accessible", "fridge")}
    assert model.unsatisfied(START, PLAN[1]) == (
        frozenset({("accessible", "fridge")}),
        frozenset(),
    )
    assert model.unsatisfied(after, PLAN[0]) == (frozenset(), frozenset({("open", "fridge")}))


def test_look_ahead_finds_the_first_step_that_no_longer_applies(model) -> None:  # type: ignore[no-untyped-def]
    goals = [Goal(("at", "milk-1", "table"))]
    assert look_ahead(model, START, PLAN, 0, goals) is None
    # The milk was moved to the counter: picking it from the fridge (step 2) fails.
    moved = START - {("at", "milk-1", "fridge")} | {("at", "milk-1", "counter")}
    found = look_ahead(model, model.apply(moved, PLAN[0]), PLAN[1:], 1, goals)
    assert found == Discrepancy(
        1,
        "look-ahead",
        frozenset({("at", "milk-1", "fridge")}),
        frozenset(),
        "(pickup milk-1 fridge hand)",
        "the rest of the plan no longer applies",
    )


def test_look_ahead_reports_a_plan_that_would_miss_the_goal(model) -> None:  # type: ignore[no-untyped-def]
    goals = [Goal(("at", "milk-1", "table")), Goal(("open", "fridge"), False)]
    found = look_ahead(model, START, PLAN, 0, goals)
    assert found is not None and found.kind == "goal"
    assert found.unexpected == {("open", "fridge")} and found.step == 2


def test_effect_check_names_the_fact_that_took_the_expected_ones_place(model) -> None:  # type: ignore[no-untyped-def]
    held = START - {("at", "cup-1", "table"), ("handempty", "hand")} | {
        ("holding", "hand", "cup-1")
    }
    step = PlanStep("putdown", ("cup-1", "counter", "hand"))
    expected = model.apply(held, step)
    assert effect_check(2, str(step), held, expected, expected, observable=SEEN) is None
    believed = held - {("holding", "hand", "cup-1")} | {
        ("at", "cup-1", "table"),
        ("handempty", "hand"),
    }
    found = effect_check(2, str(step), held, expected, believed, observable=SEEN)
    assert found is not None
    assert found.missing == {("at", "cup-1", "counter")}
    assert found.unexpected == {("at", "cup-1", "table")}
    assert found.describe() == (
        "effect: step 3 (putdown cup-1 counter hand); missing (at cup-1 counter); "
        "unexpected (at cup-1 table); the step's effect did not show"
    )


def test_compare_only_looks_at_what_can_be_observed(signature: KitchenSignature) -> None:
    assert observable(signature) == SEEN
    expected = START | {("accessible", "fridge")}
    assert compare(0, "x", expected, START, observable=SEEN) is None
    found = compare(0, "x", START, START - {("at", "cup-1", "table")}, observable=SEEN)
    assert found is not None and found.missing == {("at", "cup-1", "table")}


def test_goals_unmet_and_fact_text() -> None:
    goals = [Goal(("at", "cup-1", "table")), Goal(("open", "fridge"), False)]
    assert goals_unmet(START, goals) == ()
    assert goals_unmet(START | {("open", "fridge")}, goals) == (Goal(("open", "fridge"), False),)
    assert fact_text(("open", "fridge"), False) == "(not (open fridge))"


def test_a_discrepancy_is_validated() -> None:
    with pytest.raises(ValueError, match="discrepancy kind must be one of"):
        Discrepancy(0, "oops")
    with pytest.raises(ValueError, match="step must be ≥ 0, got -1"):
        Discrepancy(-1, "effect")
    assert Discrepancy(0, "look-ahead").kind is DiscrepancyKind.LOOK_AHEAD
