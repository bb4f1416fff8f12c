"""for_planner: what goes to unified-planning, and how names come back."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from unified_planning.io import PDDLReader

from groundsym.errors import SourceError
from groundsym.pddl import (
    Domain,
    PlannerTask,
    Problem,
    UnsupportedFeatureError,
    for_planner,
    inline_derived,
    load_domain,
    load_problem,
    parse_domain,
    parse_problem,
    read_text,
    write_formula,
)

ROOT = Path(__file__).resolve().parents[3]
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


def _task(domain_file: str, problem_file: str) -> tuple[Domain, Problem, PlannerTask]:
    domain = load_domain(ROOT / domain_file)
    problem = load_problem(ROOT / problem_file, domain)
    return domain, problem, for_planner(domain, problem)


def _read_with_up(task: PlannerTask, tmp_path: Path) -> object:
    (tmp_path / "d.pddl").write_text(task.domain_text)
    (tmp_path / "p.pddl").write_text(task.problem_text)
    return PDDLReader().parse_problem(str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"))


@pytest.mark.parametrize(("domain_file", "problem_file"), PAIRS)
def test_unified_planning_reads_every_planner_task(
    domain_file: str, problem_file: str, tmp_path: Path
) -> None:
    domain, problem, task = _task(domain_file, problem_file)
    up_problem = _read_with_up(task, tmp_path)
    names = {a.name for a in up_problem.actions}  # type: ignore[attr-defined]
    # actions keep their names: plans need no mapping back in the common case
    assert {task.names.action(n) for n in names} == {a.name for a in domain.actions}
    objects = {o.name for o in up_problem.all_objects}  # type: ignore[attr-defined]
    assert {task.names.object(o) for o in objects} == {o.name for o in problem.objects} | {
        c.name for c in domain.constants
    }


def test_the_kitchen_clashes_are_renamed_and_mapped_back() -> None:
    _, _, task = _task("domains/kitchen.pddl", "problems/set-table-1.pddl")
    assert task.names.predicates == {"open-p": "open"}
    assert task.names.types == {"hand-t": "hand"}
    assert task.names.predicate("open-p") == "open"
    assert task.names.type("hand-t") == "hand"
    assert task.names.to_planner("predicates", "open") == "open-p"
    assert task.names.step("PUTDOWN", ("cup-1", "table", "hand")) == (
        "putdown",
        ("cup-1", "table", "hand"),
    )
    assert "(open-p ?c - container)" in task.domain_text
    assert "(:action open\n" in task.domain_text
    assert "hand - hand-t" in task.problem_text
    # Each clash is said once: where the parser found it (the rename is in task.names).
    messages = [w.message for w in task.warnings]
    assert sum("'open'" in m for m in messages) == 1
    assert sum("'hand'" in m for m in messages) == 1
    assert any(m.startswith("action 'open' has the name of a predicate") for m in messages)
    assert not any("is called 'open-p'" in m for m in messages)


def test_a_fresh_name_avoids_names_already_taken() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types thing)"
        " (:predicates (open ?x - thing) (open-p ?x - thing))"
        " (:action open :parameters (?x - thing) :precondition (open-p ?x) :effect (open ?x)))"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects a - thing) (:init (open-p a)) (:goal (open a)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert task.names.predicates == {"open-p2": "open"}
    assert "(open-p2 ?x - thing)" in task.domain_text


def test_a_self_subtype_reaches_the_planner_without_the_self_reference(tmp_path: Path) -> None:
    _, _, task = _task(
        "tests/data/pddl/regions-domain.pddl", "tests/data/pddl/regions-problem.pddl"
    )
    assert "region - region" not in task.domain_text
    assert "robot - region\n    region - object\n    container - region" in task.domain_text
    up_problem = _read_with_up(task, tmp_path)
    region = up_problem.user_type("region")  # type: ignore[attr-defined]
    assert region.father is None


def test_objects_redeclaring_constants_are_given_once(tmp_path: Path) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types place thing)"
        " (:constants table - place) (:predicates (at ?x - thing ?p - place))"
        " (:action put :parameters (?x - thing ?p - place) :effect (at ?x ?p)))"
    )
    problem = parse_problem(
        "(define (problem p) (:domain d) (:objects cup - thing table - place) (:init)"
        " (:goal (at cup table)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert task.problem_text.count("table") == 1  # only in the goal
    assert "(:objects\n    cup - thing)" in task.problem_text
    _read_with_up(task, tmp_path)


def test_either_is_compiled_to_the_common_supertype_where_sound() -> None:
    _, _, task = _task(
        "tests/data/pddl/constants-domain.pddl", "tests/data/pddl/constants-problem.pddl"
    )
    assert "either" not in task.domain_text
    # the type place is also an action's name: the planner gets it as place-t
    assert ":parameters (?d - dish ?p - place-t ?h - hand)" in task.domain_text
    assert task.names.type("place-t") == "place"
    assert any(
        w.message == "(either cup plate) is given to the planner as its common supertype 'dish'"
        for w in task.warnings
    )


def test_either_becomes_one_action_per_type_where_the_supertype_has_other_objects(
    tmp_path: Path,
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
    up_problem = _read_with_up(task, tmp_path)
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


def test_predicates_used_with_wider_terms_are_widened_for_the_planner() -> None:
    _, _, task = _task("tests/data/pddl/adl-domain.pddl", "tests/data/pddl/adl-problem.pddl")
    assert "(open ?c - location)" in task.domain_text
    assert any("predicate 'open' takes ?c - location" in w.message for w in task.warnings)


def test_derived_predicates_are_inlined_for_the_planner(tmp_path: Path) -> None:
    domain, _, task = _task(
        "tests/data/pddl/derived-domain.pddl", "tests/data/pddl/derived-problem.pddl"
    )
    assert ":derived" not in task.domain_text
    assert "reachable" not in task.domain_text
    assert "(or (open ?y) (not (exists (?c-1 - container) (= ?c-1 ?y))))" in task.domain_text
    assert str(task.warnings[0]) == (
        f"{DATA / 'derived-domain.pddl'}: warning: derived predicate 'reachable' inlined into "
        "the preconditions and goal that use them (unified-planning takes no :derived)"
    )
    assert domain.derived  # the trees given are left as they are
    up_problem = _read_with_up(task, tmp_path)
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


def test_recursive_derived_predicates_are_refused_with_a_clear_message() -> None:
    domain = load_domain(DATA / "recursive-domain.pddl")
    problem = load_problem(DATA / "recursive-problem.pddl", domain)
    with pytest.raises(UnsupportedFeatureError) as caught:
        for_planner(domain, problem)
    assert str(caught.value) == (
        f"{DATA / 'recursive-domain.pddl'}:10:3: derived predicate 'reachable' is recursive "
        "(reachable -> reachable): unified-planning cannot plan with it and it cannot be "
        "inlined; run Fast Downward on the files directly\n"
        "      (:derived (reachable ?a ?b - place)\n"
        "      ^"
    )
    assert caught.value.exit_code == 2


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


def test_either_in_a_predicate_is_always_widened(tmp_path: Path) -> None:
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
    _read_with_up(task, tmp_path)


def test_an_action_named_like_an_object_and_an_object_like_a_function(tmp_path: Path) -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing :action-costs) (:types t)"
        " (:predicates (p ?x - t)) (:functions (total-cost) - number (dist ?x - t) - number)"
        " (:action close :parameters (?x - t)"
        " :effect (and (p ?x) (increase (total-cost) (dist ?x)))))"
    )
    problem = parse_problem(
        "(define (problem q) (:domain d) (:objects close dist - t)"
        " (:init (= (total-cost) 0) (= (dist close) 2) (= (dist dist) 1))"
        " (:goal (and (p close) (p dist))) (:metric minimize (total-cost)))",
        domain=domain,
    )
    task = for_planner(domain, problem)
    assert task.names.actions == {"close-a": "close"}
    assert task.names.objects == {"dist-o": "dist"}
    assert task.names.step("close-a", ("dist-o",)) == ("close", ("dist",))
    assert "(= (dist dist-o) 1)" in task.problem_text
    up_problem = _read_with_up(task, tmp_path)
    assert {a.name for a in up_problem.actions} == {"close-a"}  # type: ignore[attr-defined]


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
