"""The PDDL grammar's LALR(1) tables, built by lark once and kept on disk, and their parser.

lark compiles ``grammar.lark`` into a parse table (state x symbol -> shift or reduce)
and a set of rules that say how each reduction shapes its children (tokens filtered out,
helper rules of ``*`` and ``+`` spliced in, ``?rule`` passing a single child through,
``-> alias`` naming the callback). :func:`build_tables` asks lark for these once and
:func:`load_tables` keeps them in a cache file as plain data, so a new process reads them
in well under a millisecond and never imports lark. :class:`Parser` runs them exactly as
lark's LALR parser with its contextual lexer does: a keyword is a keyword only where the
parse state takes one (a predicate may be called ``at`` or ``open``), a word the state
cannot take is reported as the token lark's root lexer would make of it, and the
expected terminals of an error are the ones lark reports (``accepts``: those the parser
can shift after its reductions).

The lexer knows PDDL's token classes (``grammar.lark``'s terminals):
:func:`build_tables` refuses a grammar whose terminals it does not know, so a change to
the grammar's terminals cannot pass unnoticed.
"""

from __future__ import annotations

import marshal
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any


__all__ = [
    "FORMAT",
    "Parser",
    "Tables",
    "Token",
    "UnexpectedCharactersError",
    "UnexpectedInputError",
    "UnexpectedTokenError",
    "build_tables",
    "load_tables",
    "tables_file",
]

#: The layout of the cached tables; a cache file of another layout is built anew.
FORMAT = 1

#: The token classes of the lexer, each the pattern of a grammar terminal: the ignored
#: whitespace and comments, ``?variables``, ``:keywords`` and requirements, words (names
#: and keywords), numbers, and the one-character terminals.
_REGEX_TERMINALS = {
    "VARIABLE": r"\?[a-z_][a-z0-9_\-]*",
    "REQUIREMENT": r":[a-z][a-z0-9_\-]*",
    "NAME": r"[a-z_][a-z0-9_\-]*",
    "NUMBER": r"[0-9]+(\.[0-9]+)?",
    "COMMENT": ";[^\n]*",  # lark writes the newline itself into the pattern
    "OPTIMIZE": r"minimize|maximize",
}
_IGNORED = "[ \t\f\r\n]+"  # as lark writes it, the characters themselves
#: The one-character terminals the lexer takes (their names come from the grammar).
_CHARS = "()-=+*/"
_RAW = re.compile(
    f"(?P<skip>(?:{_IGNORED}|{_REGEX_TERMINALS['COMMENT']})+)"
    f"|(?P<variable>{_REGEX_TERMINALS['VARIABLE']})"
    f"|(?P<colon>{_REGEX_TERMINALS['REQUIREMENT']})"
    f"|(?P<word>{_REGEX_TERMINALS['NAME']})"
    f"|(?P<number>{_REGEX_TERMINALS['NUMBER']})"
    f"|(?P<char>[{re.escape(_CHARS)}])",
    re.IGNORECASE,
)
_OPTIMIZE = re.compile(_REGEX_TERMINALS["OPTIMIZE"], re.IGNORECASE)

# A rule's kind: a callback of the builder, a ?rule that passes one child through, or a
# helper rule of * and + whose children are spliced into the rule that uses it.
_CALL, _EXPAND1, _HELPER = 0, 1, 2


class Token:
    """One token: its terminal's name, the text as written, and where it starts (1-based)."""

    __slots__ = ("column", "line", "start_pos", "type", "value")

    def __init__(self, type: str, value: str, start_pos: int, line: int, column: int) -> None:
        self.type = type
        self.value = value
        self.start_pos = start_pos
        self.line = line
        self.column = column

    def __repr__(self) -> str:
        return f"Token({self.type!r}, {self.value!r})"


class UnexpectedInputError(Exception):
    """The text does not follow the grammar (one of the two kinds below)."""

    line: int
    column: int
    pos_in_stream: int


class UnexpectedCharactersError(UnexpectedInputError):
    """No terminal starts at a character; ``allowed`` are the terminals the state takes."""

    def __init__(self, pos: int, line: int, column: int, allowed: set[str]) -> None:
        super().__init__(f"unexpected character at line {line}, column {column}")
        self.pos_in_stream = pos
        self.line = line
        self.column = column
        self.allowed = allowed


