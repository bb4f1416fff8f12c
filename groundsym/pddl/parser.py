"""Parse PDDL text into the AST of :mod:`groundsym.pddl.ast`.

``grammar.lark`` is compiled by lark into LALR(1) tables once; the tables are cached on
disk (:func:`parser_cache_file`: ``$XDG_CACHE_HOME/groundsym``, else
``~/.cache/groundsym``) and run by :mod:`groundsym.pddl.lalr`, which parses as lark's
LALR parser with its contextual lexer does (a keyword is a keyword only where the grammar
expects one), so a new process reads a file without importing lark. A builder called at
each reduction makes the frozen tree while parsing (no intermediate parse tree, no
backtracking). The cache file's name holds a checksum of the grammar, Python's version
and the tables' layout, and the file holds the grammar it was built from, so a change of
any of them builds new tables; a folder that cannot be written means building every
time, nothing worse. Syntax errors become :class:`groundsym.errors.ParseError` with
``file:line:col``, the offending line and a caret; :func:`parse_domain` and
:func:`parse_problem` then run the semantic checks of :mod:`groundsym.pddl.checks`.
"""

from __future__ import annotations

import difflib
import functools
import os
from collections.abc import Sequence
from pathlib import Path

from groundsym.errors import InputError, ParseError
from groundsym.files import decode_text, source_line
from groundsym.nesting import MAX_PDDL_DEPTH, line_and_column, pddl_too_deep
from groundsym.records import replace

from .ast import (
    Action,
    And,
    Atom,
    Derived,
    Domain,
    Exists,
    Forall,
    Formula,
    Function,
    FunctionTerm,
    Imply,
    Increase,
    InitElement,
    Metric,
    Not,
    Number,
    NumericInit,
    Operation,
    Or,
    Position,
    Predicate,
    Problem,
    TypedName,
    When,
)
from .checks import check_domain, check_problem
from .fragment import check_requirements, construct_before, refusal
from .lalr import (
    Parser,
    Token,
    UnexpectedCharactersError,
    UnexpectedInputError,
    UnexpectedTokenError,
    load_tables,
    tables_file,
)

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

_GRAMMAR = Path(__file__).with_name("grammar.lark")

# How each terminal is named in messages, in the order they are listed.
_TERMINALS: dict[str, str] = {
    "RP": "')'",
    "LP": "'('",
    "NAME": "a name",
    "VARIABLE": "a ?variable",
    "NUMBER": "a number",
    "MINUS": "'-'",
    "EQUALS": "'='",
    "REQUIREMENT": "a requirement such as :strips",
    "_DEFINE": "'define'",
    "_DOMAIN": "'domain'",
    "_PROBLEM": "'problem'",
    "_REQUIREMENTS": "':requirements'",
    "_TYPES": "':types'",
    "_CONSTANTS": "':constants'",
    "_PREDICATES": "':predicates'",
    "_FUNCTIONS": "':functions'",
    "_ACTION": "':action'",
    "_DERIVED": "':derived'",
    "PARAMETERS": "':parameters'",
    "PRECONDITION": "':precondition'",
    "EFFECT": "':effect'",
    "_PDOMAIN": "':domain'",
    "_OBJECTS": "':objects'",
    "_INIT": "':init'",
    "_GOAL": "':goal'",
    "_METRIC": "':metric'",
    "OPTIMIZE": "'minimize' or 'maximize'",
    "_EITHER": "'either'",
    "_AND": "'and'",
    "_OR": "'or'",
    "_NOT": "'not'",
    "_IMPLY": "'imply'",
    "_EXISTS": "'exists'",
    "_FORALL": "'forall'",
    "_WHEN": "'when'",
    "_INCREASE": "'increase'",
    "PLUS": "'+'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "$END": "the end of the file",
}


class _LocatedError(Exception):
    """A syntax problem found by the transformer, located but not yet tied to a file."""

    def __init__(self, message: str, line: int, column: int) -> None:
        super().__init__(message)
        self.message = message
        self.line = line
        self.column = column


def _p(tok: Token) -> Position:
    return Position(tok.line or 0, tok.column or 0)


