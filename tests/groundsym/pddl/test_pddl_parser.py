"""Parsing and writing: round trips over every shipped file, positions, case, the AST's checks."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.errors import SourceError
from groundsym.pddl import (
    Action,
    And,
    Atom,
    Domain,
    Exists,
    Forall,
    Formula,
    Function,
    FunctionTerm,
    Imply,
    Increase,
    Metric,
    Not,
    Number,
    Operation,
    Or,
    PddlValueError,
    Position,
    Predicate,
    Problem,
    TypedName,
    When,
    for_planner,
    load_domain,
    load_problem,
    parse_domain,
    parse_formula,
    parse_problem,
    read_text,
    write_domain,
    write_problem,
)
from groundsym.pddl.parser import _parser

ROOT = Path(__file__).resolve().parents[3]
# every file in these directories, including files added later
PDDL_DIRS = ("domains", "problems", "tests/data/pddl")
PDDL_FILES = sorted(str(p.relative_to(ROOT)) for d in PDDL_DIRS for p in (ROOT / d).glob("*.pddl"))


def _is_problem(text: str) -> bool:
    return "(problem" in text.lower().replace("( ", "(")


PROBLEM_FILES = [f for f in PDDL_FILES if _is_problem(read_text(ROOT / f))]


def _domains() -> dict[str, Domain]:
    found = {}
    for name in PDDL_FILES:
        text = read_text(ROOT / name)
        if not _is_problem(text):
            d = parse_domain(text, name)
            found[d.name] = d
    return found


def test_the_corpus_covers_what_the_parser_promises() -> None:
    assert len(PDDL_FILES) >= 15
    texts = " ".join(read_text(ROOT / f).lower() for f in PDDL_FILES)
    for construct in (
        "item-at",
        "putdown_to_region",
        "region container - region",
        ":constants",
        "(either",
        ":derived",
        "(increase",
        ":metric",
        "(imply",
        "(exists",
        "(forall",
        "(when",
        "(= ",
        "hand - hand",
    ):
        assert construct in texts, construct


@pytest.mark.parametrize("name", PDDL_FILES)
def test_parse_write_parse_gives_the_same_tree(name: str) -> None:
    text = read_text(ROOT / name)
    if _is_problem(text):
        first: Domain | Problem = parse_problem(text, name)
        again: Domain | Problem = parse_problem(write_problem(first), "written.pddl")
        assert write_problem(again) == write_problem(first)
    else:
        first = parse_domain(text, name)
        again = parse_domain(write_domain(first), "written.pddl")
        assert write_domain(again) == write_domain(first)
    assert again == first


@pytest.mark.parametrize("name", PROBLEM_FILES)
def test_every_problem_checks_against_its_domain(name: str) -> None:
    text = read_text(ROOT / name)
    domains = _domains()
    problem = parse_problem(text, name)
    assert load_problem(ROOT / name, domains[problem.domain_name]) == problem


def test_positions_are_recorded_but_do_not_take_part_in_equality() -> None:
    domain = load_domain(ROOT / "domains/kitchen.pddl")
    opening = domain.action("open")
    assert opening is not None
    assert opening.pos == Position(34, 12)
    at = domain.predicate("at")
    assert at is not None and at.parameters[1].pos.line == at.pos.line
    moved = parse_domain("\n" * 100 + write_domain(domain))
    assert moved == domain
    moved_open = moved.action("open")
    assert moved_open is not None and moved_open.pos.line > 100


def test_keywords_are_case_insensitive_and_names_lower_cased_once() -> None:
    domain = load_domain(ROOT / "tests/data/pddl/costs-domain.pddl")
    assert domain.name == "costly-kitchen"
    assert [a.name for a in domain.actions] == ["go", "grab", "drop"]
    assert domain.requirements == (":strips", ":typing", ":action-costs")
    go = domain.actions[0]
    assert [p.name for p in go.parameters] == ["?r", "?a", "?b"]
    assert isinstance(go.effect, And)
    increase = go.effect.parts[-1]
    assert increase == Increase(FunctionTerm("total-cost"), FunctionTerm("distance", ("?a", "?b")))


def test_problem_metric_and_numeric_init_are_read() -> None:
    problem = load_problem(ROOT / "tests/data/pddl/costs-problem.pddl")
    assert problem.metric == Metric("minimize", FunctionTerm("total-cost"))
    assert sum(1 for e in problem.init if not isinstance(e, Atom)) == 5


def test_a_keyword_is_a_name_where_a_name_is_expected() -> None:
    domain = parse_domain(
        "(define (domain d) (:predicates (either ?x) (at ?x ?y) (domain ?x))"
        " (:action not :parameters (?x ?y) :precondition (and (either ?x) (domain ?y))"
        " :effect (at ?x ?y)))"
    )
    assert [p.name for p in domain.predicates] == ["either", "at", "domain"]
    assert domain.actions[0].name == "not"


def test_empty_precondition_effect_and_goal_are_empty_conjunctions() -> None:
    domain = load_domain(ROOT / "tests/data/pddl/adl-domain.pddl")
    action = domain.action("open-it")
    assert action is not None and action.precondition == And(())
    problem = parse_problem("(define (problem p) (:domain d) (:objects) (:init) (:goal ()))")
    assert problem.goal == And(())


def test_the_parser_is_built_once() -> None:
    assert _parser() is _parser()


def test_writer_output_is_read_by_fast_downward() -> None:
    import importlib
    import io

    lisp = importlib.import_module("fast_downward.translate.pddl_parser.lisp_parser")
    parsing = importlib.import_module("fast_downward.translate.pddl_parser.parsing_functions")
    domains = _domains()
    checked = 0
    for name in PDDL_FILES:
        text = read_text(ROOT / name)
        if not _is_problem(text):
            continue
        problem = parse_problem(text, name)
        domain = domains[problem.domain_name]
        if domain.derived:  # what the planner is refused, Fast Downward reads as written
            domain_text, problem_text = write_domain(domain), write_problem(problem)
        else:
            task = for_planner(domain, problem)
            domain_text, problem_text = task.domain_text, task.problem_text
        task = parsing.parse_task(
            lisp.parse_nested_list(io.StringIO(domain_text)),
            lisp.parse_nested_list(io.StringIO(problem_text)),
        )
        assert {o.name for o in task.objects} >= {o.name for o in problem.objects}
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: TypedName("Cup"), "illegal PDDL term 'Cup'"),
        (lambda: TypedName("cup", ("Item",)), "illegal PDDL type 'Item'"),
        (lambda: Atom("at", ("cup 1", "table")), "illegal PDDL term 'cup 1'"),
        (lambda: Atom("=", ("?x",)), "equality takes 2 arguments, got 1"),
        (lambda: Atom("on-top!", ()), "illegal PDDL predicate 'on-top!'"),
        (lambda: Number("one"), "expected a number such as 1 or 2.5, got 'one'"),
        (lambda: Number("nan"), "expected a number such as 1 or 2.5, got 'nan'"),
        (lambda: Number("-1"), "expected a number such as 1 or 2.5, got '-1'"),
        (lambda: Operation("%", (Number("1"), Number("2"))), "expected one of + - * /, got '%'"),
        (lambda: Metric("reduce", Number("1")), "expected minimize or maximize, got 'reduce'"),
        (lambda: FunctionTerm("Total-Cost"), "illegal PDDL function 'Total-Cost'"),
        (lambda: FunctionTerm("distance", ("a b",)), "illegal PDDL term 'a b'"),
        (lambda: Predicate("at!"), "illegal PDDL predicate 'at!'"),
        (lambda: Function("9lives"), "illegal PDDL function '9lives'"),
        (lambda: Action("put down"), "illegal PDDL action 'put down'"),
        (lambda: Domain("my domain"), "illegal PDDL domain name 'my domain'"),
        (lambda: Problem("p 1", "d"), "illegal PDDL problem name 'p 1'"),
        (lambda: Problem("p", "2d"), "illegal PDDL domain name '2d'"),
    ],
)
def test_nodes_refuse_illegal_values(make: object, message: str) -> None:
    with pytest.raises(PddlValueError, match="^" + re.escape(message)):
        make()  # type: ignore[operator]


def test_nodes_take_lists_and_store_tuples() -> None:
    atom = Atom("at", ["cup", "table"])  # type: ignore[arg-type]
    assert atom.args == ("cup", "table")
    assert And([atom]).parts == (atom,)  # type: ignore[arg-type]
    assert TypedName("cup", ["object"]).types == ()  # type: ignore[arg-type]


# ---- property: any formula survives writing and reading --------------------------------

_OBJECTS = ("cup", "table", "fridge-1", "hand_2")
_VARS = ("?x", "?y")
_terms = st.sampled_from(_OBJECTS + _VARS)
_atoms = st.builds(
    Atom,
    st.sampled_from(("at", "open", "on-top", "handempty")),
    st.lists(_terms, max_size=3).map(tuple),
)
_equalities = st.builds(lambda a, b: Atom("=", (a, b)), _terms, _terms)
_variables = st.lists(
    st.builds(TypedName, st.sampled_from(_VARS), st.sampled_from(((), ("item",), ("a", "b")))),
    min_size=1,
    max_size=2,
    unique_by=lambda v: v.name,
).map(tuple)


def _compound(inner: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
    return st.one_of(
        st.builds(Not, inner),
        st.lists(inner, max_size=3).map(lambda parts: And(tuple(parts))),
        st.lists(inner, max_size=3).map(lambda parts: Or(tuple(parts))),
        st.builds(Imply, inner, inner),
        st.builds(Exists, _variables, inner),
        st.builds(Forall, _variables, inner),
    )


_formulas = st.recursive(st.one_of(_atoms, _equalities), _compound, max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(goal=_formulas, objects=st.lists(st.sampled_from(_OBJECTS), unique=True).map(tuple))
def test_any_goal_survives_write_and_parse(goal: Formula, objects: tuple[str, ...]) -> None:
    problem = Problem(
        "p",
        "kitchen",
        objects=tuple(TypedName(o, ("item",)) for o in objects),
        goal=goal,
    )
    assert parse_problem(write_problem(problem), check=False) == problem


@settings(max_examples=50, deadline=None)
@given(text=st.text(alphabet=st.sampled_from(list("()?-:; \nabdefinoprst=\t")), max_size=120))
def test_arbitrary_text_parses_or_raises_a_located_error(text: str) -> None:
    try:
        parse_domain(text, "x.pddl")
    except SourceError as exc:
        assert str(exc).startswith("x.pddl")


_literals = st.one_of(
    _atoms,
    st.builds(Not, _atoms),
    st.builds(
        Increase,
        st.just(FunctionTerm("total-cost")),
        st.one_of(
            st.sampled_from(("1", "2.5", "10")).map(Number),
            st.just(FunctionTerm("distance", ("?x", "?y"))),
        ),
    ),
)


def _effects(inner: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
    return st.one_of(
        st.lists(inner, max_size=3).map(lambda parts: And(tuple(parts))),
        st.builds(Forall, _variables, inner),
        st.builds(When, _formulas, inner),
    )


@settings(max_examples=100, deadline=None)
@given(
    precondition=st.one_of(st.none(), _formulas),
    effect=st.one_of(st.none(), st.recursive(_literals, _effects, max_leaves=8)),
)
def test_any_action_survives_write_and_parse(
    precondition: Formula | None, effect: Formula | None
) -> None:
    domain = Domain(
        "d",
        requirements=(":adl",),
        actions=(Action("act", (TypedName("?x", ("item",)),), precondition, effect),),
    )
    assert parse_domain(write_domain(domain), check=False) == domain


def test_crlf_tabs_and_a_byte_order_mark_are_read() -> None:
    text = read_text(ROOT / "domains/kitchen.pddl")
    odd = "\ufeff" + text.replace("\n", "\r\n").replace("  ", "\t")
    assert parse_domain(odd) == parse_domain(text)
    with pytest.raises(SourceError) as caught:
        parse_domain("(define (domain d)\r\n\t(:predicats (p)))", "tabs.pddl")
    assert str(caught.value).startswith("tabs.pddl:2:3: expected ")
    assert str(caught.value).endswith("\n     (:predicats (p)))\n      ^")


def test_a_formula_is_parsed_on_its_own() -> None:
    assert parse_formula("(and (AT cup-1 table) (not (open fridge)))") == And(
        (Atom("at", ("cup-1", "table")), Not(Atom("open", ("fridge",))))
    )
    with pytest.raises(SourceError) as caught:
        parse_formula("(at cup-1 table")
    assert str(caught.value) == (
        "<input>:1:16: unexpected end of file: expected ')', a name or a ?variable "
        "(a parenthesis is not closed)\n"
        "    (at cup-1 table\n"
        "                   ^"
    )


_typed_names = st.lists(
    st.builds(
        TypedName,
        st.sampled_from(("cup", "table", "fridge", "hand", "a-1", "b_2")),
        st.sampled_from(((), ("item",), ("place",), ("item", "place"))),
    ),
    max_size=8,
    unique_by=lambda n: n.name,
).map(tuple)


@settings(max_examples=100, deadline=None)
@given(objects=_typed_names)
def test_any_typed_list_survives_write_and_parse(objects: tuple[TypedName, ...]) -> None:
    problem = Problem("p", "d", objects=objects)
    assert parse_problem(write_problem(problem), check=False).objects == objects


@settings(max_examples=30, deadline=None)
@given(flips=st.lists(st.booleans(), min_size=64, max_size=64))
def test_case_of_keywords_and_names_does_not_matter(flips: list[bool]) -> None:
    text = read_text(ROOT / "domains/kitchen.pddl")
    mixed = "".join(
        c.upper() if flips[i % len(flips)] and not text.startswith(";", i) else c
        for i, c in enumerate(text)
    )
    assert parse_domain(mixed) == parse_domain(text)


def test_the_pddl_package_loads_neither_the_planner_nor_the_executive() -> None:
    import subprocess
    import sys

    code = (
        "import sys, groundsym.pddl; "
        "print(' '.join(m for m in sys.modules if m.split('.')[0] in "
        "('unified_planning', 'pybullet', 'executive', 'sim', 'up_fast_downward')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