class UnexpectedTokenError(UnexpectedInputError):
    """A token the parser cannot take: ``expected`` as lark reports it, ``accepts`` shiftable."""

    def __init__(self, token: Token, expected: set[str], accepts: set[str]) -> None:
        super().__init__(f"unexpected token {token.value!r} at line {token.line}")
        self.token = token
        self.pos_in_stream = token.start_pos
        self.line = token.line
        self.column = token.column
        self.expected = expected
        self.accepts = accepts


class Tables:
    """The parse table, rules and terminals of one grammar, as plain data.

    ``states[s][symbol]`` is a state to shift to (>= 0) or ``-1 - r`` to reduce by rule
    r; ``rules[r]`` is (origin, size, kind, callback name, kept children) where each kept
    child is (index, spliced); ``keywords`` maps a keyword's lower-case text to its
    terminal and ``chars`` a one-character terminal's text to its name.
    """

    #: The fields kept in the cache file, in its order (after the layout number).
    FIELDS = ("grammar", "states", "rules", "start_states", "end_states", "keywords", "chars")

    grammar: str
    states: list[dict[str, int]]
    rules: list[tuple[str, int, int, str, list[tuple[int, int]]]]
    start_states: dict[str, int]
    end_states: dict[str, int]
    keywords: dict[str, str]
    chars: dict[str, str]

    def __init__(self, data: tuple[Any, ...]) -> None:
        if not isinstance(data, tuple) or len(data) != 1 + len(self.FIELDS):
            raise ValueError("expected the tables' fields, found something else")
        if data[0] != FORMAT:
            raise ValueError(f"tables of layout {data[0]}, expected {FORMAT}")
        for name, value in zip(self.FIELDS, data[1:], strict=True):
            setattr(self, name, value)
        self.word_keywords = {n for k, n in self.keywords.items() if not k.startswith(":")}
        self.colon_keywords = {n for k, n in self.keywords.items() if k.startswith(":")}

    def data(self) -> tuple[Any, ...]:
        """Return the tables as the plain tuple that is written to the cache file."""
        return (FORMAT, *(getattr(self, name) for name in self.FIELDS))


def build_tables(grammar: str, start: Sequence[str]) -> Tables:
    """Return the tables lark compiles from grammar (LALR, contextual lexer), for the starts."""
    import lark
    from lark.parsers.lalr_analysis import Shift

    inst = lark.Lark(
        grammar, parser="lalr", lexer="contextual", start=list(start), maybe_placeholders=False
    )
    keywords: dict[str, str] = {}
    chars: dict[str, str] = {}
    for term in inst.terminals:
        pattern = term.pattern
        if type(pattern).__name__ == "PatternStr":
            if len(pattern.value) == 1 and not pattern.value.isalnum():
                if pattern.value not in _CHARS:
                    raise ValueError(
                        f"the grammar's terminal {term.name} {pattern.value!r} is not a "
                        "character the PDDL lexer of groundsym.pddl.lalr knows; teach it"
                    )
                chars[str(pattern.value)] = str(term.name)
            else:
                keywords[str(pattern.value).lower()] = str(term.name)
        elif term.name in inst.ignore_tokens and pattern.value == _IGNORED:
            continue
        elif _REGEX_TERMINALS.get(term.name) != pattern.value:
            raise ValueError(
                f"the grammar's terminal {term.name} /{pattern.value}/ is not one the PDDL "
                "lexer of groundsym.pddl.lalr knows; teach it the terminal"
            )
    rule_index = {rule: i for i, rule in enumerate(inst.rules)}
    rules = []
    for rule in inst.rules:
        keep_all = rule.options.keep_all_tokens
        kept = [
            (i, int(not sym.is_term and sym.name.startswith("_")))
            for i, sym in enumerate(rule.expansion)
            if keep_all or not (sym.is_term and getattr(sym, "filter_out", False))
        ]
        name = rule.alias or rule.options.template_source or rule.origin.name
        if rule.origin.name.startswith("_"):
            kind = _HELPER
        elif rule.options.expand1 and not rule.alias:
            kind = _EXPAND1
        else:
            kind = _CALL
        rules.append((str(rule.origin.name), len(rule.expansion), kind, str(name), kept))
    table = inst.parser.parser.parser.parse_table
    states = []
    for s in range(len(table.states)):
        row = {}
        for symbol, (action, arg) in table.states[s].items():
            row[str(symbol)] = int(arg) if action is Shift else -1 - rule_index[arg]
        states.append(row)
    return Tables(
        (
            FORMAT,
            grammar,
            states,
            rules,
            {str(k): int(v) for k, v in table.start_states.items()},
            {str(k): int(v) for k, v in table.end_states.items()},
            keywords,
            chars,
        )
    )


