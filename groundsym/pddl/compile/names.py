"""One namespace for the planner: names unified-planning cannot take together, renamed.

unified-planning wants one namespace for types, predicates, functions, actions and
objects. A predicate named like an action (``open``) or a type named like an object
(``hand - hand``) is renamed for the planner, so plans need no change in the common case;
an action named like an object or function, and an object named like a function, are
renamed too, and :class:`NameMap` maps every renamed name back (``names.step(action,
args)`` for a plan step).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from types import MappingProxyType

from groundsym.records import field, record, replace

from ..ast import (
    OBJECT,
    Atom,
    Diagnostic,
    Domain,
    Formula,
    FunctionTerm,
    Not,
    NumericInit,
    Problem,
    TypedName,
)
from .rewrite import map_formula, map_numeric


def frozen_names(mapping: Mapping[str, str]) -> Mapping[str, str]:
    """Return a read-only copy of mapping."""
    return MappingProxyType(dict(mapping))


@record
class NameMap:
    """Planner-side names -> original names, per kind; a name not listed is unchanged."""

    actions: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    predicates: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    types: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    objects: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))

    def action(self, name: str) -> str:
        """Return the original name of planner-side action name."""
        return self.actions.get(name.lower(), name.lower())

    def predicate(self, name: str) -> str:
        """Return the original name of planner-side predicate name."""
        return self.predicates.get(name.lower(), name.lower())

    def type(self, name: str) -> str:
        """Return the original name of planner-side type name."""
        return self.types.get(name.lower(), name.lower())

    def object(self, name: str) -> str:
        """Return the original name of planner-side object or constant name."""
        return self.objects.get(name.lower(), name.lower())

    def step(self, action: str, args: Iterable[str]) -> tuple[str, tuple[str, ...]]:
        """Return a planner-side plan step (action, args) in the original names."""
        return self.action(action), tuple(self.object(a) for a in args)

    def to_planner(self, kind: str, name: str) -> str:
        """Return the planner-side name of an original name of kind (actions, objects, ...)."""
        table: Mapping[str, str] = getattr(self, kind)
        for planner, original in table.items():
            if original == name:
                return planner
        return name


def fresh_name(base: str, suffix: str, taken: set[str]) -> str:
    """Return base-suffix (or base-suffix2, 3, ...) not in taken, and add it to taken."""
    name = f"{base}-{suffix}"
    i = 2
    while name in taken:
        name = f"{base}-{suffix}{i}"
        i += 1
    taken.add(name)
    return name


@record
class Renaming:
    """Original -> planner-side names, per kind, and every name the planner's task takes."""

    predicates: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    types: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    actions: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    objects: Mapping[str, str] = field(default_factory=lambda: frozen_names({}))
    taken: frozenset[str] = frozenset()

    def names(self) -> NameMap:
        """Return the map from the planner-side names back to the original ones."""
        return NameMap(
            actions=frozen_names({v: k for k, v in self.actions.items()}),
            predicates=frozen_names({v: k for k, v in self.predicates.items()}),
            types=frozen_names({v: k for k, v in self.types.items()}),
            objects=frozen_names({v: k for k, v in self.objects.items()}),
        )


def choose_names(domain: Domain, problem: Problem) -> Renaming:
    """Return the renaming that gives each name of domain and problem one meaning."""
    type_names = set(domain.type_names()) - {OBJECT}
    predicate_names = {p.name for p in domain.predicates}
    function_names = {f.name for f in domain.functions}
    action_names = {a.name for a in domain.actions}
    object_names = {c.name for c in domain.constants} | {o.name for o in problem.objects}
    taken = type_names | predicate_names | function_names | action_names | object_names
    predicates: dict[str, str] = {}
    for name in sorted(predicate_names):
        if (
            name in action_names
            or name in object_names
            or name in type_names
            or name in function_names
        ):
            predicates[name] = fresh_name(name, "p", taken)
    types: dict[str, str] = {}
    for name in sorted(type_names):
        if name in object_names or name in action_names or name in function_names:
            types[name] = fresh_name(name, "t", taken)
    # what remains shared: an action with an object or function; an object with a function
    actions: dict[str, str] = {}
    for name in sorted(action_names):
        if name in object_names or name in function_names:
            actions[name] = fresh_name(name, "a", taken)
    objects: dict[str, str] = {}
    for name in sorted(object_names):
        if name in function_names:
            objects[name] = fresh_name(name, "o", taken)
    return Renaming(
        frozen_names(predicates),
        frozen_names(types),
        frozen_names(actions),
        frozen_names(objects),
        frozenset(taken),
    )


