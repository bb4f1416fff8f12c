"""The PDDL abstract syntax tree: frozen records (:mod:`groundsym.records`) all the way down.

Every node carries the :class:`Position` (line, column, 1-based) where it starts in
its file; positions, paths, source text and warnings are left out of equality and
hashing, so two trees compare equal when they say the same thing, wherever it was
written. Names are lower-case (the parser lower-cases them once); variables keep
their ``?``. A type reference is a tuple of type names: ``()`` for an untyped name,
``("item",)`` for ``- item`` and ``("a", "b")`` for ``- (either a b)``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from types import MappingProxyType

from groundsym.errors import InputError
from groundsym.records import field, record

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import TypeAlias

#: A legal PDDL name (after lower-casing); variables are the same with a leading ``?``.
NAME_PATTERN = re.compile(r"[a-z_][a-z0-9_\-]*")
_VARIABLE_PATTERN = re.compile(r"\?[a-z_][a-z0-9_\-]*")
_NUMBER_PATTERN = re.compile(r"[0-9]+(\.[0-9]+)?")

#: The root of every type hierarchy.
OBJECT = "object"


class PddlValueError(InputError, ValueError):
    """A PDDL node was built with an illegal name, arity or value."""


@record
class Position:
    """A place in a source file: 1-based line and column (0, 0 for nodes made in code)."""

    line: int
    column: int


NOWHERE = Position(0, 0)


def _check_name(name: str, what: str) -> None:
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise PddlValueError(
            f"illegal PDDL {what} {name!r}: expected a lower-case name of letters, digits, "
            "'-' and '_' starting with a letter"
        )


def _freeze_tuples(node: object, *names: str) -> None:
    # The fields of a frozen node are tuples even where the caller passed a list.
    for name in names:
        value = getattr(node, name)
        if type(value) is not tuple:
            object.__setattr__(node, name, tuple(value))


def _check_term(term: str) -> None:
    if not isinstance(term, str) or (
        NAME_PATTERN.fullmatch(term) is None and _VARIABLE_PATTERN.fullmatch(term) is None
    ):
        raise PddlValueError(
            f"illegal PDDL term {term!r}: expected a lower-case name or a ?variable"
        )


def is_variable(term: str) -> bool:
    """Return True when term is a ``?variable`` rather than a constant or object name."""
    return term.startswith("?")


@record
class TypedName:
    """A name with its type: a type declaration, constant, object or parameter."""

    name: str
    types: tuple[str, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "types")
        if self.types == (OBJECT,):
            # "- object" says no more than no type at all: one spelling in the tree
            object.__setattr__(self, "types", ())
        _check_term(self.name)
        for t in self.types:
            _check_name(t, "type")

    @property
    def type(self) -> str:
        """Return the single type of this name (``object`` when untyped, the first of an either)."""
        return self.types[0] if self.types else OBJECT

    @property
    def is_either(self) -> bool:
        """Return True when the type is ``(either ...)`` of two or more types."""
        return len(self.types) > 1


# ---- formulas ---------------------------------------------------------------------------


@record
class Atom:
    """``(predicate arg ...)``; equality is the predicate ``=``."""

    predicate: str
    args: tuple[str, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)
    arg_positions: tuple[Position, ...] = field(default=(), compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "args")
        if self.predicate != "=":
            _check_name(self.predicate, "predicate")
        elif len(self.args) != 2:
            raise PddlValueError(f"equality takes 2 arguments, got {len(self.args)}")
        for a in self.args:
            _check_term(a)

    def position_of(self, index: int) -> Position:
        """Return the position of argument index (the atom's own position when unknown)."""
        if index < len(self.arg_positions):
            return self.arg_positions[index]
        return self.pos


@record
class Not:
    """``(not formula)``."""

    arg: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class And:
    """``(and formula ...)``; the empty conjunction is true."""

    parts: tuple[Formula, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "parts")


@record
class Or:
    """``(or formula ...)``; the empty disjunction is false."""

    parts: tuple[Formula, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "parts")


@record
class Imply:
    """``(imply condition consequence)``."""

    condition: Formula
    consequence: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class Exists:
    """``(exists (?v - type ...) body)``."""

    variables: tuple[TypedName, ...]
    body: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class Forall:
    """``(forall (?v - type ...) body)``, in a goal, precondition or effect."""

    variables: tuple[TypedName, ...]
    body: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class When:
    """``(when condition effect)``: a conditional effect."""

    condition: Formula
    effect: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class FunctionTerm:
    """``(function arg ...)``, a numeric fluent such as ``(total-cost)``."""

    name: str
    args: tuple[str, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "args")
        _check_name(self.name, "function")
        for a in self.args:
            _check_term(a)


@record
class Number:
    """A numeric literal, kept as written (``1``, ``2.5``)."""

    value: str
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        if not isinstance(self.value, str) or _NUMBER_PATTERN.fullmatch(self.value) is None:
            raise PddlValueError(
                f"expected a number such as 1 or 2.5, got {self.value!r} "
                "(write a negative value as (- 0 x))"
            )


@record
class Operation:
    """``(op a b ...)`` with op one of ``+ - * /``."""

    op: str
    args: tuple[NumericExpression, ...]
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        if self.op not in ("+", "-", "*", "/"):
            raise PddlValueError(f"expected one of + - * /, got {self.op!r}")


NumericExpression: TypeAlias = "FunctionTerm | Number | Operation"


@record
class Increase:
    """``(increase (total-cost) value)``: an action-cost effect."""

    target: FunctionTerm
    value: NumericExpression
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


Formula: TypeAlias = "Atom | Not | And | Or | Imply | Exists | Forall | When | Increase"


def walk(formula: Formula | None) -> Iterator[Formula]:
    """Return an iterator over formula and every sub-formula, parents first."""
    stack: list[Formula] = [] if formula is None else [formula]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, And | Or):
            stack.extend(reversed(node.parts))
        elif isinstance(node, Not):
            stack.append(node.arg)
        elif isinstance(node, Imply):
            stack.extend((node.consequence, node.condition))
        elif isinstance(node, Exists | Forall):
            stack.append(node.body)
        elif isinstance(node, When):
            stack.extend((node.effect, node.condition))


