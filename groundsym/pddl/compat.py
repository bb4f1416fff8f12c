"""Hand a planner a clean task: what unified-planning's reader takes, with names mapped back.

Fast Downward reads files that unified-planning's PDDL reader rejects. :func:`for_planner`
rewrites a checked domain and problem so that both read them, and says how to read the
plan back:

- unified-planning wants one namespace for types, predicates, functions, actions and
  objects. A predicate named like an action (``open``) or a type named like an object
  (``hand - hand``) is renamed for the planner, so plans need no change in the common
  case; an action named like an object or function, and an object named like a
  function, are renamed too, and :class:`NameMap` maps every renamed name back
  (``names.step(action, args)`` for a plan step);
- predicates used with terms of a wider type than declared get the wider type
  (Fast Downward ignores predicate types, unified-planning checks them);
- requirements Fast Downward does not know are dropped;
- a type listed as a subtype of itself is declared once, without the self-reference;
- objects that re-declare a domain constant are dropped;
- ``(either a b)`` becomes the nearest common supertype of a and b where that is sound
  (every object of that supertype is an a or a b); otherwise an action gets one copy
  per type (``take-cup``, ``take-plate``, mapped back to ``take``) and a quantifier one
  per type (exists: or, forall: and); predicates simply take the supertype;
- derived predicates are inlined where they are used (sound when they are not
  recursive: a derived atom holds exactly when its definition does); recursive ones
  are refused, as unified-planning cannot plan with them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from itertools import product
from types import MappingProxyType
from typing import TypeVar

from groundsym.errors import SourceError
from groundsym.files import source_line

from .ast import (
    OBJECT,
    Action,
    And,
    Atom,
    Diagnostic,
    Domain,
    Exists,
    Forall,
    Formula,
    Function,
    FunctionTerm,
    Imply,
    Increase,
    Not,
    NumericExpression,
    NumericInit,
    Operation,
    Or,
    Position,
    Predicate,
    Problem,
    TypedName,
    When,
    walk,
)
from .checks import PLANNER_REQUIREMENTS
from .writer import write_domain, write_problem

#: At most this many copies of one action for its either parameters.
_MAX_COPIES = 16


class UnsupportedFeatureError(SourceError):
    """A domain or problem uses what the planner cannot take and cannot be compiled away."""


def _frozen(mapping: Mapping[str, str]) -> Mapping[str, str]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True, slots=True)
class NameMap:
    """Planner-side names -> original names, per kind; a name not listed is unchanged."""

    actions: Mapping[str, str] = field(default_factory=lambda: _frozen({}))
    predicates: Mapping[str, str] = field(default_factory=lambda: _frozen({}))
    types: Mapping[str, str] = field(default_factory=lambda: _frozen({}))
    objects: Mapping[str, str] = field(default_factory=lambda: _frozen({}))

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


@dataclass(frozen=True, slots=True)
class PlannerTask:
    """The texts to give the planner, the trees they were written from, and the name map."""

    domain_text: str
    problem_text: str
    names: NameMap
    warnings: tuple[Diagnostic, ...] = ()
    domain: Domain | None = field(default=None, compare=False, repr=False)
    problem: Problem | None = field(default=None, compare=False, repr=False)


def _refuse(tree: Domain | Problem, message: str, pos: Position) -> UnsupportedFeatureError:
    if pos.line <= 0:
        return UnsupportedFeatureError(message, tree.path)
    return UnsupportedFeatureError(
        message, tree.path, pos.line, pos.column, source_line(tree.source, pos.line)
    )


def _fresh(base: str, suffix: str, taken: set[str]) -> str:
    name = f"{base}-{suffix}"
    i = 2
    while name in taken:
        name = f"{base}-{suffix}{i}"
        i += 1
    taken.add(name)
    return name


def _map_formula(
    f: Formula,
    atom: Callable[[Atom], Atom],
    names: Callable[[TypedName], TypedName],
    numeric: Callable[[FunctionTerm], FunctionTerm],
) -> Formula:
    if isinstance(f, Atom):
        return atom(f)
    if isinstance(f, Not):
        return replace(f, arg=_map_formula(f.arg, atom, names, numeric))
    if isinstance(f, And | Or):
        return replace(f, parts=tuple(_map_formula(p, atom, names, numeric) for p in f.parts))
    if isinstance(f, Imply):
        return replace(
            f,
            condition=_map_formula(f.condition, atom, names, numeric),
            consequence=_map_formula(f.consequence, atom, names, numeric),
        )
    if isinstance(f, Exists | Forall):
        return replace(
            f,
            variables=tuple(names(v) for v in f.variables),
            body=_map_formula(f.body, atom, names, numeric),
        )
    if isinstance(f, When):
        return replace(
            f,
            condition=_map_formula(f.condition, atom, names, numeric),
            effect=_map_formula(f.effect, atom, names, numeric),
        )
    if isinstance(f, Increase):
        return replace(f, target=numeric(f.target), value=_map_numeric(f.value, numeric))
    return f


def _map_numeric(
    e: NumericExpression, function: Callable[[FunctionTerm], FunctionTerm]
) -> NumericExpression:
    if isinstance(e, FunctionTerm):
        return function(e)
    if isinstance(e, Operation):
        return replace(e, args=tuple(_map_numeric(x, function) for x in e.args))
    return e


_Named = TypeVar("_Named", TypedName, Predicate, Action)


def _first_of_each(nodes: Iterable[_Named]) -> list[_Named]:
    """The nodes with a name not seen before (the checks allow only identical repeats)."""
    seen: set[str] = set()
    out = []
    for n in nodes:
        if n.name not in seen:
            seen.add(n.name)
            out.append(n)
    return out


class _Rewrite:
    """Renames predicates and types, and compiles either types, across a domain and problem."""

    def __init__(
        self,
        domain: Domain,
        problem: Problem,
        predicates: Mapping[str, str],
        types: Mapping[str, str],
        actions: Mapping[str, str],
        objects: Mapping[str, str],
        fresh: Callable[[str, str], str],
    ) -> None:
        self.domain = domain
        self.problem = problem
        # each original -> planner
        self.predicates = predicates
        self.types = types
        self.actions = actions
        self.objects = objects
        self.fresh = fresh
        # planner-side copies of actions with either parameters -> original action
        self.split: dict[str, str] = {}
        self.parents = domain.type_parents()
        declared = [*domain.constants, *problem.objects]
        self.object_types = {o.name: o.types for o in declared}
        self.compiled: dict[tuple[str, ...], str] = {}
        self.warnings: list[Diagnostic] = []

    def _ancestors(self, t: str) -> list[str]:
        out = [t]
        while out[-1] != OBJECT:
            ps = self.parents.get(out[-1], (OBJECT,))
            out.append(ps[0] if ps else OBJECT)
            if len(out) > len(self.parents) + 2:
                break
        return out

    def _common(self, types: Iterable[str]) -> str:
        chains = [self._ancestors(t) for t in types]
        if not chains:
            return OBJECT
        for t in chains[0]:
            if all(t in c for c in chains[1:]):
                return t
        return OBJECT

    def _base(self, tn: TypedName, tree: Domain | Problem) -> str:
        # for which terms a predicate is used with, the common supertype is enough
        del tree
        return self._common(tn.types) if tn.is_either else tn.type

    def collect_uses(self) -> dict[str, list[set[str]]]:
        """The types of the terms each predicate's arguments are given, over both files."""
        d, p = self.domain, self.problem
        uses: dict[str, list[set[str]]] = {
            x.name: [set() for _ in x.parameters] for x in d.predicates
        }

        def visit(f: Formula | None, scope: Mapping[str, str], tree: Domain | Problem) -> None:
            stack: list[tuple[Formula, Mapping[str, str]]] = [] if f is None else [(f, scope)]
            while stack:
                node, sc = stack.pop()
                if isinstance(node, Atom):
                    slots = uses.get(node.predicate)
                    if slots is None or len(slots) != len(node.args):
                        continue
                    for slot, arg in zip(slots, node.args, strict=True):
                        if arg in sc:
                            slot.add(sc[arg])
                        elif arg in self.object_types:
                            ts = self.object_types[arg]
                            slot.add(ts[0] if len(ts) == 1 else OBJECT)
                elif isinstance(node, Not):
                    stack.append((node.arg, sc))
                elif isinstance(node, And | Or):
                    stack.extend((x, sc) for x in node.parts)
                elif isinstance(node, Imply):
                    stack.extend(((node.condition, sc), (node.consequence, sc)))
                elif isinstance(node, When):
                    stack.extend(((node.condition, sc), (node.effect, sc)))
                elif isinstance(node, Exists | Forall):
                    inner = dict(sc)
                    inner.update({v.name: self._base(v, tree) for v in node.variables})
                    stack.append((node.body, inner))

        for a in d.actions:
            scope = {x.name: self._base(x, d) for x in a.parameters}
            visit(a.precondition, scope, d)
            visit(a.effect, scope, d)
        for e in p.init:
            if isinstance(e, Atom | Not):
                visit(e, {}, p)
        visit(p.goal, {}, p)
        return uses

    def _outside(self, key: tuple[str, ...]) -> tuple[str, list[str]]:
        """The common supertype of key, and the objects of it that are of none of key."""
        lca = self._common(key)
        outside = [
            name
            for name, types in self.object_types.items()
            if lca in self._ancestors(types[0] if types else OBJECT)
            and not any(m in self._ancestors(types[0] if types else OBJECT) for m in key)
        ]
        return lca, outside

    def _needs_split(self, tn: TypedName) -> bool:
        return tn.is_either and bool(self._outside(tn.types)[1])

    def _split_quantifiers(self, f: Formula) -> Formula:
        """An either variable whose supertype is unsound becomes one quantifier per type."""
        if isinstance(f, Exists | Forall):
            body = self._split_quantifiers(f.body)
            for i, v in enumerate(f.variables):
                if not self._needs_split(v):
                    continue
                copies = tuple(
                    self._split_quantifiers(
                        replace(
                            f,
                            variables=(
                                *f.variables[:i],
                                replace(v, types=(t,)),
                                *f.variables[i + 1 :],
                            ),
                            body=body,
                        )
                    )
                    for t in v.types
                )
                return Or(copies, pos=f.pos) if isinstance(f, Exists) else And(copies, pos=f.pos)
            return replace(f, body=body)
        if isinstance(f, Not):
            return replace(f, arg=self._split_quantifiers(f.arg))
        if isinstance(f, And | Or):
            return replace(f, parts=tuple(self._split_quantifiers(p) for p in f.parts))
        if isinstance(f, Imply):
            return replace(
                f,
                condition=self._split_quantifiers(f.condition),
                consequence=self._split_quantifiers(f.consequence),
            )
        if isinstance(f, When):
            return replace(
                f,
                condition=self._split_quantifiers(f.condition),
                effect=self._split_quantifiers(f.effect),
            )
        return f

    def split_action(self, a: Action) -> list[tuple[str, Action]]:
        """One copy of a per combination of the types of its unsound either parameters."""
        split = [i for i, x in enumerate(a.parameters) if self._needs_split(x)]
        if not split:
            return [(a.name, a)]
        combinations = list(product(*(a.parameters[i].types for i in split)))
        if len(combinations) > _MAX_COPIES:
            x = a.parameters[split[0]]
            raise _refuse(
                self.domain,
                f"action {a.name!r} would need {len(combinations)} copies to give its either "
                f"parameters to the planner (at most {_MAX_COPIES}); declare common types "
                "for them",
                x.pos,
            )
        copies = []
        for combination in combinations:
            params = list(a.parameters)
            for i, t in zip(split, combination, strict=True):
                params[i] = replace(params[i], types=(t,))
            name = self.fresh(a.name, "-".join(combination))
            self.split[name] = a.name
            copies.append((name, replace(a, parameters=tuple(params))))
        return copies

    def _either(self, tn: TypedName, tree: Domain | Problem) -> str:
        key = tn.types
        lca, outside = self._outside(key)
        if outside:
            raise _refuse(
                tree,
                f"cannot compile (either {' '.join(key)}) of {tn.name!r} for the planner: "
                f"their common supertype {lca!r} also has {outside[0]!r}, which is none of "
                f"them; declare a type for {' and '.join(key)} alone and use it instead",
                tn.pos,
            )
        self.compiled[key] = lca
        return lca

    def typed(self, tn: TypedName, tree: Domain | Problem) -> TypedName:
        types = tn.types
        if len(types) > 1:
            types = (self._either(tn, tree),)
        if any(t in self.types for t in types):
            types = tuple(self.types.get(t, t) for t in types)
        return tn if types == tn.types else replace(tn, types=types)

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

    def named(self, tn: TypedName, tree: Domain | Problem) -> TypedName:
        """An object or constant: its planner-side type and name."""
        typed = self.typed(tn, tree)
        new = self.objects.get(tn.name)
        return typed if new is None else replace(typed, name=new)

    def formula(self, f: Formula | None, tree: Domain | Problem) -> Formula | None:
        if f is None:
            return None
        f = self._split_quantifiers(f)
        return _map_formula(f, self.atom, lambda tn: self.typed(tn, tree), self.numeric)

    def run_domain(self) -> Domain:
        d = self.domain
        types: list[TypedName] = []
        index: dict[str, int] = {}
        for t in d.types:
            parent = tuple(p for p in t.types if p != t.name)
            entry = TypedName(
                self.types.get(t.name, t.name),
                tuple(self.types.get(p, p) for p in parent),
                pos=t.pos,
            )
            if t.name in index:
                if parent:  # a real parent beats a self-reference or no parent
                    types[index[t.name]] = entry
                continue
            index[t.name] = len(types)
            types.append(entry)
        uses = self.collect_uses()
        predicates = []
        for pred in _first_of_each(d.predicates):
            params = []
            for x, used in zip(pred.parameters, uses[pred.name], strict=True):
                # a predicate's types only say which atoms can hold: widening them (an
                # either to its common supertype, too) keeps the same atoms true
                base = self._common(x.types) if x.types else OBJECT
                if x.is_either:
                    self.compiled[x.types] = base
                wide = self._common({base, *used})
                if wide == base:
                    params.append(
                        replace(x, types=() if base == OBJECT else (self.types.get(base, base),))
                    )
                    continue
                # Fast Downward ignores predicate types; unified-planning checks them, so a
                # predicate used with wider terms gets the wider type (the same atoms hold)
                self.warnings.append(
                    Diagnostic(
                        f"predicate {pred.name!r} takes {x.name} - {wide} in the planner's "
                        f"task (declared {base}, used with wider terms)",
                        d.path,
                        x.pos.line or None,
                        x.pos.column or None,
                        source_line(d.source, x.pos.line),
                    )
                )
                params.append(
                    replace(x, types=() if wide == OBJECT else (self.types.get(wide, wide),))
                )
            predicates.append(
                Predicate(self.predicates.get(pred.name, pred.name), tuple(params), pos=pred.pos)
            )
        functions = tuple(
            Function(f.name, tuple(self.typed(x, d) for x in f.parameters), f.type, pos=f.pos)
            for f in d.functions
        )
        actions = tuple(
            Action(
                self.actions.get(name, name),
                tuple(self.typed(x, d) for x in a.parameters),
                self.formula(a.precondition, d),
                self.formula(a.effect, d),
                pos=a.pos,
            )
            for original in _first_of_each(d.actions)
            for name, a in self.split_action(original)
        )
        constants = []
        for c in _first_of_each(d.constants):
            if c.is_either:
                raise _refuse(
                    d, f"constant {c.name!r} has an either type: give it a single type", c.pos
                )
            constants.append(self.named(c, d))
        return replace(
            d,
            requirements=tuple(r for r in d.requirements if r in PLANNER_REQUIREMENTS),
            types=tuple(types),
            constants=tuple(constants),
            predicates=tuple(predicates),
            functions=functions,
            actions=actions,
            warnings=(),
        )

    def run_problem(self) -> Problem:
        p = self.problem
        constants = {c.name for c in self.domain.constants}
        objects = []
        for o in _first_of_each(p.objects):
            if o.name in constants:
                continue
            if o.is_either:
                raise _refuse(
                    p, f"object {o.name!r} has an either type: give it a single type", o.pos
                )
            objects.append(self.named(o, p))
        init: list[Atom | Not | NumericInit] = []
        for e in p.init:
            if isinstance(e, Atom):
                init.append(self.atom(e))
            elif isinstance(e, Not):
                continue  # the closed world assumption says so already
            else:
                init.append(replace(e, target=self.numeric(e.target)))
        return replace(
            p,
            requirements=tuple(r for r in p.requirements if r in PLANNER_REQUIREMENTS),
            objects=tuple(objects),
            init=tuple(init),
            goal=self.formula(p.goal, p),
            metric=None
            if p.metric is None
            else replace(p.metric, expression=_map_numeric(p.metric.expression, self.numeric)),
            warnings=(),
        )