def renaming_warnings(
    renaming: Renaming, said: Sequence[Diagnostic], path: str | None
) -> tuple[Diagnostic, ...]:
    """Return a warning per renamed name that none of the warnings said already names."""
    out: list[Diagnostic] = []
    for kind, table in (
        ("predicate", renaming.predicates),
        ("type", renaming.types),
        ("action", renaming.actions),
        ("object", renaming.objects),
    ):
        for old, new in table.items():
            if any(f"{old!r} has the name of" in str(w) for w in (*said, *out)):
                continue  # the parser's warning at the name's position says it already
            out.append(
                Diagnostic(
                    f"{kind} {old!r} is called {new!r} in the planner's task (unified-planning "
                    "needs distinct names for types, predicates, functions, actions and "
                    "objects)",
                    path,
                )
            )
    return tuple(out)


class _Renamer:
    """Applies a renaming to every name in a domain and problem."""

    def __init__(self, renaming: Renaming) -> None:
        self.predicates = renaming.predicates
        self.types = renaming.types
        self.actions = renaming.actions
        self.objects = renaming.objects

    def typed(self, tn: TypedName) -> TypedName:
        if any(t in self.types for t in tn.types):
            return replace(tn, types=tuple(self.types.get(t, t) for t in tn.types))
        return tn

    def atom(self, a: Atom) -> Atom:
        new = self.predicates.get(a.predicate)
        if new is not None:
            a = replace(a, predicate=new)
        if self.objects and any(x in self.objects for x in a.args):
            a = replace(a, args=tuple(self.objects.get(x, x) for x in a.args))
        return a

    def numeric(self, e: FunctionTerm) -> FunctionTerm:
        if any(x in self.objects for x in e.args):
            return replace(e, args=tuple(self.objects.get(x, x) for x in e.args))
        return e

    def named(self, tn: TypedName) -> TypedName:
        """An object or constant: its planner-side type and name."""
        typed = self.typed(tn)
        new = self.objects.get(tn.name)
        return typed if new is None else replace(typed, name=new)

    def formula(self, f: Formula | None) -> Formula | None:
        return None if f is None else map_formula(f, self.atom, self.typed, self.numeric)

    def domain(self, d: Domain) -> Domain:
        types = tuple(
            replace(
                t,
                name=self.types.get(t.name, t.name),
                types=tuple(self.types.get(p, p) for p in t.types),
            )
            for t in d.types
        )
        predicates = tuple(
            replace(
                p,
                name=self.predicates.get(p.name, p.name),
                parameters=tuple(self.typed(x) for x in p.parameters),
            )
            for p in d.predicates
        )
        functions = tuple(
            replace(f, parameters=tuple(self.typed(x) for x in f.parameters)) for f in d.functions
        )
        actions = tuple(
            replace(
                a,
                name=self.actions.get(a.name, a.name),
                parameters=tuple(self.typed(x) for x in a.parameters),
                precondition=self.formula(a.precondition),
                effect=self.formula(a.effect),
            )
            for a in d.actions
        )
        return replace(
            d,
            types=types,
            constants=tuple(self.named(c) for c in d.constants),
            predicates=predicates,
            functions=functions,
            actions=actions,
        )

    def problem(self, p: Problem) -> Problem:
        init: list[Atom | Not | NumericInit] = []
        for e in p.init:
            if isinstance(e, Atom):
                init.append(self.atom(e))
            elif isinstance(e, Not):
                init.append(replace(e, arg=map_formula(e.arg, self.atom, self.typed, self.numeric)))
            else:
                init.append(replace(e, target=self.numeric(e.target)))
        return replace(
            p,
            objects=tuple(self.named(o) for o in p.objects),
            init=tuple(init),
            goal=self.formula(p.goal),
            metric=None
            if p.metric is None
            else replace(p.metric, expression=map_numeric(p.metric.expression, self.numeric)),
        )


def rename(domain: Domain, problem: Problem, renaming: Renaming) -> tuple[Domain, Problem]:
    """Return domain and problem with every name renamed as renaming says."""
    renamer = _Renamer(renaming)
    return renamer.domain(domain), renamer.problem(problem)