def effect_literals(effect: Formula | None) -> Iterator[tuple[bool, Atom]]:
    """Return (positive, atom) for every add (True) and delete (False) of an effect."""
    stack: list[Formula] = [] if effect is None else [effect]
    while stack:
        node = stack.pop()
        if isinstance(node, Atom):
            yield True, node
        elif isinstance(node, Not) and isinstance(node.arg, Atom):
            yield False, node.arg
        elif isinstance(node, And):
            stack.extend(reversed(node.parts))
        elif isinstance(node, Forall):
            stack.append(node.body)
        elif isinstance(node, When):
            stack.append(node.effect)


# ---- domains ------------------------------------------------------------------------------


@record
class Predicate:
    """A predicate declaration ``(name ?p - type ...)``."""

    name: str
    parameters: tuple[TypedName, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "parameters")
        _check_name(self.name, "predicate")

    @property
    def arity(self) -> int:
        """Return the number of parameters."""
        return len(self.parameters)


@record
class Function:
    """A function declaration ``(name ?p - type ...) - number`` (type None when not written)."""

    name: str
    parameters: tuple[TypedName, ...] = ()
    type: str | None = None
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "parameters")
        _check_name(self.name, "function")


@record
class Action:
    """An action schema; precondition and effect are None when the file leaves them out."""

    name: str
    parameters: tuple[TypedName, ...] = ()
    precondition: Formula | None = None
    effect: Formula | None = None
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        _freeze_tuples(self, "parameters")
        _check_name(self.name, "action")


@record
class Derived:
    """A derived predicate ``(:derived (name ?p - type ...) body)``."""

    head: Predicate
    body: Formula
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class Diagnostic:
    """A warning about a place in a file, rendered like an error: ``file:line:col: message``."""

    message: str
    path: str | None = None
    line: int | None = None
    column: int | None = None
    source_line: str | None = None

    def __str__(self) -> str:
        where = self.path if self.path is not None else "<input>"
        if self.line:
            where += f":{self.line}"
            if self.column:
                where += f":{self.column}"
        text = f"{where}: warning: {self.message}"
        if self.source_line is not None:
            text += f"\n    {self.source_line.rstrip()}"
            if self.column:
                text += "\n    " + " " * (self.column - 1) + "^"
        return text