def tables_file(grammar: str, folder: Path) -> Path:
    """Return the cache file of grammar's tables in folder: keyed by the grammar and Python."""
    import zlib

    key = f"{zlib.crc32(grammar.encode('utf-8')):08x}"
    python = f"{sys.version_info[0]}{sys.version_info[1]}"
    return folder / f"pddl-tables-{key}-py{python}-v{FORMAT}.marshal"


def load_tables(grammar: str, start: Sequence[str], cache: Path | None) -> Tables:
    """Return grammar's tables from the cache file, or built and written there.

    A missing, damaged or stale file (one written for another grammar) is built anew and
    replaced atomically; with cache None, or where the file cannot be written, the tables
    are built and nothing is written.
    """
    if cache is not None:
        try:
            tables = Tables(marshal.loads(cache.read_bytes()))
            if tables.grammar == grammar and all(s in tables.start_states for s in start):
                return tables
        except (OSError, EOFError, ValueError, TypeError):
            pass  # missing or damaged: built anew below
    tables = build_tables(grammar, start)
    if cache is not None:
        temporary = cache.with_name(f".{cache.name}.{os.getpid()}.tmp")
        try:
            temporary.write_bytes(marshal.dumps(tables.data()))
            os.replace(temporary, cache)
        except OSError:
            temporary.unlink(missing_ok=True)
    return tables


class Parser:
    """Runs the tables over a text with a builder's callbacks (one method per rule name)."""

    def __init__(self, tables: Tables, builder: object) -> None:
        self.tables = tables
        self._reduce: list[tuple[str, int, int, Callable[[list[Any]], Any] | None, Any]] = []
        for origin, size, kind, name, kept in tables.rules:
            callback = getattr(builder, name, None) if kind != _HELPER else None
            # a ?rule of one child that is no helper always passes it through
            passes = kind == _EXPAND1 and len(kept) == 1 and not kept[0][1]
            if callback is None and kind != _HELPER and not passes:
                raise ValueError(f"the builder has no method {name!r} for the rule {origin}")
            plain = len(kept) == size and not any(spliced for _, spliced in kept)
            self._reduce.append((origin, size, kind, callback, None if plain else kept))

    def parse(self, text: str, start: str) -> Any:
        """Return what the builder makes of text from rule start; raise UnexpectedInputError."""
        states = self.tables.states
        end_state = self.tables.end_states[start]
        stack = [self.tables.start_states[start]]
        values: list[Any] = []
        lexer = _Lexer(text, self.tables)
        while True:
            row = states[stack[-1]]
            try:
                token = lexer.next(row)
            except _NotTakenError as refused:
                raise self._unexpected(refused.token, stack, end_state, refused.allowed) from None
            if token is None:
                break
            while True:
                action = row.get(token.type)
                if action is None:
                    raise self._unexpected(token, stack, end_state)
                if action >= 0:
                    stack.append(action)
                    values.append(token)
                    break
                self._apply(-1 - action, stack, values)
                row = states[stack[-1]]
        last = lexer.last  # the end borrows the last token's place, as in lark
        end = Token("$END", "", *((last.start_pos, last.line, last.column) if last else (0, 1, 1)))
        while True:
            action = states[stack[-1]].get("$END")
            if action is None or action >= 0:
                raise self._unexpected(end, stack, end_state)
            self._apply(-1 - action, stack, values)
            if stack[-1] == end_state:
                return values[-1]

    def _apply(self, rule: int, stack: list[int], values: list[Any]) -> None:
        origin, size, kind, callback, kept = self._reduce[rule]
        if size:
            children = values[-size:]
            del stack[-size:]
            del values[-size:]
        else:
            children = []
        if kept is not None:
            filtered: list[Any] = []
            for i, spliced in kept:
                if spliced:
                    filtered.extend(children[i])
                else:
                    filtered.append(children[i])
            children = filtered
        if kind == _HELPER:
            value: Any = children
        elif kind == _EXPAND1 and len(children) == 1:
            value = children[0]
        else:
            assert callback is not None
            value = callback(children)
        stack.append(self.tables.states[stack[-1]][origin])
        values.append(value)

    def _takes(self, symbol: str, stack: list[int], end_state: int) -> bool:
        """Return whether the parser, after its reductions, takes a token of symbol.

        A terminal is taken when it is shifted; the end when it brings the parser to
        the end state (lark's ``accepts``).
        """
        states = self.tables.states
        stack = list(stack)
        while True:
            action = states[stack[-1]].get(symbol)
            if action is None:
                return False
            if action >= 0:
                return True
            origin, size = self._reduce[-1 - action][:2]
            if size:
                del stack[-size:]
            stack.append(states[stack[-1]][origin])
            if symbol == "$END" and stack[-1] == end_state:
                return True

    def _unexpected(
        self, token: Token, stack: list[int], end_state: int, expected: set[str] | None = None
    ) -> UnexpectedTokenError:
        terminals = {s for s in self.tables.states[stack[-1]] if s.isupper()}
        accepts = {t for t in terminals if self._takes(t, stack, end_state)}
        return UnexpectedTokenError(token, terminals if expected is None else expected, accepts)


