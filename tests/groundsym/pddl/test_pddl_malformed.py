"""Every malformed file of tests/data/pddl/malformed gets its whole message pinned."""

from __future__ import annotations

from pathlib import Path

import pytest

from executive.cli import main
from groundsym.errors import ParseError, SemanticError, SourceError
from groundsym.pddl import (
    Domain,
    UnsupportedFeatureError,
    extend_domain,
    load_domain,
    load_problem,
)

ROOT = Path(__file__).resolve().parents[3]
MALFORMED = Path("tests/data/pddl/malformed")
KITCHEN = Path("domains/kitchen.pddl")

# file -> (error class, whole message); {dir} stands for the directory of the file
EXPECTED: dict[str, tuple[type[SourceError], str]] = {
    "binary-garbage.pddl": (
        ParseError,
        "{dir}/binary-garbage.pddl:1:2: not a text file: byte 0x8b is not UTF-8; "
        "expected a PDDL domain or problem",
    ),
    "derived-changed-by-action.pddl": (
        SemanticError,
        "{dir}/derived-changed-by-action.pddl:8:14: action 'clear' changes derived "
        "predicate 'free': a derived predicate follows from its definition alone; "
        "change what it is derived from\n"
        "        :effect (free ?y)))\n"
        "                 ^",
    ),
    "duplicate-action.pddl": (
        SemanticError,
        "{dir}/duplicate-action.pddl:9:12: duplicate action 'pickup' (first at line "
        "5): give each action its own name\n"
        "      (:action pickup\n"
        "               ^",
    ),
    "duplicate-predicate.pddl": (
        SemanticError,
        "{dir}/duplicate-predicate.pddl:6:6: duplicate predicate 'at' (first at line "
        "5, with other parameters): declare it once\n"
        "        (at ?x - item)))\n"
        "         ^",
    ),
    "empty.pddl": (
        ParseError,
        "{dir}/empty.pddl:1:1: empty file: expected a PDDL domain or problem, "
        "'(define (domain NAME) ...)' or '(define (problem NAME) ...)'\n"
        "    ; nothing here yet\n"
        "    ^",
    ),
    "extra-parenthesis.pddl": (
        ParseError,
        "{dir}/extra-parenthesis.pddl:8:5: expected ')' or '(', got ':effect' (check "
        "the parentheses before it: one is missing or one too many)\n"
        "        :effect (and (holding ?z ?x) (not (at ?x ?y)))))\n"
        "        ^",
    ),
    "function-type.pddl": (
        SemanticError,
        "{dir}/function-type.pddl:5:16: function 'total-cost' has type 'numbr': "
        "expected 'number' (functions of other types are not supported). Did you "
        "mean 'number'?\n"
        "      (:functions (total-cost) - numbr))\n"
        "                   ^",
    ),
    "missing-parenthesis.pddl": (
        ParseError,
        "{dir}/missing-parenthesis.pddl:8:5: expected ')' or '(', got ':effect' "
        "(check the parentheses before it: one is missing or one too many)\n"
        "        :effect (and (holding ?z ?x) (not (at ?x ?y)))))\n"
        "        ^",
    ),
    "misspelt-keyword.pddl": (
        ParseError,
        "{dir}/misspelt-keyword.pddl:7:5: expected ')', ':parameters', "
        "':precondition' or ':effect', got ':precondtion'. Did you mean "
        "':precondition'?\n"
        "        :precondtion (and (at ?x ?y) (handempty ?z))\n"
        "        ^",
    ),
    "misspelt-section.pddl": (
        ParseError,
        "{dir}/misspelt-section.pddl:4:4: expected ':requirements', ':types', "
        "':constants', ':predicates', ':functions', ':action' or ':derived', got "
        "':predicats'. Did you mean ':predicates'?\n"
        "      (:predicats (at ?x - item ?y - location)))\n"
        "       ^",
    ),
    "predicate-parameter-without-question-mark.pddl": (
        SemanticError,
        "{dir}/predicate-parameter-without-question-mark.pddl:4:25: expected a "
        "?variable in predicate 'holding', got 'hand'\n"
        "      (:predicates (holding hand - hand ?x - item)))\n"
        "                            ^",
    ),
    "problem-duplicate-object.pddl": (
        SemanticError,
        "{dir}/problem-duplicate-object.pddl:3:40: duplicate object 'cup' (first at "
        "line 3): declare it once\n"
        "      (:objects cup - item table - surface cup - surface hand - hand)\n"
        "                                           ^",
    ),
    "problem-no-domain.pddl": (
        ParseError,
        "{dir}/problem-no-domain.pddl:1:18: problem 'p1' does not name its domain: "
        "expected (:domain NAME) after (problem NAME)\n"
        "    (define (problem p1)\n"
        "                     ^",
    ),
    "problem-redeclared-constant.pddl": (
        SemanticError,
        "{dir}/problem-redeclared-constant.pddl:3:24: object 'fridge' - surface "
        "re-declares the domain's constant 'fridge' - container: remove it from "
        ":objects (Fast Downward refuses a name declared twice)\n"
        "      (:objects cup - item fridge - surface hand - hand)\n"
        "                           ^",
    ),
    "problem-two-goals.pddl": (
        ParseError,
        "{dir}/problem-two-goals.pddl:6:3: a problem has one :goal; found a second: "
        "join them in one (:goal (and ...))\n"
        "      (:goal (handempty hand)))\n"
        "      ^",
    ),
    "problem-unclosed.pddl": (
        ParseError,
        "{dir}/problem-unclosed.pddl:5:4: expected a name, '=' or 'not', got ':goal' "
        "(check the parentheses before it: one is missing or one too many)\n"
        "      (:goal (holding hand cup)))\n"
        "       ^",
    ),
    "problem-undeclared-object.pddl": (
        SemanticError,
        "{dir}/problem-undeclared-object.pddl:5:18: unknown object or constant "
        "'fridg' (known: cup, hand, table) (in :goal; declare it under :objects or "
        "the domain's :constants)\n"
        "      (:goal (at cup fridg)))\n"
        "                     ^",
    ),
    "problem-variable-as-object.pddl": (
        SemanticError,
        "{dir}/problem-variable-as-object.pddl:3:13: expected a name in :objects, "
        "got variable '?cup'\n"
        "      (:objects ?cup - item table - surface hand - hand)\n"
        "                ^",
    ),
    "problem-variable-in-init.pddl": (
        SemanticError,
        "{dir}/problem-variable-in-init.pddl:4:14: unbound variable '?x' in :init "
        "(bound here: none): add it to :parameters or quantify it with forall/exists\n"
        "      (:init (at ?x table) (handempty hand))\n"
        "                 ^",
    ),
    "problem-wrong-domain.pddl": (
        SemanticError,
        "{dir}/problem-wrong-domain.pddl:2:12: problem 'p1' is for domain "
        "'blocksworld', but the domain given is 'kitchen' (domains/kitchen.pddl): "
        "give the domain file this problem was written for\n"
        "      (:domain blocksworld)\n"
        "               ^",
    ),
    "problem-wrong-type.pddl": (
        SemanticError,
        "{dir}/problem-wrong-type.pddl:4:14: argument 1 of 'at' must be of type "
        "item; 'table' is of type surface (in :init)\n"
        "      (:init (at table cup) (handempty hand))\n"
        "                 ^",
    ),
    "repeated-parameters.pddl": (
        ParseError,
        "{dir}/repeated-parameters.pddl:7:5: action 'drop' has a second :parameters: "
        "give each part once\n"
        "        :parameters (?x - item ?y - location)\n"
        "        ^",
    ),
    "type-cycle.pddl": (
        SemanticError,
        "{dir}/type-cycle.pddl:4:5: type 'container' is its own ancestor: the type "
        "hierarchy has a cycle\n"
        "        container - location\n"
        "        ^",
    ),
    "unbound-variable.pddl": (
        SemanticError,
        "{dir}/unbound-variable.pddl:8:27: unbound variable '?h' in action 'pickup' "
        "(bound here: ?x, ?y, ?z): add it to :parameters or quantify it with "
        "forall/exists\n"
        "        :effect (and (holding ?h ?x) (not (at ?x ?y)))))\n"
        "                              ^",
    ),
    "unclosed-domain.pddl": (
        ParseError,
        "{dir}/unclosed-domain.pddl:42:57: unexpected end of file: expected ')' or "
        "'(' (a parenthesis is not closed)\n"
        "        :effect (and (not (open ?c)) (not (accessible ?c))))\n"
        "                                                            ^",
    ),
    "undeclared-constant.pddl": (
        SemanticError,
        "{dir}/undeclared-constant.pddl:8:20: unknown object or constant 'fridge' "
        "(in action 'chill'; declare it under :constants)\n"
        "        :effect (at ?x fridge)))\n"
        "                       ^",
    ),
    "undeclared-predicate.pddl": (
        SemanticError,
        "{dir}/undeclared-predicate.pddl:8:19: unknown predicate 'hodling' (known: "
        "at, handempty, holding). Did you mean 'holding'? (in action 'pickup'; "
        "declare it under :predicates)\n"
        "        :effect (and (hodling ?z ?x) (not (at ?x ?y)))))\n"
        "                      ^",
    ),
    "undeclared-type.pddl": (
        SemanticError,
        "{dir}/undeclared-type.pddl:4:20: unknown type 'itme' (known: item, "
        "location, object). Did you mean 'item'? (the type of '?x' in predicate "
        "'at'; declare it under :types)\n"
        "      (:predicates (at ?x - itme ?y - location)))\n"
        "                       ^",
    ),
    "unexpected-character.pddl": (
        ParseError,
        "{dir}/unexpected-character.pddl:3:27: unexpected character '&': expected "
        "')', '(' or '-'\n"
        "      (:predicates (at ?x ?y) & (holding ?x)))\n"
        "                              ^",
    ),
    "wrong-arity.pddl": (
        SemanticError,
        "{dir}/wrong-arity.pddl:7:25: predicate 'at' takes 2 arguments (?x - item ?y "
        "- location), got 1 in action 'pickup'\n"
        "        :precondition (and (at ?x) (handempty ?z))\n"
        "                            ^",
    ),
    "type-number.pddl": (
        SemanticError,
        "{dir}/type-number.pddl:3:19: type 'number' is reserved for the values of "
        "functions and cannot be declared (Fast Downward refuses it): rename the "
        "type\n"
        "      (:types process number)\n"
        "                      ^",
    ),
    "unsupported-comparison.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-comparison.pddl:8:36: groundsym supports STRIPS, typing, "
        "ADL, derived predicates and action costs; ':numeric-fluents' (here: '<') is "
        "not supported\n"
        "        :precondition (and (at ?r ?a) (< 0 (fuel ?r)))\n"
        "                                       ^",
    ),
    "unsupported-constraints.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-constraints.pddl:5:4: groundsym supports STRIPS, typing, "
        "ADL, derived predicates and action costs; ':constraints' is not supported\n"
        "      (:constraints (always (exists (?c - coin) (heads ?c))))\n"
        "       ^",
    ),
    "unsupported-durative-action.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-durative-action.pddl:5:4: groundsym supports STRIPS, "
        "typing, ADL, derived predicates and action costs; ':durative-actions' is "
        "not supported\n"
        "      (:durative-action drive\n"
        "       ^",
    ),
    "unsupported-durative-requirement.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-durative-requirement.pddl:2:26: groundsym supports "
        "STRIPS, typing, ADL, derived predicates and action costs; "
        "':durative-actions' (line 2) is not supported\n"
        "      (:requirements :typing :durative-actions)\n"
        "                             ^",
    ),
    "unsupported-fluents.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-fluents.pddl:9:46: groundsym supports STRIPS, typing, "
        "ADL, derived predicates and action costs; ':fluents' (line 2; here: "
        "'increase') is not supported\n"
        "        :effect (and (at ?r ?b) (not (at ?r ?a)) (increase (distance ?a ?b) 1))))\n"
        "                                                 ^",
    ),
    "unsupported-numeric-effect.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-numeric-effect.pddl:9:47: groundsym supports STRIPS, "
        "typing, ADL, derived predicates and action costs; ':numeric-fluents' (line "
        "2; here: 'decrease') is not supported\n"
        "        :effect (and (at ?r ?b) (not (at ?r ?a)) (decrease (fuel ?r) 1))))\n"
        "                                                  ^",
    ),
    "unsupported-oneof-undeclared.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-oneof-undeclared.pddl:7:14: groundsym supports STRIPS, "
        "typing, ADL, derived predicates and action costs; ':non-deterministic' "
        "(here: 'oneof') is not supported\n"
        "        :effect (oneof (heads ?c) (tails ?c))))\n"
        "                 ^",
    ),
    "unsupported-oneof.pddl": (
        UnsupportedFeatureError,
        "{dir}/unsupported-oneof.pddl:2:26: groundsym supports STRIPS, typing, ADL, "
        "derived predicates and action costs; ':non-deterministic' (line 2) is not "
        "supported\n"
        "      (:requirements :typing :non-deterministic)\n"
        "                             ^",
    ),
}