@record
class Domain:
    """A PDDL domain; ``path``, ``source`` and ``warnings`` do not take part in equality."""

    name: str
    requirements: tuple[str, ...] = ()
    types: tuple[TypedName, ...] = ()
    constants: tuple[TypedName, ...] = ()
    predicates: tuple[Predicate, ...] = ()
    functions: tuple[Function, ...] = ()
    actions: tuple[Action, ...] = ()
    derived: tuple[Derived, ...] = ()
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)
    path: str | None = field(default=None, compare=False, repr=False, kw_only=True)
    source: str | None = field(default=None, compare=False, repr=False, kw_only=True)
    warnings: tuple[Diagnostic, ...] = field(default=(), compare=False, repr=False, kw_only=True)
    #: the sections as written, ``(":predicates", position)``, in the file's order
    sections: tuple[tuple[str, Position], ...] = field(
        default=(), compare=False, repr=False, kw_only=True
    )

    def __post_init__(self) -> None:
        _freeze_tuples(
            self,
            "requirements",
            "types",
            "constants",
            "predicates",
            "functions",
            "actions",
            "derived",
        )
        _check_name(self.name, "domain name")

    @property
    def has_typing(self) -> bool:
        """Return True when the domain declares types (or the :typing requirement)."""
        return bool(self.types) or ":typing" in self.requirements

    def type_names(self) -> tuple[str, ...]:
        """Return every declared type, ``object`` first, each once."""
        seen = {OBJECT: None}
        for t in self.types:
            seen.setdefault(t.name, None)
            for parent in t.types:
                seen.setdefault(parent, None)
        return tuple(seen)

    def type_parents(self) -> Mapping[str, tuple[str, ...]]:
        """Return each type's declared parents (a type listed as its own parent excluded)."""
        parents: dict[str, list[str]] = {OBJECT: []}
        for t in self.types:
            own = parents.setdefault(t.name, [])
            for p in t.types or (OBJECT,):
                if p != t.name and p not in own:
                    own.append(p)
                parents.setdefault(p, [])
        for name, own in parents.items():
            if name != OBJECT and not own:
                own.append(OBJECT)
        return MappingProxyType({k: tuple(v) for k, v in parents.items()})

    def supertypes(self, type_name: str) -> tuple[str, ...]:
        """Return type_name and all its ancestors, nearest first, ending with ``object``."""
        parents = self.type_parents()
        out: list[str] = []
        frontier = [type_name]
        while frontier:
            t = frontier.pop(0)
            if t in out:
                continue
            out.append(t)
            frontier.extend(parents.get(t, (OBJECT,) if t != OBJECT else ()))
        if OBJECT not in out:
            out.append(OBJECT)
        return tuple(out)

    def is_subtype(self, child: str, ancestor: str) -> bool:
        """Return True when child is ancestor or one of its descendants."""
        return ancestor in self.supertypes(child)

    def subtypes(self, type_name: str) -> tuple[str, ...]:
        """Return the types declared directly below type_name."""
        return tuple(t for t, ps in self.type_parents().items() if type_name in ps)

    def predicate(self, name: str) -> Predicate | None:
        """Return the predicate declared as name, or None."""
        for p in self.predicates:
            if p.name == name:
                return p
        return None

    def action(self, name: str) -> Action | None:
        """Return the action declared as name, or None."""
        for a in self.actions:
            if a.name == name:
                return a
        return None

    def constant(self, name: str) -> TypedName | None:
        """Return the constant declared as name, or None."""
        for c in self.constants:
            if c.name == name:
                return c
        return None


@record
class NumericInit:
    """``(= (function arg ...) number)`` in a problem's :init."""

    target: FunctionTerm
    value: Number
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)


@record
class Metric:
    """``(:metric minimize expression)``."""

    direction: str
    expression: NumericExpression
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)

    def __post_init__(self) -> None:
        if self.direction not in ("minimize", "maximize"):
            raise PddlValueError(f"expected minimize or maximize, got {self.direction!r}")


InitElement: TypeAlias = "Atom | Not | NumericInit"


@record
class Problem:
    """A PDDL problem; ``path``, ``source`` and ``warnings`` do not take part in equality."""

    name: str
    domain_name: str
    requirements: tuple[str, ...] = ()
    objects: tuple[TypedName, ...] = ()
    init: tuple[InitElement, ...] = ()
    goal: Formula | None = None
    metric: Metric | None = None
    pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)
    domain_pos: Position = field(default=NOWHERE, compare=False, repr=False, kw_only=True)
    path: str | None = field(default=None, compare=False, repr=False, kw_only=True)
    source: str | None = field(default=None, compare=False, repr=False, kw_only=True)
    warnings: tuple[Diagnostic, ...] = field(default=(), compare=False, repr=False, kw_only=True)
    #: the sections as written, ``(":init", position)``, in the file's order
    sections: tuple[tuple[str, Position], ...] = field(
        default=(), compare=False, repr=False, kw_only=True
    )

    def __post_init__(self) -> None:
        _freeze_tuples(self, "requirements", "objects", "init")
        _check_name(self.name, "problem name")
        _check_name(self.domain_name, "domain name")

    def facts(self) -> tuple[Atom, ...]:
        """Return the positive atoms of :init."""
        return tuple(e for e in self.init if isinstance(e, Atom))
