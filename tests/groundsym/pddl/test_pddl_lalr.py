"""groundsym's LALR loop over lark's tables parses as lark's own parser does, errors included.

Every PDDL file of the repository and generated token soups are parsed twice: by
:class:`groundsym.pddl.lalr.Parser` and by lark's LALR parser with its contextual lexer,
both with the same builder. The outcome (the tree, or the error's kind, place and the
terminals it names) must be the same.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import lark
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.errors import InputError
from groundsym.pddl.lalr import (
    Token,
    UnexpectedCharactersError,
    UnexpectedInputError,
    UnexpectedTokenError,
    build_tables,
)
from groundsym.pddl.parser import _GRAMMAR, START, _Build, _LocatedError, make_parser

ROOT = Path(__file__).parents[3]
GRAMMAR = _GRAMMAR.read_text(encoding="utf-8")
FILES = sorted(
    p
    for folder in ("domains", "problems", "tests/data/pddl")
    for p in (ROOT / folder).rglob("*.pddl")
)


class _ViaLark:
    """The builder of groundsym's parser, called by lark with its tokens made groundsym's."""

    def __init__(self) -> None:
        self._build = _Build()

    def __getattr__(self, name: str) -> Callable[[list[Any]], Any]:
        if name.isupper() or name.startswith("_"):
            raise AttributeError(name)  # no terminal callbacks
        method = getattr(self._build, name)

        def call(children: list[Any]) -> Any:
            return method([_ours(c) for c in children])

        return call


def _ours(child: Any) -> Any:
    if isinstance(child, lark.Token):
        return Token(child.type, str(child), child.start_pos, child.line, child.column)
    return child


@functools.cache
def lark_parser() -> lark.Lark:
    return lark.Lark(
        GRAMMAR,
        parser="lalr",
        lexer="contextual",
        start=list(START),
        maybe_placeholders=False,
        transformer=_ViaLark(),
    )


@functools.cache
def our_parser() -> Any:
    return make_parser(GRAMMAR, None)


def _outcome(parse: Callable[[], Any]) -> tuple[Any, ...]:
    try:
        return ("tree", parse())
    except (_LocatedError, InputError) as exc:
        return ("builder", str(exc))
    except (UnexpectedTokenError, lark.exceptions.UnexpectedToken) as exc:
        token = exc.token
        return (
            "token",
            token.type,
            str(token.value) if token.type != "$END" else "",
            exc.line if token.type != "$END" else None,
            exc.column if token.type != "$END" else None,
            frozenset(exc.accepts or exc.expected),
            frozenset(exc.expected),
        )
    except (UnexpectedCharactersError, lark.exceptions.UnexpectedCharacters) as exc:
        return ("char", exc.pos_in_stream, exc.line, exc.column, frozenset(exc.allowed))


def assert_same(text: str, start: str = "start") -> None:
    ours = _outcome(lambda: our_parser().parse(text, start))
    theirs = _outcome(lambda: lark_parser().parse(text, start=start))
    assert ours == theirs, text


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(ROOT)) for p in FILES])
def test_every_pddl_file_of_the_repository_parses_as_lark_parses_it(path: Path) -> None:
    text = path.read_text(encoding="utf-8", errors="replace").lstrip("\ufeff")
    assert_same(text)


WORDS = [
    "(", ")", "(", ")", "define", "domain", "problem", "d", ":requirements", ":strips",
    ":typing", ":types", ":constants", ":predicates", ":action", ":parameters",
    ":precondition", ":effect", ":derived", ":functions", ":objects", ":init", ":goal",
    ":metric", ":domain", "and", "AND", "or", "not", "imply", "exists", "forall", "when",
    "either", "increase", "at", "open", "cup-1", "?x", "?y", "-", "=", "1", "2.5", "+", "*",
    "/", "minimize", "Maximize", "total-cost", ";note\n", "\n", "<", "?", "1.", ":", "&",
    "domainx", ":typesx", "andy",
]  # fmt: skip

SOUP = st.lists(st.sampled_from(WORDS), max_size=40).map(" ".join)
PREFIXES = ["", "(define ", "(define (domain d) ", "(define (problem p) (:domain d) "]


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(PREFIXES), SOUP, st.booleans())
def test_token_soups_fail_or_parse_as_lark_does(prefix: str, soup: str, glued: bool) -> None:
    text = prefix + (soup.replace(" ", "") if glued else soup)
    assert_same(text)


@settings(max_examples=200, deadline=None)
@given(SOUP)
def test_formulas_parse_as_lark_parses_them(soup: str) -> None:
    assert_same(soup, "formula")


def test_a_grammar_terminal_the_lexer_does_not_know_is_refused_when_the_tables_are_built() -> None:
    changed = GRAMMAR.replace("NUMBER: /[0-9]+(\\.[0-9]+)?/", "NUMBER: /[0-9]+/")
    assert changed != GRAMMAR
    with pytest.raises(ValueError, match="terminal NUMBER"):
        build_tables(changed, START)


def test_a_one_character_terminal_the_lexer_does_not_know_is_refused_too() -> None:
    op = '!f_op: "+" | MINUS | "*" | "/"'
    changed = GRAMMAR.replace(op, op + ' | "<"')
    assert changed != GRAMMAR
    with pytest.raises(ValueError, match="'<' is not a character"):
        build_tables(changed, START)


def test_a_keyword_is_a_name_where_the_state_takes_no_keyword() -> None:
    tree = our_parser().parse("(and (at and or) (not (open either)))", "formula")
    assert [part.args for part in tree.parts[:1]] == [("and", "or")]


def test_errors_are_unexpected_input() -> None:
    with pytest.raises(UnexpectedInputError):
        our_parser().parse("(define (domain d) <)", "start")
