"""The one exception tree of groundsym.

Every failure a user can cause or meet is a :class:`GroundsymError`; the command
line prints its message (never a traceback) and exits with the code of its kind:

====  ==========================================================
code  kind
====  ==========================================================
0     success
1     unexpected internal error (a bug: please report it)
2     input error: a bad file, option, value or name
3     unsolvable: the planner proved there is no plan
4     timeout: the planner or an episode ran out of time
5     planner error: the planner crashed or gave an invalid plan
6     execution failed: an episode ended without reaching its goal
7     world error: the simulator or robot could not be used
====  ==========================================================
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path


class GroundsymError(Exception):
    """Base class of every error groundsym raises on purpose."""

    exit_code: int = 1


class InputError(GroundsymError):
    """A file, option, value or name given by the user is not valid."""

    exit_code = 2


class SettingsError(InputError, ValueError):
    """A setting (a bound, a tolerance, a rate) is out of its range."""


class ObservationError(InputError, ValueError):
    """An observation has a bad label, mean, covariance, action or time."""


class SourceError(InputError):
    """An error at a place in a text file: ``file:line:col: message`` plus the line and a caret."""

    def __init__(
        self,
        message: str,
        path: str | Path | None = None,
        line: int | None = None,
        column: int | None = None,
        source_line: str | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.column = column
        self.source_line = source_line
        super().__init__(self._render())

    def _render(self) -> str:
        where = self.path if self.path is not None else "<input>"
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        text = f"{where}: {self.message}"
        if self.source_line is not None:
            shown, caret = _excerpt(self.source_line.rstrip("\n").expandtabs(1), self.column)
            text += f"\n    {shown}"
            if caret is not None:
                text += "\n    " + " " * caret + "^"
        return text


#: The widest source line quoted whole; a longer one is cut around the column.
_QUOTED: int = 120


def _excerpt(line: str, column: int | None) -> tuple[str, int | None]:
    """Return the line as quoted and the caret's offset in it.

    A long line is cut to about _QUOTED characters around the column; control
    characters (a NUL, an escape sequence) are shown escaped, ``\\x1b``, never sent raw
    to the terminal.
    """
    caret = None if column is None else max(column - 1, 0)
    begin, end = 0, len(line)
    if len(line) > _QUOTED:
        begin = 0 if caret is None else max(0, caret - _QUOTED // 2)
        end = begin + _QUOTED
    head = printable(line[begin : caret if caret is not None and caret < end else end])
    shown = ("..." if begin else "") + printable(line[begin:end])
    shown += "..." if end < len(line) else ""
    return shown, None if caret is None else len(head) + (3 if begin else 0)


def printable(text: str) -> str:
    """Return text with its control characters escaped (``\\x00``, ``\\x1b``), tabs kept."""
    if text.isprintable():
        return text
    return "".join(
        c if c.isprintable() or c == "\t" else c.encode("unicode_escape").decode("ascii")
        for c in text
    )


class ParseError(SourceError):
    """A PDDL file (or other structured text) does not follow its grammar."""


class SemanticError(SourceError):
    """A PDDL file parses but names something undeclared, with a wrong arity, twice, ..."""


class RecordError(SourceError):
    """A record (a JSON line, a corpus line) in a stream is malformed."""


class CorpusError(InputError):
    """A corpus file cannot be read to its end (truncated or corrupt gzip, unreadable file)."""


class MemoryFileError(InputError):
    """A long-term memory file is corrupt, locked, or not a groundsym memory."""


class KnowledgeBaseError(InputError):
    """A knowledge base file is malformed, or lacks an object or location asked for."""


class UnknownNameError(InputError, KeyError):
    """A name (location, symbol, class, object, task, ...) is not known."""

    def __init__(self, kind: str, name: str, known: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.known = tuple(sorted(set(known)))
        super().__init__(unknown_message(kind, name, self.known))

    def __str__(self) -> str:
        return str(self.args[0])


class PlanningError(GroundsymError):
    """The planner did not return a valid plan."""

    exit_code = 5


class UnsolvableError(PlanningError):
    """The planner proved that the problem has no plan."""

    exit_code = 3


class PlannerTimeoutError(PlanningError):
    """The planner ran out of its time limit."""

    exit_code = 4


class ExecutionError(GroundsymError):
    """An episode ended without reaching its goal."""

    exit_code = 6


class WorldError(GroundsymError):
    """The world (simulator or robot) could not be set up or used."""

    exit_code = 7


def unknown_message(kind: str, name: str, known: Iterable[str]) -> str:
    """Return "unknown KIND 'name' (known: a, b). Did you mean 'x'?" for a name not in known."""
    options = sorted(set(known))
    text = f"unknown {kind} {name!r}"
    if options:
        shown = ", ".join(options[:20]) + (", ..." if len(options) > 20 else "")
        text += f" (known: {shown})"
    close = difflib.get_close_matches(name, options, n=1)
    if close:
        text += f". Did you mean {close[0]!r}?"
    return text
