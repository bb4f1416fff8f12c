"""for_planner: every shipped task reaches the planner, and is a fixed point."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.errors import SourceError
from groundsym.pddl import (
    Domain,
    PlannerTask,
    Problem,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    read_text,
)

ROOT = Path(__file__).resolve().parents[4]
DATA = ROOT / "tests/data/pddl"

PAIRS = [
    ("domains/kitchen.pddl", "tests/data/pddl/hands-problem.pddl"),
    *[
        ("domains/kitchen.pddl", str(p.relative_to(ROOT)))
        for p in (ROOT / "problems").glob("*.pddl")
    ],
    *[
        (f"tests/data/pddl/{stem}-domain.pddl", f"tests/data/pddl/{stem}-problem.pddl")
        for stem in ("regions", "constants", "costs", "adl", "untyped", "derived", "unordered")
    ],
]

ReadWithUp = Callable[[PlannerTask], object]


def _task(domain_file: str, problem_file: str) -> tuple[Domain, Problem, PlannerTask]:
    domain = load_domain(ROOT / domain_file)
    problem = load_problem(ROOT / problem_file, domain)
    return domain, problem, for_planner(domain, problem)


@pytest.mark.parametrize(("domain_file", "problem_file"), PAIRS)
def test_unified_planning_reads_every_planner_task(
    domain_file: str, problem_file: str, read_with_up: ReadWithUp
) -> None:
    domain, problem, task = _task(domain_file, problem_file)
    up_problem = read_with_up(task)
    names = {a.name for a in up_problem.actions}  # type: ignore[attr-defined]
    # actions keep their names: plans need no mapping back in the common case
    assert {task.names.action(n) for n in names} == {a.name for a in domain.actions}
    objects = {o.name for o in up_problem.all_objects}  # type: ignore[attr-defined]
    assert {task.names.object(o) for o in objects} == {o.name for o in problem.objects} | {
        c.name for c in domain.constants
    }


def test_for_planner_is_pure() -> None:
    domain = load_domain(ROOT / "domains/kitchen.pddl")
    problem = load_problem(DATA / "hands-problem.pddl", domain)
    before = (domain, problem)
    for_planner(domain, problem)
    assert (domain.predicate("open"), problem.objects) == (
        before[0].predicate("open"),
        before[1].objects,
    )
    assert domain.predicate("open") is not None


def test_the_warnings_come_in_the_order_of_the_compilers() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing :derived-predicates)"
        " (:types cup plate bowl - dish place)"
        " (:predicates (at ?d - dish ?p - place) (near ?d - dish) (held ?c - cup))"
        " (:derived (near ?d - dish) (exists (?p - place) (at ?d ?p)))"
        " (:action take :parameters (?d - (either cup plate) ?p - place)"
        " :precondition (near ?d) :effect (held ?d)))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects c - cup b - bowl take - place)"
        " (:init (at c take)) (:goal (held c)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert [w.message.split(" (")[0] for w in task.warnings] == [
        "derived predicate 'near' inlined into the preconditions and goal that use them",
        "action 'take' is called 'take-a' in the planner's task",
        "predicate 'held' takes ?c - dish in the planner's task",
        "action 'take' is given to the planner as 'take-cup'",
        "action 'take' is given to the planner as 'take-plate'",
    ]
    assert dict(task.names.actions) == {"take-a": "take", "take-cup": "take", "take-plate": "take"}


def _fast_downward_reads(domain_text: str, problem_text: str) -> None:
    import contextlib
    import importlib
    import io

    lisp = importlib.import_module("fast_downward.translate.pddl_parser.lisp_parser")
    parsing = importlib.import_module("fast_downward.translate.pddl_parser.parsing_functions")
    with contextlib.redirect_stdout(io.StringIO()):
        parsing.parse_task(
            lisp.parse_nested_list(io.StringIO(domain_text)),
            lisp.parse_nested_list(io.StringIO(problem_text)),
        )


@settings(max_examples=60, deadline=None)
@given(
    pair=st.sampled_from(PAIRS),
    cut=st.tuples(st.floats(0, 1), st.floats(0, 1), st.integers(1, 25), st.booleans()),
)
def test_whatever_passes_the_checks_fast_downward_reads_for_the_planner(
    pair: tuple[str, str], cut: tuple[float, float, int, bool]
) -> None:
    """Mutate a corpus file: it is refused with a located error, or the planner reads it."""
    domain_text, problem_text = (read_text(ROOT / f) for f in pair)
    where, source, length, in_domain = cut
    text = domain_text if in_domain else problem_text
    k, j = int(where * len(text)), int(source * len(text))
    text = text[:k] + text[j : j + length] + text[k:]
    domain_text, problem_text = (text, problem_text) if in_domain else (domain_text, text)
    try:
        domain = parse_domain(domain_text, "d.pddl")
        problem = parse_problem(problem_text, "p.pddl", domain=domain)
        task = for_planner(domain, problem)
    except SourceError as exc:
        assert str(exc).startswith(("d.pddl:", "p.pddl:"))
        return
    _fast_downward_reads(task.domain_text, task.problem_text)


@pytest.mark.parametrize(("domain_file", "problem_file"), PAIRS)
def test_the_planner_task_is_clean_and_a_fixed_point(domain_file: str, problem_file: str) -> None:
    _, _, task = _task(domain_file, problem_file)
    domain = parse_domain(task.domain_text)
    problem = parse_problem(task.problem_text, domain=domain)
    assert domain.warnings == problem.warnings == ()
    again = for_planner(domain, problem)
    assert (again.domain_text, again.problem_text) == (task.domain_text, task.problem_text)
    assert again.warnings == ()
    assert again.names == type(again.names)()