# ---- derived predicates: inlined where they are used ----------------------------------


class _Fresh:
    """Variable names not used anywhere in the domain or problem."""

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.taken: set[str] = set()
        formulas: list[Formula | None] = [problem.goal]
        for a in domain.actions:
            self.taken.update(x.name for x in a.parameters)
            formulas += [a.precondition, a.effect]
        for d in domain.derived:
            self.taken.update(x.name for x in d.head.parameters)
            formulas.append(d.body)
        for f in formulas:
            for node in walk(f):
                if isinstance(node, Exists | Forall):
                    self.taken.update(v.name for v in node.variables)
        self.count = 0

    def __call__(self, base: str) -> str:
        while True:
            self.count += 1
            name = f"{base}-{self.count}"
            if name not in self.taken:
                self.taken.add(name)
                return name


def _substitute(f: Formula, mapping: Mapping[str, str], fresh: _Fresh) -> Formula:
    """f with its free variables replaced by mapping and its bound ones renamed apart."""
    if isinstance(f, Atom):
        if any(a in mapping for a in f.args):
            return replace(f, args=tuple(mapping.get(a, a) for a in f.args))
        return f
    if isinstance(f, Not):
        return replace(f, arg=_substitute(f.arg, mapping, fresh))
    if isinstance(f, And | Or):
        return replace(f, parts=tuple(_substitute(p, mapping, fresh) for p in f.parts))
    if isinstance(f, Imply):
        return replace(
            f,
            condition=_substitute(f.condition, mapping, fresh),
            consequence=_substitute(f.consequence, mapping, fresh),
        )
    if isinstance(f, Exists | Forall):
        inner = dict(mapping)
        variables = []
        for v in f.variables:
            inner[v.name] = fresh(v.name)
            variables.append(replace(v, name=inner[v.name]))
        return replace(f, variables=tuple(variables), body=_substitute(f.body, inner, fresh))
    if isinstance(f, When):
        return replace(
            f,
            condition=_substitute(f.condition, mapping, fresh),
            effect=_substitute(f.effect, mapping, fresh),
        )
    return f