def _typed(items: Sequence[Any]) -> tuple[TypedName, ...]:
    """Pair the names of a flat typed list with the ``- type`` that follows them."""
    out: list[TypedName] = []
    pending: list[Token] = []
    i = 0
    n = len(items)
    while i < n:
        item = items[i]
        if isinstance(item, Token) and item.type == "MINUS":
            types = items[i + 1]
            if not pending:
                raise _LocatedError("expected a name before '-'", item.line or 0, item.column or 0)
            for tok in pending:
                out.append(TypedName(tok.value.lower(), types, pos=_p(tok)))
            pending = []
            i += 2
            continue
        pending.append(item)
        i += 1
    for tok in pending:
        out.append(TypedName(tok.value.lower(), (), pos=_p(tok)))
    return tuple(out)


def _terms(tokens: Sequence[Token]) -> tuple[tuple[str, ...], tuple[Position, ...]]:
    return tuple(t.value.lower() for t in tokens), tuple(_p(t) for t in tokens)


class _Build:
    """Builds AST nodes bottom-up while the LALR parser reduces."""

    # ---- shared -----------------------------------------------------------------------
    def start(self, c: list[Any]) -> Domain | Problem:
        return c[2]

    def formula(self, c: list[Any]) -> Formula:
        return c[0]

    def requirements(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("requirements", tuple(t.value.lower() for t in c[1:-1]), _p(c[0]))

    def typed_list(self, c: list[Any]) -> tuple[TypedName, ...]:
        return _typed(c)

    def type(self, c: list[Any]) -> tuple[str, ...]:
        return (c[0].value.lower(),)

    def either(self, c: list[Any]) -> tuple[str, ...]:
        return tuple(t.value.lower() for t in c[1:-1])

    def skeleton(self, c: list[Any]) -> Predicate:
        return Predicate(c[1].value.lower(), c[2], pos=_p(c[1]))

    # ---- domains ----------------------------------------------------------------------
    def domain(self, c: list[Any]) -> Domain:
        name = c[0]
        sections: dict[str, list[Any]] = {
            "requirements": [],
            "types": [],
            "constants": [],
            "predicates": [],
            "functions": [],
            "actions": [],
            "derived": [],
        }
        order: list[tuple[str, Position]] = []
        for item in c[2:]:
            if isinstance(item, Action):
                sections["actions"].append(item)
                order.append((":action", item.pos))
            elif isinstance(item, Derived):
                sections["derived"].append(item)
                order.append((":derived", item.pos))
            else:
                sections[item[0]].extend(item[1])
                order.append((":" + item[0], item[2]))
        return Domain(
            name.value.lower(),
            requirements=tuple(sections["requirements"]),
            types=tuple(sections["types"]),
            constants=tuple(sections["constants"]),
            predicates=tuple(sections["predicates"]),
            functions=tuple(sections["functions"]),
            actions=tuple(sections["actions"]),
            derived=tuple(sections["derived"]),
            pos=_p(name),
            sections=tuple(order),
        )

    def types(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("types", c[1], _p(c[0]))

    def constants(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("constants", c[1], _p(c[0]))

    def predicates(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("predicates", c[1:-1], _p(c[0]))

    def functions(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("functions", c[1:-1], _p(c[0]))

    def function_decl(self, c: list[Any]) -> Function:
        head: Predicate = c[0]
        kind = c[2].value.lower() if len(c) > 1 else None
        return Function(head.name, head.parameters, kind, pos=head.pos)

    def action(self, c: list[Any]) -> Action:
        name = c[1]
        parts: dict[str, Any] = {}
        for key, value, tok in c[2:-1]:
            if key in parts:
                raise _LocatedError(
                    f"action {name.value.lower()!r} has a second {tok.value.lower()}: "
                    "give each part once",
                    tok.line,
                    tok.column,
                )
            parts[key] = value
        return Action(
            name.value.lower(),
            parts.get("parameters", ()),
            parts.get("precondition"),
            parts.get("effect"),
            pos=_p(name),
        )

    def action_part(self, c: list[Any]) -> tuple[str, Any, Token]:
        key = c[0]
        if key.type == "PARAMETERS":
            return ("parameters", c[2], key)
        if key.type == "PRECONDITION":
            return ("precondition", c[1], key)
        return ("effect", c[1], key)

    def empty_precondition(self, c: list[Any]) -> tuple[str, Any, Token]:
        return ("precondition", And((), pos=_p(c[1])), c[0])

    def empty_effect(self, c: list[Any]) -> tuple[str, Any, Token]:
        return ("effect", And((), pos=_p(c[1])), c[0])

    def derived(self, c: list[Any]) -> Derived:
        return Derived(c[1], c[2], pos=_p(c[0]))

    # ---- formulas ---------------------------------------------------------------------
    def atom(self, c: list[Any]) -> Atom:
        name = c[1]
        args, positions = _terms(c[2:-1])
        return Atom(name.value.lower(), args, pos=_p(name), arg_positions=positions)

    def equality(self, c: list[Any]) -> Atom:
        args, positions = _terms(c[2:4])
        return Atom("=", args, pos=_p(c[1]), arg_positions=positions)

    def and_(self, c: list[Any]) -> And:
        return And(tuple(c[1:-1]), pos=_p(c[0]))

    def or_(self, c: list[Any]) -> Or:
        return Or(tuple(c[1:-1]), pos=_p(c[0]))

    def not_(self, c: list[Any]) -> Not:
        return Not(c[1], pos=_p(c[0]))

    def imply(self, c: list[Any]) -> Imply:
        return Imply(c[1], c[2], pos=_p(c[0]))

    def exists(self, c: list[Any]) -> Exists:
        return Exists(c[2], c[4], pos=_p(c[0]))

    def forall(self, c: list[Any]) -> Forall:
        return Forall(c[2], c[4], pos=_p(c[0]))

    def when(self, c: list[Any]) -> When:
        return When(c[1], c[2], pos=_p(c[0]))

    def increase(self, c: list[Any]) -> Increase:
        return Increase(c[1], c[2], pos=_p(c[0]))

    def f_head(self, c: list[Any]) -> FunctionTerm:
        if len(c) == 1:
            return FunctionTerm(c[0].value.lower(), (), pos=_p(c[0]))
        args, _ = _terms(c[2:-1])
        return FunctionTerm(c[1].value.lower(), args, pos=_p(c[1]))

    def number(self, c: list[Any]) -> Number:
        return Number(c[0].value, pos=_p(c[0]))

    def f_op(self, c: list[Any]) -> Token:
        return c[0]

    def f_operation(self, c: list[Any]) -> Operation:
        return Operation(c[1].value, tuple(c[2:-1]), pos=_p(c[1]))

    # ---- problems ---------------------------------------------------------------------
    def problem(self, c: list[Any]) -> Problem:
        name = c[0]
        domain_name: str | None = None
        domain_pos = Position(0, 0)
        requirements: list[str] = []
        objects: list[TypedName] = []
        init: list[InitElement] = []
        goal: Formula | None = None
        metric: Metric | None = None
        order: list[tuple[str, Position]] = []
        for item in c[2:]:
            key = item[0]
            order.append((":" + key, item[2]))
            if key == "domain":
                domain_name, domain_pos = item[1], item[3]
            elif key == "requirements":
                requirements.extend(item[1])
            elif key == "objects":
                objects.extend(item[1])
            elif key == "init":
                init.extend(item[1])
            elif key == "goal":
                if goal is not None:
                    raise _LocatedError(
                        "a problem has one :goal; found a second: join them in one "
                        "(:goal (and ...))",
                        item[2].line,
                        item[2].column,
                    )
                goal = item[1]
            else:
                metric = item[1]
        if domain_name is None:
            raise _LocatedError(
                f"problem {name.value.lower()!r} does not name its domain: expected "
                "(:domain NAME) after (problem NAME)",
                name.line,
                name.column,
            )
        return Problem(
            name.value.lower(),
            domain_name,
            requirements=tuple(requirements),
            objects=tuple(objects),
            init=tuple(init),
            goal=goal,
            metric=metric,
            pos=_p(name),
            domain_pos=domain_pos,
            sections=tuple(order),
        )

    def problem_domain(self, c: list[Any]) -> tuple[str, str, Position, Position]:
        return ("domain", c[1].value.lower(), _p(c[0]), _p(c[1]))

    def objects(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("objects", c[1], _p(c[0]))

    def init(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("init", c[1:-1], _p(c[0]))

    def numeric_init(self, c: list[Any]) -> NumericInit:
        return NumericInit(c[2], Number(c[3].value, pos=_p(c[3])), pos=_p(c[0]))

    def goal(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("goal", c[1], _p(c[0]))

    def empty_goal(self, c: list[Any]) -> tuple[str, Any, Position]:
        return ("goal", And((), pos=_p(c[1])), _p(c[0]))

    def metric(self, c: list[Any]) -> tuple[str, Metric, Position]:
        return ("metric", Metric(c[1].value.lower(), c[2], pos=_p(c[0])), _p(c[0]))


#: The grammar's start rules: a whole file, or a formula on its own.
START = ("start", "formula")


def cache_folder() -> Path | None:
    """Return the folder of groundsym's cached files, made if missing; None when not writable.

    It is ``$XDG_CACHE_HOME/groundsym`` (an absolute ``XDG_CACHE_HOME`` only, as the XDG
    base directory specification says), else ``~/.cache/groundsym``.
    """
    base = os.environ.get("XDG_CACHE_HOME", "")
    try:
        root = Path(base) if os.path.isabs(base) else Path.home() / ".cache"
        folder = root / "groundsym"
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):  # RuntimeError: no home folder to be found
        return None
    return folder if os.access(folder, os.W_OK | os.X_OK) else None


def parser_cache_file(grammar: str, folder: Path | None = None) -> Path | None:
    """Return the cache file of grammar's parse tables (None: no writable folder).

    Its name holds a checksum of the grammar, Python's version and the tables' layout
    (:data:`groundsym.pddl.lalr.FORMAT`), and the file holds the grammar it was built
    from, so a stale parser is never used. folder defaults to :func:`cache_folder`.
    """
    folder = cache_folder() if folder is None else folder
    return None if folder is None else tables_file(grammar, folder)


def make_parser(grammar: str, cache: Path | None) -> Parser:
    """Return the LALR parser of grammar, its tables loaded from the cache file when it holds them.

    The tables are built by lark and written (atomically) when the file is missing,
    damaged or stale; with cache None, or a file that cannot be written, they are built
    and nothing is written.
    """
    return Parser(load_tables(grammar, START, cache), _Build())


@functools.cache
def _parser() -> Parser:
    """Return the one LALR parser, loaded from the cache or built on first use."""
    grammar = _GRAMMAR.read_text(encoding="utf-8")
    return make_parser(grammar, parser_cache_file(grammar))


def _describe(expected: set[str] | frozenset[str]) -> str:
    names = [_TERMINALS.get(t, repr(t)) for t in _TERMINALS if t in expected]
    names += sorted(repr(t) for t in expected if t not in _TERMINALS)
    if len(names) == 1:
        return names[0]
    return ", ".join(names[:-1]) + " or " + names[-1]


def _keyword_spellings(expected: set[str] | frozenset[str]) -> list[str]:
    return [
        _TERMINALS[t].strip("'")
        for t in expected
        if t in _TERMINALS and _TERMINALS[t].startswith("'") and len(_TERMINALS[t]) > 3
    ]


def _syntax_error(exc: UnexpectedInputError, text: str, path: str | None) -> ParseError:
    line = getattr(exc, "line", None)
    column = getattr(exc, "column", None)
    if isinstance(exc, UnexpectedTokenError):
        tok = exc.token
        # accepts: what the parser takes here after any reductions (expected omits some)
        expected = set(exc.accepts or exc.expected)
        if tok.type == "$END":
            lines = text.splitlines() or [""]
            line, column = len(lines), len(lines[-1]) + 1
            message = f"unexpected end of file: expected {_describe(expected)}"
            if "RP" in expected:
                message += " (a parenthesis is not closed)"
            return ParseError(message, path, line, column, source_line(text, line))
        line, column = tok.line, tok.column
        found = f"{tok.value!r}"
        message = f"expected {_describe(expected)}, got {found}"
        keywords = _keyword_spellings(expected)
        close = difflib.get_close_matches(tok.value.lower(), keywords, n=1, cutoff=0.75)
        if close:
            message += f". Did you mean {close[0]!r}?"
        elif tok.type == "RP" and "RP" not in expected:
            message += " (one ')' too many, or something missing before it)"
        elif tok.value.startswith(":"):
            message += " (check the parentheses before it: one is missing or one too many)"
    elif isinstance(exc, UnexpectedCharactersError):
        at = exc.pos_in_stream or 0
        char = text[at] if at < len(text) else ""
        allowed = set(exc.allowed or ())
        message = f"unexpected character {char!r}"
        if allowed:
            message += f": expected {_describe(allowed)}"
    else:  # pragma: no cover - the parser raises only the two above
        message = str(exc)
    return ParseError(
        message, path, line, column, None if line is None else source_line(text, line)
    )


def _parse(text: str, path: str | Path | None) -> Domain | Problem:
    where = None if path is None else str(path)
    if text.startswith("\ufeff"):
        text = text[1:]
    stripped = text.strip()
    if not stripped or all(
        not ln.strip() or ln.lstrip().startswith(";") for ln in stripped.splitlines()
    ):
        raise ParseError(
            "empty file: expected a PDDL domain or problem, '(define (domain NAME) ...)' "
            "or '(define (problem NAME) ...)'",
            where,
            1,
            1,
            source_line(text, 1),
        )
    nul = text.find("\x00")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        column = nul - (text.rfind("\n", 0, nul) + 1) + 1
        raise ParseError(
            "binary data (a NUL byte) in a PDDL file: expected text; is this the right file?",
            where,
            line,
            column,
        )
    check_requirements(text, where)
    tree: Domain | Problem = _run_parser(text, "start", where)
    return tree


def _run_parser(text: str, start: str, where: str | None) -> Any:
    """Return the tree of text from grammar rule start; raise ParseError on any failure."""
    deep = pddl_too_deep(text)
    if deep is not None:
        line, column = line_and_column(text, deep)
        raise ParseError(
            f"parentheses nested deeper than {MAX_PDDL_DEPTH} levels: expected a flatter "
            "formula (one (and ...) or (or ...) holds any number of parts)",
            where,
            line,
            column,
            source_line(text, line),
        )
    try:
        return _parser().parse(text, start=start)
    except UnexpectedInputError as exc:
        error = _syntax_error(exc, text, where)
        found = construct_before(text, error.line or 0, error.column or 0)
        if found is not None:
            requirement, construct, line, column = found
            raise refusal(requirement, line, column, text, where, construct=construct) from None
        raise error from None
    except _LocatedError as exc:
        raise ParseError(
            exc.message, where, exc.line, exc.column, source_line(text, exc.line)
        ) from None
    except InputError as exc:
        # a node refused a value (an illegal name the lexer let through)
        raise ParseError(str(exc), where) from None


def parse_formula(text: str, path: str | Path | None = None) -> Formula:
    """Return the goal or precondition formula written in text, e.g. ``(at cup-1 table)``."""
    where = None if path is None else str(path)
    if not text.strip():
        raise ParseError("empty formula: expected one like '(at cup-1 table)'", where, 1, 1, "")
    formula: Formula = _run_parser(text, "formula", where)
    return formula


def parse_domain(text: str, path: str | Path | None = None, *, check: bool = True) -> Domain:
    """Return the domain written in text (path only names the file in messages).

    With ``check`` (the default) the semantic checks run too: undeclared or duplicate
    names, arities, unbound variables; tolerated oddities become ``Domain.warnings``.
    """
    tree = _parse(text, path)
    where = None if path is None else str(path)
    if isinstance(tree, Problem):
        raise ParseError(
            f"expected a domain, found problem {tree.name!r}: give the domain file here "
            "and the problem file after it",
            where,
            tree.pos.line,
            tree.pos.column,
            source_line(text, tree.pos.line),
        )
    tree = replace(tree, path=where, source=text)
    return check_domain(tree) if check else tree


def parse_problem(
    text: str,
    path: str | Path | None = None,
    *,
    domain: Domain | None = None,
    check: bool = True,
) -> Problem:
    """Return the problem written in text, checked against domain when one is given."""
    tree = _parse(text, path)
    where = None if path is None else str(path)
    if isinstance(tree, Domain):
        raise ParseError(
            f"expected a problem, found domain {tree.name!r}: give the problem file here",
            where,
            tree.pos.line,
            tree.pos.column,
            source_line(text, tree.pos.line),
        )
    tree = replace(tree, path=where, source=text)
    return check_problem(tree, domain) if check else tree


def read_text(path: str | Path) -> str:
    """Return the text of a PDDL file, or raise ParseError for a missing or non-text file."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{p}: no such file: expected a PDDL file") from None
    except IsADirectoryError:
        raise InputError(f"{p}: is a directory: expected a PDDL file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror}") from None
    return decode_text(data, str(p), ParseError, "a PDDL domain or problem")


def load_domain(path: str | Path) -> Domain:
    """Return the domain in the file at path, checked."""
    return parse_domain(read_text(path), path)


def load_problem(path: str | Path, domain: Domain | None = None) -> Problem:
    """Return the problem in the file at path, checked against domain when given."""
    return parse_problem(read_text(path), path, domain=domain)


__all__ = [
    "load_domain",
    "load_problem",
    "parse_domain",
    "parse_formula",
    "parse_problem",
    "read_text",
]