class _NotTakenError(Exception):
    """The lexer found a token the state does not take (lark's root-lexer fallback)."""

    def __init__(self, token: Token, allowed: set[str]) -> None:
        super().__init__(token.value)
        self.token = token
        self.allowed = allowed


class _Lexer:
    """PDDL's tokens, each typed by what the parse state takes (the contextual lexer)."""

    __slots__ = ("chars", "keywords", "last", "line", "line_start", "pos", "tables", "text")

    def __init__(self, text: str, tables: Tables) -> None:
        self.text = text
        self.pos = 0
        self.line = 1
        self.line_start = 0
        self.tables = tables
        self.keywords = tables.keywords
        self.chars = tables.chars
        self.last: Token | None = None

    def next(self, row: dict[str, int]) -> Token | None:
        """Return the next token for a state whose actions are row (None at the end)."""
        text = self.text
        while True:
            if self.pos >= len(text):
                return None
            m = _RAW.match(text, self.pos)
            if m is None:
                raise UnexpectedCharactersError(
                    self.pos, self.line, self.pos - self.line_start + 1, _allowed(row, self.tables)
                )
            kind = m.lastgroup
            start = self.pos
            self.pos = m.end()
            if kind == "skip":
                newlines = text.count("\n", start, self.pos)
                if newlines:
                    self.line += newlines
                    self.line_start = text.rfind("\n", start, self.pos) + 1
                continue
            break
        value = m.group()
        column = start - self.line_start + 1
        if kind == "word" or kind == "colon":
            keyword = self.keywords.get(value.lower())
            regex = "NAME" if kind == "word" else "REQUIREMENT"
            if keyword is not None and keyword in row:
                name = keyword
            elif kind == "word" and "OPTIMIZE" in row and _OPTIMIZE.fullmatch(value):
                name = "OPTIMIZE"
            elif regex in row:
                name = regex
            else:
                prefix = self._prefix(value, row)
                if prefix is None:  # what lark's root lexer makes of the word
                    token = Token(keyword or regex, value, start, self.line, column)
                    raise _NotTakenError(token, _allowed(row, self.tables))
                # lark's state lexer takes a keyword the word starts with ("domainx")
                name, value = prefix
                self.pos = start + len(value)
        elif kind == "variable":
            name = "VARIABLE"
        elif kind == "number":
            name = "NUMBER"
        else:
            name = self.chars[value]
        token = Token(name, value, start, self.line, column)
        if name not in row:
            raise _NotTakenError(token, _allowed(row, self.tables))
        self.last = token
        return token

    def _prefix(self, word: str, row: dict[str, int]) -> tuple[str, str] | None:
        """Return (terminal, text) of the longest keyword the state takes that starts word."""
        lower = word.lower()
        found = [
            (name, word[: len(text)])
            for text, name in self.keywords.items()
            if name in row and lower.startswith(text)
        ]
        optimize = _OPTIMIZE.match(word) if "OPTIMIZE" in row else None
        if optimize is not None:
            found.append(("OPTIMIZE", optimize.group()))
        return max(found, key=lambda c: len(c[1]), default=None)


def _allowed(row: dict[str, int], tables: Tables) -> set[str]:
    """Return the terminals lark's contextual lexer names for a state.

    A keyword that the state's NAME (or REQUIREMENT, for a ``:keyword``) also matches is
    not listed: lark folds it into that terminal.
    """
    allowed = {s for s in row if s.isupper() and s != "$END"}
    if "NAME" in allowed:
        allowed -= tables.word_keywords
    if "REQUIREMENT" in allowed:
        allowed -= tables.colon_keywords
    return allowed or {"<END-OF-FILE>"}