class _Inliner:
    """Replaces each use of a derived predicate by its definition (sound when not recursive)."""

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.domain = domain
        self.fresh = _Fresh(domain, problem)
        self.heads: dict[str, tuple[str, ...]] = {}
        self.bodies: dict[str, Formula] = {}
        for d in domain.derived:
            params = tuple(x.name for x in d.head.parameters)
            if d.head.name not in self.heads:
                self.heads[d.head.name] = params
                self.bodies[d.head.name] = d.body
                continue
            # a second definition: the predicate holds when either does
            first = self.heads[d.head.name]
            body = _substitute(d.body, dict(zip(params, first, strict=True)), self.fresh)
            self.bodies[d.head.name] = Or((self.bodies[d.head.name], body), pos=d.pos)
        self._check_not_recursive()

    def _check_not_recursive(self) -> None:
        uses = {
            name: {n.predicate for n in walk(body) if isinstance(n, Atom)} & set(self.heads)
            for name, body in self.bodies.items()
        }
        done: set[str] = set()

        def visit(name: str, path: tuple[str, ...]) -> None:
            if name in path:
                cycle = " -> ".join((*path[path.index(name) :], name))
                d = next(x for x in self.domain.derived if x.head.name == name)
                raise _refuse(
                    self.domain,
                    f"derived predicate {name!r} is recursive ({cycle}): unified-planning "
                    "cannot plan with it and it cannot be inlined; run Fast Downward on the "
                    "files directly",
                    d.pos,
                )
            if name in done:
                return
            for other in sorted(uses[name]):
                visit(other, (*path, name))
            done.add(name)

        for name in sorted(uses):
            visit(name, ())

    def formula(self, f: Formula | None) -> Formula | None:
        if f is None:
            return None
        return self._expand(f)

    def _expand(self, f: Formula) -> Formula:
        if isinstance(f, Atom):
            body = self.bodies.get(f.predicate)
            if body is None:
                return f
            mapping = dict(zip(self.heads[f.predicate], f.args, strict=True))
            return self._expand(_substitute(body, mapping, self.fresh))
        if isinstance(f, Not):
            return replace(f, arg=self._expand(f.arg))
        if isinstance(f, And | Or):
            return replace(f, parts=tuple(self._expand(p) for p in f.parts))
        if isinstance(f, Imply):
            return replace(
                f, condition=self._expand(f.condition), consequence=self._expand(f.consequence)
            )
        if isinstance(f, Exists | Forall):
            return replace(f, body=self._expand(f.body))
        if isinstance(f, When):
            # effects never change a derived predicate; conditions may read one
            return replace(f, condition=self._expand(f.condition), effect=self._expand(f.effect))
        return f

    def run(self, problem: Problem) -> tuple[Domain, Problem]:
        d = self.domain
        actions = tuple(
            replace(a, precondition=self.formula(a.precondition), effect=self.formula(a.effect))
            for a in d.actions
        )
        domain = replace(
            d,
            requirements=tuple(r for r in d.requirements if r != ":derived-predicates"),
            predicates=tuple(p for p in d.predicates if p.name not in self.heads),
            actions=actions,
            derived=(),
        )
        return domain, replace(problem, goal=self.formula(problem.goal))


