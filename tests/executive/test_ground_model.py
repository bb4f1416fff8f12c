"""The ground action model: the same answers as unified-planning's simulator, plan checks."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np
import pytest

from groundsym.errors import PlanningError, UnknownNameError
from groundsym.pddl import Domain, Problem, extend_domain, load_domain, load_problem
from groundsym.pddl.plan import Fact, PlanStep
from groundsym.pddl.semantics import GroundModel, Semantics

ROOT = Path(__file__).parents[2]
KITCHEN = ROOT / "domains" / "kitchen.pddl"


@dataclass(frozen=True)
class Symbol:
    """A learned location symbol as extend_domain takes it: a name and a preposition."""

    name: str
    function: str


SYMBOLS = (
    Symbol("fridge", "in"),
    Symbol("cupboard", "in"),
    Symbol("drawer", "in"),
    Symbol("table", "on"),
    Symbol("counter", "on"),
    Symbol("shelf", "on"),
)


@pytest.fixture(scope="module")
def kitchen() -> tuple[Domain, Problem]:
    """The kitchen extended with location symbols, and a problem made as the executive makes it."""
    from executive.problems import make_problem
    from groundsym.snapshot import ObjectState, WorldState

    domain = extend_domain(load_domain(KITCHEN), SYMBOLS)
    state = WorldState(
        (
            ObjectState("milk-1", "milk", "fridge"),
            ObjectState("cup-1", "cup", "table"),
            ObjectState("plate-1", "plate", "cupboard"),
            ObjectState("knife-1", "knife", "drawer"),
            ObjectState("cereal-1", "cereal", "shelf"),
            ObjectState("cup-2", "cup", None),
        ),
        {"fridge": False, "cupboard": True, "drawer": False},
        {"left": None, "right": "cup-2"},
    )
    problem = make_problem(domain, state, ["(at milk-1 table)", "(at cup-2 counter)"])
    return domain, problem


def _members(domain: Domain, problem: Problem) -> dict[str, list[str]]:
    typed = {c.name: c.type for c in domain.constants}
    typed.update((o.name, o.type) for o in problem.objects)
    return {
        t: sorted(o for o, own in typed.items() if domain.is_subtype(own, t))
        for t in domain.type_names()
    }


def _ground_facts(domain: Domain, members: dict[str, list[str]]) -> list[Fact]:
    facts: list[Fact] = []
    for predicate in domain.predicates:
        ranges = [members[p.type] for p in predicate.parameters]
        facts += [(predicate.name, *args) for args in product(*ranges)]
    return facts


def _steps(domain: Domain, members: dict[str, list[str]]) -> list[PlanStep]:
    steps: list[PlanStep] = []
    for action in domain.actions:
        ranges = [members[p.type] for p in action.parameters]
        steps += [PlanStep(action.name, args) for args in product(*ranges)]
    return steps


def test_the_model_answers_as_unified_planning_s_simulator(
    kitchen: tuple[Domain, Problem],
) -> None:
    from executive.execution.up_model import up_model

    domain, problem = kitchen
    semantics = Semantics(domain)
    assert semantics.supports(problem)
    ours: GroundModel = semantics.model(problem)
    theirs = up_model(domain, problem)  # what the monitor uses: the planner-side task, mapped
    members = _members(domain, problem)
    facts = _ground_facts(domain, members)
    steps = _steps(domain, members)
    rng = np.random.default_rng(3)
    start = ours.initial_state()
    states = [start]
    walk = start
    for _ in range(60):  # states the plan reaches: a walk through steps that apply
        applicable = [s for s in steps if ours.unsatisfied(walk, s) == (frozenset(), frozenset())]
        walk = ours.apply(walk, applicable[int(rng.integers(len(applicable)))])
        states.append(walk)
    for density in (0.1, 0.3, 0.6):  # states the world can surprise the robot with
        for _ in range(20):
            states.append(frozenset(f for f in facts if rng.random() < density))
    # facts the task does not have: an object seen after planning, a wrong type, a name
    strangers = {("at", "ghost-1", "table"), ("at", "table", "cup-1"), ("seen", "cup-1")}
    states += [state | strangers for state in states[::10]]
    compared = {"applies": 0, "fails": 0, "negative": 0}
    for state in states:
        for index in rng.choice(len(steps), size=12, replace=False):
            step = steps[int(index)]
            answer = ours.unsatisfied(state, step)
            assert answer == theirs.unsatisfied(state, step), (sorted(state), step)
            assert ours.apply(state, step) == theirs.apply(state, step), (sorted(state), step)
            compared["fails" if answer[0] or answer[1] else "applies"] += 1
            compared["negative"] += bool(answer[1])
    # both kinds of answer were among them, failing negative preconditions too
    assert min(compared.values()) >= 20, compared


def test_unknown_names_are_told_as_the_simulator_tells_them(
    kitchen: tuple[Domain, Problem],
) -> None:
    from executive.execution.up_model import up_model

    domain, problem = kitchen
    ours = Semantics(domain).model(problem)
    theirs = up_model(domain, problem)
    state = ours.initial_state()
    for step in (PlanStep("fly", ("cup-1",)), PlanStep("pickup", ("cup-1", "attic", "left"))):
        with pytest.raises(UnknownNameError) as mine:
            ours.unsatisfied(state, step)
        with pytest.raises(UnknownNameError) as up:
            theirs.unsatisfied(state, step)
        assert str(mine.value) == str(up.value)
    with pytest.raises(PlanningError) as error:
        ours.apply(state, PlanStep("pickup", ("cup-1",)))
    assert str(error.value) == "(pickup cup-1) has 1 arguments; pickup takes 3"


def test_plans_are_checked_step_by_step(kitchen: tuple[Domain, Problem]) -> None:
    domain, problem = kitchen
    semantics = Semantics(domain)
    plan = (
        PlanStep("open", ("fridge", "left")),
        PlanStep("pickup", ("milk-1", "fridge", "left")),
        PlanStep("putdown", ("milk-1", "table", "left")),
        PlanStep("putdown", ("cup-2", "counter", "right")),
    )
    assert semantics.validate(problem, plan) is None
    assert semantics.failure(problem, plan[1:]) == (
        1,
        "step 1 (pickup milk-1 fridge left) is not applicable (its precondition is false)",
    )
    assert semantics.failure(problem, plan[:3]) == (4, "the goal is false after the last step")
    assert semantics.validate(problem, (PlanStep("open", ("table", "left")),)) == (
        "step 1 (open table left): table is not of type container"
    )


def test_tasks_outside_the_fragment_are_not_taken() -> None:
    data = ROOT / "tests" / "data" / "pddl"
    for name, taken in (("adl", True), ("costs", True), ("derived", True), ("constants", False)):
        domain = load_domain(data / f"{name}-domain.pddl")
        problem = load_problem(data / f"{name}-problem.pddl", domain)
        assert Semantics(domain).supports(problem) is taken, name
