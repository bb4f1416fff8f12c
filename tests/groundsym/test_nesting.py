"""Nesting depth (issue 15, finding 8): measured before any parser recurses."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from groundsym.errors import KnowledgeBaseError, ParseError, SourceError
from groundsym.files import load_json, parse_json
from groundsym.knowledge import KnowledgeBase
from groundsym.nesting import (
    MAX_JSON_DEPTH,
    MAX_PDDL_DEPTH,
    MAX_TOML_DEPTH,
    first_too_deep,
    json_too_deep,
    line_and_column,
    pddl_too_deep,
    toml_too_deep,
)
from groundsym.pddl import parse_formula
from groundsym.store import read_observations

DEEP = 100_000


def _reference(text: str, limit: int) -> int | None:
    depth = 0
    for i, char in enumerate(text):
        if char == "(":
            depth += 1
            if depth > limit:
                return i
        elif char == ")":
            depth = max(depth - 1, 0)
    return None


@given(st.text(alphabet="()x", max_size=300), st.integers(0, 12), st.integers(1, 40))
def test_nesting_depth_measure_agrees_with_a_plain_loop(text: str, limit: int, chunk: int) -> None:
    expected = _reference(text, limit)
    assert first_too_deep(text, "(", ")", limit, chunk=chunk) == expected  # the bracket loop
    assert first_too_deep(text, "(", ")", limit, chunk=chunk, loop_below=0) == expected  # numpy


def test_nesting_depth_of_a_domain_of_many_brackets_needs_no_numpy() -> None:
    code = (
        "import sys; from groundsym.nesting import pddl_too_deep; "
        "text = '(and ' + '(at a b) ' * 5000 + ')'; "
        "print(pddl_too_deep(text), pddl_too_deep('(' * 300 + ')' * 300), 'numpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["None", "200", "False"]


def test_nesting_depth_an_unmatched_closer_does_not_hide_a_deep_nesting() -> None:
    text = ")" * 50 + "(" * 11
    assert first_too_deep(text, "(", ")", 10) == 60


def test_nesting_depth_ignores_pddl_comments_and_json_strings() -> None:
    assert pddl_too_deep("; " + "(" * 500 + "\n(and)", 10) is None
    assert pddl_too_deep("(" * 11, 10) == 10
    assert json_too_deep(json.dumps({"a": "[" * 500 + '\\"{'}), 10) is None
    assert json_too_deep("[" * 6 + "{" * 5, 10) == 10


def test_nesting_depth_line_and_column() -> None:
    assert line_and_column("ab\ncd(", 5) == (2, 3)
    assert line_and_column("(", 0) == (1, 1)


def test_nesting_depth_pddl_bound_is_parsed_and_one_deeper_is_refused() -> None:
    atom = "(at cup-1 table)"
    deep_enough = "(not " * (MAX_PDDL_DEPTH - 1) + atom + ")" * (MAX_PDDL_DEPTH - 1)
    assert parse_formula(deep_enough) is not None
    too_deep = "(not " + deep_enough + ")"
    with pytest.raises(ParseError) as caught:
        parse_formula(too_deep)
    assert (caught.value.line, caught.value.column) == (1, 5 * MAX_PDDL_DEPTH + 1)
    assert caught.value.message == (
        f"parentheses nested deeper than {MAX_PDDL_DEPTH} levels: expected a flatter formula "
        "(one (and ...) or (or ...) holds any number of parts)"
    )


def test_nesting_depth_of_100000_in_pddl_is_a_parse_error() -> None:
    with pytest.raises(ParseError) as caught:
        parse_formula("\n" + "(and " * DEEP + "(at cup-1 table)" + ")" * DEEP, "goal.pddl")
    shown = str(caught.value).splitlines()
    assert shown[0].startswith(f"goal.pddl:2:{5 * MAX_PDDL_DEPTH + 1}: parentheses nested")
    # the quoted line is cut around the caret, not printed whole
    assert len(shown[1]) < 140 and shown[1][shown[2].index("^")] == "("


def test_nesting_depth_of_100000_in_json_is_a_decode_error() -> None:
    text = "[" * DEEP + "]" * DEEP
    with pytest.raises(json.JSONDecodeError) as caught:
        load_json(text)
    assert (caught.value.lineno, caught.value.colno) == (1, MAX_JSON_DEPTH + 1)

    class _Error(SourceError):
        pass

    with pytest.raises(_Error) as located:
        parse_json('{"a":\n' + text + "}", "x.json", _Error)
    assert str(located.value).splitlines()[0] == (
        f"x.json:2:{MAX_JSON_DEPTH}: expected JSON: arrays and objects nested deeper than "
        f"{MAX_JSON_DEPTH} levels"
    )


def test_nesting_depth_of_100000_in_an_observation_line(tmp_path: Path) -> None:
    good = '{"label": "cup", "mean": [0, 0, 0], "sigma": 0.01, "action": "putdown"}'
    path = tmp_path / "obs.jsonl"
    path.write_text(good + "\n" + '{"label": ' + "[" * DEEP + "]" * DEEP + "}\n")
    with pytest.raises(SourceError) as caught:
        read_observations(path)
    assert str(caught.value).splitlines()[0] == (
        f"{path}:2:{MAX_JSON_DEPTH + 10}: not a JSON object: arrays and objects nested "
        f"deeper than {MAX_JSON_DEPTH} levels"
    )


def test_nesting_depth_of_100000_in_a_knowledge_base() -> None:
    with pytest.raises(KnowledgeBaseError) as caught:
        KnowledgeBase.from_json_text("[" * DEEP, path="kb.json")
    assert str(caught.value).splitlines()[0] == (
        f"kb.json:1:{MAX_JSON_DEPTH + 1}: expected a JSON knowledge base, arrays and objects "
        f"nested deeper than {MAX_JSON_DEPTH} levels"
    )


def test_nesting_depth_toml_ignores_strings_and_comments() -> None:
    assert toml_too_deep('a = "[[[[#"  # [[[[[[\nb = [[1]]\n', 2) is None
    assert toml_too_deep("a = '[[[['\nb = [[[1]]]\n", 2) == 17


def test_nesting_depth_of_100000_in_an_ontology() -> None:
    from groundsym.ontology import Ontology

    with pytest.raises(SourceError) as caught:
        Ontology.parse("[classes]\nfood = " + "[" * DEEP + "]" * DEEP + "\n", "deep.toml")
    assert (caught.value.line, caught.value.column) == (2, 8 + MAX_TOML_DEPTH)
    assert f"nested deeper than {MAX_TOML_DEPTH} levels" in caught.value.message