def inline_derived(domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
    """Return domain and problem with each derived predicate replaced by its definition.

    Sound for non-recursive derived predicates (a derived atom holds exactly when its
    definition does, and no action changes one); recursive ones are refused.
    """
    if not domain.derived:
        return domain, problem
    return _Inliner(domain, problem).run(problem)


def for_planner(domain: Domain, problem: Problem) -> PlannerTask:
    """Return the planner's texts for domain and problem, with the names to map plans back."""
    warnings = [*domain.warnings, *problem.warnings]
    if domain.derived:
        derived = sorted({d.head.name for d in domain.derived})
        warnings.append(
            Diagnostic(
                "derived predicate"
                + ("s " if len(derived) > 1 else " ")
                + ", ".join(repr(n) for n in derived)
                + " inlined into the preconditions and goal that use them (unified-planning "
                "takes no :derived)",
                domain.path,
            )
        )
        domain, problem = inline_derived(domain, problem)
    type_names = set(domain.type_names()) - {OBJECT}
    predicate_names = {p.name for p in domain.predicates}
    function_names = {f.name for f in domain.functions}
    action_names = {a.name for a in domain.actions}
    object_names = {c.name for c in domain.constants} | {o.name for o in problem.objects}
    taken = type_names | predicate_names | function_names | action_names | object_names
    rename_predicates: dict[str, str] = {}
    for name in sorted(predicate_names):
        if (
            name in action_names
            or name in object_names
            or name in type_names
            or name in function_names
        ):
            rename_predicates[name] = _fresh(name, "p", taken)
    rename_types: dict[str, str] = {}
    for name in sorted(type_names):
        if name in object_names or name in action_names or name in function_names:
            rename_types[name] = _fresh(name, "t", taken)
    # what remains shared: an action with an object or function; an object with a function
    rename_actions: dict[str, str] = {}
    for name in sorted(action_names):
        if name in object_names or name in function_names:
            rename_actions[name] = _fresh(name, "a", taken)
    rename_objects: dict[str, str] = {}
    for name in sorted(object_names):
        if name in function_names:
            rename_objects[name] = _fresh(name, "o", taken)
    for kind, table in (
        ("predicate", rename_predicates),
        ("type", rename_types),
        ("action", rename_actions),
        ("object", rename_objects),
    ):
        for old, new in table.items():
            if any(f"{old!r} has the name of" in str(w) for w in warnings):
                continue  # the parser's warning at the name's position says it already
            warnings.append(
                Diagnostic(
                    f"{kind} {old!r} is called {new!r} in the planner's task (unified-planning "
                    "needs distinct names for types, predicates, functions, actions and "
                    "objects)",
                    domain.path,
                )
            )
    rewrite = _Rewrite(
        domain,
        problem,
        rename_predicates,
        rename_types,
        rename_actions,
        rename_objects,
        lambda base, suffix: _fresh(base, suffix, taken),
    )
    new_domain = rewrite.run_domain()
    new_problem = rewrite.run_problem()
    warnings.extend(rewrite.warnings)
    for key, lca in rewrite.compiled.items():
        warnings.append(
            Diagnostic(
                f"(either {' '.join(key)}) is given to the planner as its common supertype {lca!r}",
                domain.path,
            )
        )
    for copy, original in rewrite.split.items():
        warnings.append(
            Diagnostic(
                f"action {original!r} is given to the planner as {copy!r} (one copy per type "
                "of its either parameters)",
                domain.path,
            )
        )
    names = NameMap(
        actions=_frozen({**{v: k for k, v in rename_actions.items()}, **rewrite.split}),
        predicates=_frozen({v: k for k, v in rename_predicates.items()}),
        types=_frozen({v: k for k, v in rename_types.items()}),
        objects=_frozen({v: k for k, v in rename_objects.items()}),
    )
    return PlannerTask(
        write_domain(new_domain),
        write_problem(new_problem),
        names,
        tuple(warnings),
        new_domain,
        new_problem,
    )