class _Symbol:
    def __init__(self, name: str, function: str) -> None:
        self.name = name
        self.function = function


def _domain_for(name: str) -> Domain:
    kitchen = load_domain(KITCHEN)
    if "redeclared" in name:
        return extend_domain(kitchen, [_Symbol("fridge", "in"), _Symbol("table", "on")])
    return kitchen


def test_the_corpus_has_at_least_twelve_malformed_files_and_each_is_pinned() -> None:
    files = sorted(p.name for p in (ROOT / MALFORMED).glob("*.pddl"))
    assert len(files) >= 12
    assert files == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_malformed_file_gets_its_whole_message(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    kind, message = EXPECTED[name]
    path = MALFORMED / name
    with pytest.raises(SourceError) as caught:
        if name.startswith("problem-"):
            load_problem(path, _domain_for(name))
        else:
            load_domain(path)
    assert type(caught.value) is kind
    assert str(caught.value) == message.replace("{dir}", str(MALFORMED))


def test_check_command_prints_the_message_and_exits_2(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    path = MALFORMED / "misspelt-keyword.pddl"
    assert main(["check", str(path)]) == 2
    _, message = EXPECTED["misspelt-keyword.pddl"]
    err = capsys.readouterr().err
    assert err == "groundsym check: " + message.replace("{dir}", str(MALFORMED)) + "\n"


def test_check_command_checks_a_problem_against_its_domain(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    path = MALFORMED / "problem-wrong-domain.pddl"
    assert main(["check", "domains/kitchen.pddl", str(path)]) == 2
    _, message = EXPECTED["problem-wrong-domain.pddl"]
    assert capsys.readouterr().err.endswith(message.replace("{dir}", str(MALFORMED)) + "\n")


def test_a_missing_file_is_an_input_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nowhere.pddl"
    assert main(["check", str(missing)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym check: {missing}: no such file: expected a PDDL file\n"
    )


def test_a_problem_given_as_the_domain_is_named_as_such(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(ROOT)
    with pytest.raises(ParseError) as caught:
        load_domain("tests/data/pddl/regions-problem.pddl")
    assert str(caught.value) == (
        "tests/data/pddl/regions-problem.pddl:1:18: expected a domain, found problem "
        "'region-kitchen-1': give the domain file here and the problem file after it\n"
        "    (define (problem region-kitchen-1)\n"
        "                     ^"
    )


def test_a_domain_given_as_the_problem_is_named_as_such(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(ROOT)
    with pytest.raises(ParseError) as caught:
        load_problem("domains/kitchen.pddl")
    assert str(caught.value).startswith(
        "domains/kitchen.pddl:9:17: expected a problem, found domain 'kitchen': "
        "give the problem file here\n"
    )


def test_semantic_and_parse_errors_are_input_errors() -> None:
    assert ParseError.exit_code == SemanticError.exit_code == 2
