"""Semantic checks of parsed domains and problems.

Each error is a :class:`groundsym.errors.SemanticError` at ``file:line:col`` with the
offending line and a caret. What Fast Downward accepts although PDDL's letter says
otherwise (a type listed as a subtype of itself, a parameter name repeated in a
predicate, names that unified-planning cannot take together) is accepted with a
:class:`groundsym.pddl.ast.Diagnostic` in the tree's ``warnings``, and so is ``?c -type``
(no space after the dash), which Fast Downward refuses as written; what it refuses (a
type named ``number``, an object re-declaring a domain constant) is an error here too.
Numbers beyond action costs are refused as :mod:`groundsym.pddl.fragment` says.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping

from groundsym.errors import SemanticError, unknown_message
from groundsym.records import replace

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
    effect_literals,
    is_variable,
    walk,
)
from .fragment import declared, refusal


class _Context:
    """The file being checked: its path and lines, and the warnings found so far."""

    def __init__(self, path: str | None, source: str | None) -> None:
        self.path = path
        self._source = source
        self._lines: list[str] | None = None
        self.warnings: list[Diagnostic] = []

    def line(self, number: int) -> str | None:
        if self._source is None or number <= 0:
            return None
        if self._lines is None:
            self._lines = self._source.splitlines()
        return self._lines[number - 1] if number <= len(self._lines) else None

    def error(self, message: str, pos: Position) -> SemanticError:
        if pos.line <= 0:
            return SemanticError(message, self.path)
        return SemanticError(message, self.path, pos.line, pos.column, self.line(pos.line))

    def warn(self, message: str, pos: Position) -> None:
        if pos.line <= 0:
            self.warnings.append(Diagnostic(message, self.path))
        else:
            self.warnings.append(
                Diagnostic(message, self.path, pos.line, pos.column, self.line(pos.line))
            )


def _ancestors(parents: Mapping[str, tuple[str, ...]], t: str) -> frozenset[str]:
    out = {t, OBJECT}
    frontier = list(parents.get(t, ()))
    while frontier:
        p = frontier.pop()
        if p not in out:
            out.add(p)
            frontier.extend(parents.get(p, ()))
    return frozenset(out)


class _Types:
    """The type hierarchy of a domain, with each type's ancestors precomputed."""

    def __init__(self, domain: Domain) -> None:
        self.declared = frozenset(domain.type_names())
        parents = domain.type_parents()
        self.ancestors = {t: _ancestors(parents, t) for t in self.declared}
        self.typed = domain.has_typing

    def compatible(self, actual: tuple[str, ...], wanted: tuple[str, ...]) -> bool:
        """True when some type of actual is wanted or a subtype of one of wanted's types."""
        if not wanted or OBJECT in wanted:
            return True
        for a in actual or (OBJECT,):
            anc = self.ancestors.get(a, frozenset((a, OBJECT)))
            if any(w in anc for w in wanted):
                return True
        return False


def _show_types(types: tuple[str, ...]) -> str:
    if not types:
        return OBJECT
    if len(types) == 1:
        return types[0]
    return "(either " + " ".join(types) + ")"


def _check_types_of(ctx: _Context, types: _Types, names: Iterable[TypedName], what: str) -> None:
    for n in names:
        for t in n.types:
            if t not in types.declared:
                raise ctx.error(
                    unknown_message("type", t, types.declared)
                    + f" (the type of {what.format(name=repr(n.name))}; declare it under :types)",
                    n.pos,
                )


def _no_duplicates(
    ctx: _Context,
    names: Iterable[TypedName],
    what: str,
    where: str = "",
    tolerate_same: bool = False,
) -> None:
    seen: dict[str, TypedName] = {}
    for n in names:
        first = seen.get(n.name)
        if first is None:
            seen[n.name] = n
            continue
        first_at = f" (first at line {first.pos.line})" if first.pos.line else ""
        if tolerate_same and first == n:
            ctx.warn(f"{what} {n.name!r} is declared twice{first_at}; read once", n.pos)
            continue
        raise ctx.error(f"duplicate {what} {n.name!r}{where}{first_at}: declare it once", n.pos)


def _repeated_parameters(ctx: _Context, p: Predicate) -> None:
    """Warn (Fast Downward reads it) about a parameter name given twice in a predicate."""
    seen: set[str] = set()
    for x in p.parameters:
        if x.name in seen:
            ctx.warn(
                f"parameter {x.name!r} is given twice in predicate {p.name!r}; read as two "
                "parameters (the planner gets the second one renamed)",
                x.pos,
            )
        seen.add(x.name)


def _variables_only(ctx: _Context, names: Iterable[TypedName], where: str) -> None:
    for n in names:
        if not is_variable(n.name):
            raise ctx.error(f"expected a ?variable in {where}, got {n.name!r}", n.pos)


def _names_only(ctx: _Context, names: Iterable[TypedName], where: str) -> None:
    for n in names:
        if is_variable(n.name):
            raise ctx.error(f"expected a name in {where}, got variable {n.name!r}", n.pos)


_GLUED_DASH = re.compile(r"\s*-([a-z_(][a-z0-9_\-]*)", re.IGNORECASE)


def _glued_dashes(ctx: _Context, names: Iterable[TypedName]) -> None:
    """Warn about ``?c -compressor``: a type marker without a space after its dash."""
    for n in names:
        if not n.types or n.pos.line <= 0:
            continue
        line = ctx.line(n.pos.line)
        if line is None:
            continue
        glued = _GLUED_DASH.match(line, n.pos.column - 1 + len(n.name))
        if glued is not None:
            ctx.warn(
                f"'-{glued.group(1)}' has no space after the dash: read as "
                f"'- {glued.group(1)}' (Fast Downward refuses it as written; the planner "
                "gets it with the space)",
                Position(n.pos.line, glued.start(1)),
            )


def _check_type_section(ctx: _Context, domain: Domain) -> None:
    _names_only(ctx, domain.types, ":types")
    parent_of: dict[str, TypedName] = {}
    for t in domain.types:
        if t.name == "number":
            raise ctx.error(
                "type 'number' is reserved for the values of functions and cannot be "
                "declared (Fast Downward refuses it): rename the type",
                t.pos,
            )
        if t.is_either:
            raise ctx.error(
                f"type {t.name!r} has parent {_show_types(t.types)}: expected a single parent type",
                t.pos,
            )
        if t.name == OBJECT:
            if t.types and t.types != (OBJECT,):
                raise ctx.error(f"type 'object' is the root and cannot have parent {t.type}", t.pos)
            continue
        if t.types and t.types[0] == t.name:
            ctx.warn(
                f"type {t.name!r} is listed as a subtype of itself; read as a type of its own "
                "(the planner gets it without the self-reference)",
                t.pos,
            )
        first = parent_of.get(t.name)
        if first is not None:
            old = first.type if first.types and first.types[0] != first.name else OBJECT
            new = t.type if t.types and t.types[0] != t.name else OBJECT
            if old != new and OBJECT not in (old, new):
                raise ctx.error(
                    f"type {t.name!r} is declared again with parent {new} (line "
                    f"{first.pos.line} says {old}): declare each type once",
                    t.pos,
                )
            if old == new:
                ctx.warn(f"type {t.name!r} is declared twice", t.pos)
        if first is None or (first.types and first.types[0] == first.name):
            parent_of[t.name] = t
    # cycles longer than a self-reference
    parents = domain.type_parents()
    for t in parent_of.values():
        seen: set[str] = set()
        cur = t.name
        while True:
            ps = parents.get(cur, ())
            if not ps or ps[0] == OBJECT:
                break
            cur = ps[0]
            if cur == t.name:
                raise ctx.error(
                    f"type {t.name!r} is its own ancestor: the type hierarchy has a cycle",
                    t.pos,
                )
            if cur in seen:
                break
            seen.add(cur)


class _Scope:
    """What a formula may name: predicates, functions, objects and bound variables."""

    def __init__(
        self,
        ctx: _Context,
        types: _Types,
        predicates: Mapping[str, tuple[TypedName, ...]],
        functions: Mapping[str, tuple[TypedName, ...]],
        objects: Mapping[str, tuple[str, ...]],
        where: str,
        strict_variables: bool = False,
    ) -> None:
        self.ctx = ctx
        self.types = types
        self.predicates = predicates
        self.functions = functions
        self.objects = objects
        self.where = where
        self.strict_variables = strict_variables

    def term_types(
        self, term: str, pos: Position, variables: Mapping[str, tuple[str, ...]]
    ) -> tuple[str, ...]:
        if is_variable(term):
            if term not in variables:
                bound = ", ".join(sorted(variables)) or "none"
                raise self.ctx.error(
                    f"unbound variable {term!r} in {self.where} (bound here: {bound}): add it "
                    "to :parameters or quantify it with forall/exists",
                    pos,
                )
            return variables[term]
        if term not in self.objects:
            raise self.ctx.error(
                unknown_message("object or constant", term, self.objects)
                + f" (in {self.where}; declare it under "
                + (
                    ":objects or the domain's :constants)"
                    if self.strict_variables
                    else ":constants)"
                ),
                pos,
            )
        return self.objects[term]

    def atom(self, atom: Atom, variables: Mapping[str, tuple[str, ...]]) -> None:
        if atom.predicate == "=":
            for i, a in enumerate(atom.args):
                self.term_types(a, atom.position_of(i), variables)
            return
        params = self.predicates.get(atom.predicate)
        if params is None:
            raise self.ctx.error(
                unknown_message("predicate", atom.predicate, self.predicates)
                + f" (in {self.where}; declare it under :predicates)",
                atom.pos,
            )
        if len(params) != len(atom.args):
            raise self.ctx.error(
                f"predicate {atom.predicate!r} takes {len(params)} argument"
                f"{'' if len(params) == 1 else 's'} "
                f"({' '.join(p.name + ' - ' + _show_types(p.types) for p in params) or 'none'})"
                f", got {len(atom.args)} in {self.where}",
                atom.pos,
            )
        for i, (a, p) in enumerate(zip(atom.args, params, strict=True)):
            actual = self.term_types(a, atom.position_of(i), variables)
            if not self.types.typed or self.types.compatible(actual, p.types):
                continue
            message = (
                f"argument {i + 1} of {atom.predicate!r} must be of type "
                f"{_show_types(p.types)}; {a!r} is of type {_show_types(actual)} "
                f"(in {self.where})"
            )
            if not is_variable(a) or self.strict_variables:
                raise self.ctx.error(message, atom.position_of(i))
            if not self.types.compatible(p.types, actual):
                # a variable of a wider type is common and sound (the atom holds only for
                # the narrower objects); one of a disjoint type can never make it hold
                self.ctx.warn(message + ", so the atom can never hold", atom.position_of(i))

    def bind(
        self, names: tuple[TypedName, ...], variables: Mapping[str, tuple[str, ...]]
    ) -> dict[str, tuple[str, ...]]:
        _check_types_of(self.ctx, self.types, names, "{name} in " + self.where)
        _no_duplicates(self.ctx, names, "variable", f" in {self.where}")
        inner = dict(variables)
        for n in names:
            if not is_variable(n.name):
                raise self.ctx.error(f"expected a ?variable in {self.where}, got {n.name!r}", n.pos)
            inner[n.name] = n.types
        return inner

    def numeric(self, expr: NumericExpression, variables: Mapping[str, tuple[str, ...]]) -> None:
        if isinstance(expr, FunctionTerm):
            params = self.functions.get(expr.name)
            if params is None:
                raise self.ctx.error(
                    unknown_message("function", expr.name, self.functions)
                    + f" (in {self.where}; declare it under :functions)",
                    expr.pos,
                )
            if len(params) != len(expr.args):
                raise self.ctx.error(
                    f"function {expr.name!r} takes {len(params)} arguments, got "
                    f"{len(expr.args)} in {self.where}",
                    expr.pos,
                )
            for term in expr.args:
                self.term_types(term, expr.pos, variables)
        elif isinstance(expr, Operation):
            for arg in expr.args:
                self.numeric(arg, variables)

    def formula(self, f: Formula, variables: Mapping[str, tuple[str, ...]]) -> None:
        if isinstance(f, Atom):
            self.atom(f, variables)
        elif isinstance(f, And | Or):
            for p in f.parts:
                self.formula(p, variables)
        elif isinstance(f, Not):
            self.formula(f.arg, variables)
        elif isinstance(f, Imply):
            self.formula(f.condition, variables)
            self.formula(f.consequence, variables)
        elif isinstance(f, Exists | Forall):
            self.formula(f.body, self.bind(f.variables, variables))
        elif isinstance(f, When):
            self.formula(f.condition, variables)
            self.formula(f.effect, variables)
        elif isinstance(f, Increase):
            self.numeric(f.target, variables)
            self.numeric(f.value, variables)


def _objects_of(domain: Domain) -> dict[str, tuple[str, ...]]:
    return {c.name: c.types for c in domain.constants}


def _namespace_warnings(
    ctx: _Context, domain: Domain, objects: Iterable[TypedName], actions: bool = True
) -> None:
    """Warn about names unified-planning cannot take together (Fast Downward can)."""
    predicates = {p.name for p in domain.predicates} | {f.name for f in domain.functions}
    types = set(domain.type_names()) - {OBJECT}
    for a in domain.actions if actions else ():
        if a.name in predicates:
            ctx.warn(
                f"action {a.name!r} has the name of a predicate, which unified-planning "
                "refuses; the planner gets the predicate renamed",
                a.pos,
            )
    for o in objects:
        if o.name in types:
            ctx.warn(
                f"object {o.name!r} has the name of a type, which unified-planning refuses; "
                "the planner gets the type renamed",
                o.pos,
            )


#: The requirements Fast Downward's translator takes (it stops at any other).
PLANNER_REQUIREMENTS = (
    ":strips",
    ":adl",
    ":typing",
    ":negation",
    ":equality",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":derived-predicates",
    ":action-costs",
)
#: Every requirement of PDDL 3.1 (and the ones before it).
PDDL_REQUIREMENTS = (
    *PLANNER_REQUIREMENTS,
    ":fluents",
    ":numeric-fluents",
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":preferences",
    ":constraints",
    ":domain-axioms",
    ":safety-constraints",
    ":open-world",
    ":true-negation",
    ":expression-evaluation",
    ":ucpop",
)


def _requirement_warnings(
    ctx: _Context, requirements: Iterable[str], source: str | None, start: Position
) -> None:
    at = {r: Position(line, column) for r, line, column in reversed(list(declared(source or "")))}
    for r in requirements:
        if r in PLANNER_REQUIREMENTS:
            continue
        pos = at.get(r, start)
        if r in PDDL_REQUIREMENTS:
            ctx.warn(
                f"requirement {r!r} is not one Fast Downward takes; the planner gets the "
                "task without it",
                pos,
            )
        else:
            ctx.warn(
                unknown_message("requirement", r, PDDL_REQUIREMENTS) + " (ignored)",
                pos,
            )


_DOMAIN_ORDER = (":requirements", ":types", ":constants", ":predicates", ":functions")
_PROBLEM_ORDER = (":domain", ":requirements", ":objects", ":init", ":goal", ":metric")


def _order_warnings(
    ctx: _Context, sections: Iterable[tuple[str, Position]], order: tuple[str, ...]
) -> None:
    """Warn (as Fast Downward does) about sections out of PDDL's order or written twice."""
    rank = {name: i for i, name in enumerate(order)}
    seen: dict[str, Position] = {}
    latest: tuple[int, str] = (-1, "")
    for name, pos in sections:
        if name in seen and name in rank and name != ":requirements":
            ctx.warn(
                f"a second {name} section (the first at line {seen[name].line}); read as one",
                pos,
            )
        seen.setdefault(name, pos)
        r = rank.get(name, len(order))
        if r < latest[0]:
            ctx.warn(
                f"{name} comes after {latest[1]}; PDDL's order is "
                + ", ".join(order)
                + (", then the actions" if order is _DOMAIN_ORDER else "")
                + " (read anyway; the planner gets them in that order)",
                pos,
            )
        elif r > latest[0]:
            latest = (r, name)


def check_domain(domain: Domain) -> Domain:
    """Return domain with its warnings, or raise SemanticError at the first error."""
    ctx = _Context(domain.path, domain.source)
    _check_type_section(ctx, domain)
    types = _Types(domain)
    _names_only(ctx, domain.constants, ":constants")
    _check_types_of(ctx, types, domain.constants, "constant {name}")
    _glued_dashes(
        ctx,
        (
            *domain.types,
            *domain.constants,
            *(x for p in domain.predicates for x in p.parameters),
            *(x for f in domain.functions for x in f.parameters),
            *(x for a in domain.actions for x in a.parameters),
        ),
    )
    _no_duplicates(ctx, domain.constants, "constant", tolerate_same=True)
    predicates: dict[str, tuple[TypedName, ...]] = {}
    first_of: dict[str, Predicate] = {}
    for p in domain.predicates:
        if p.name in predicates:
            first = first_of[p.name]
            if first == p:
                ctx.warn(
                    f"predicate {p.name!r} is declared twice (first at line {first.pos.line}); "
                    "read once",
                    p.pos,
                )
                continue
            raise ctx.error(
                f"duplicate predicate {p.name!r} (first at line {first.pos.line}, with other "
                "parameters): declare it once",
                p.pos,
            )
        first_of[p.name] = p
        _variables_only(ctx, p.parameters, f"predicate {p.name!r}")
        _check_types_of(ctx, types, p.parameters, "{name} in predicate " + repr(p.name))
        _repeated_parameters(ctx, p)
        predicates[p.name] = p.parameters
    functions: dict[str, tuple[TypedName, ...]] = {}
    for f in domain.functions:
        if f.name in functions:
            raise ctx.error(f"duplicate function {f.name!r}: declare it once", f.pos)
        if f.type not in (None, "number"):
            close = difflib.get_close_matches(f.type, ["number"], n=1)
            raise ctx.error(
                f"function {f.name!r} has type {f.type!r}: expected 'number' (functions "
                "of other types are not supported)"
                + (f". Did you mean {close[0]!r}?" if close else ""),
                f.pos,
            )
        _variables_only(ctx, f.parameters, f"function {f.name!r}")
        _check_types_of(ctx, types, f.parameters, "{name} in function " + repr(f.name))
        functions[f.name] = f.parameters
    objects = _objects_of(domain)
    derived_names = {d.head.name for d in domain.derived}
    seen_actions: dict[str, Action] = {}
    for a in domain.actions:
        if a.effect is None:
            # Fast Downward's reader asks for an :effect (the PDDL grammar does too).
            raise ctx.error(
                f"action {a.name!r} has no :effect; give it one (':effect (and)' for none)",
                a.pos,
            )
        if a.name in seen_actions:
            if seen_actions[a.name] == a:
                ctx.warn(
                    f"action {a.name!r} is written twice, the same way (first at line "
                    f"{seen_actions[a.name].pos.line}); read once",
                    a.pos,
                )
                continue
            raise ctx.error(
                f"duplicate action {a.name!r} (first at line {seen_actions[a.name].pos.line}): "
                "give each action its own name",
                a.pos,
            )
        seen_actions[a.name] = a
        scope = _Scope(ctx, types, predicates, functions, objects, f"action {a.name!r}")
        variables = scope.bind(a.parameters, {})
        if a.precondition is not None:
            scope.formula(a.precondition, variables)
        if a.effect is not None:
            scope.formula(a.effect, variables)
            for node in walk(a.effect):
                if isinstance(node, Increase) and node.target.name != "total-cost":
                    raise refusal(
                        ":numeric-fluents",
                        node.pos.line,
                        node.pos.column,
                        domain.source or "",
                        domain.path,
                        construct="increase",
                    )
            for _, atom in effect_literals(a.effect):
                if atom.predicate in derived_names:
                    raise ctx.error(
                        f"action {a.name!r} changes derived predicate {atom.predicate!r}: a "
                        "derived predicate follows from its definition alone; change what "
                        "it is derived from",
                        atom.pos,
                    )
    for d in domain.derived:
        where = f"derived predicate {d.head.name!r}"
        declared = predicates.get(d.head.name)
        if declared is None:
            raise ctx.error(
                unknown_message("predicate", d.head.name, predicates)
                + f" ({where}; declare it under :predicates too)",
                d.head.pos,
            )
        if len(declared) != len(d.head.parameters):
            raise ctx.error(
                f"derived predicate {d.head.name!r} has {len(d.head.parameters)} parameters; "
                f"its declaration has {len(declared)}",
                d.head.pos,
            )
        scope = _Scope(ctx, types, predicates, functions, objects, where)
        scope.formula(d.body, scope.bind(d.head.parameters, {}))
    _namespace_warnings(ctx, domain, domain.constants)
    _requirement_warnings(ctx, domain.requirements, domain.source, domain.pos)
    _order_warnings(ctx, domain.sections, _DOMAIN_ORDER)
    if not ctx.warnings:
        return domain
    return replace(domain, warnings=(*domain.warnings, *ctx.warnings))


def check_problem(problem: Problem, domain: Domain | None = None) -> Problem:
    """Return problem with its warnings (checked against domain when given), or raise."""
    ctx = _Context(problem.path, problem.source)
    if problem.goal is None:
        raise ctx.error(
            f"problem {problem.name!r} has no :goal: expected (:goal FORMULA) after its :init "
            "(the planner needs a goal to plan for)",
            problem.pos,
        )
    _order_warnings(ctx, problem.sections, _PROBLEM_ORDER)
    _names_only(ctx, problem.objects, ":objects")
    _no_duplicates(ctx, problem.objects, "object", tolerate_same=True)
    _glued_dashes(ctx, problem.objects)
    if domain is None:
        if not ctx.warnings:
            return problem
        return replace(problem, warnings=(*problem.warnings, *ctx.warnings))
    if problem.domain_name != domain.name:
        given = f" ({domain.path})" if domain.path else ""
        raise ctx.error(
            f"problem {problem.name!r} is for domain {problem.domain_name!r}, but the domain "
            f"given is {domain.name!r}{given}: give the domain file this problem was written for",
            problem.domain_pos,
        )
    types = _Types(domain)
    _check_types_of(ctx, types, problem.objects, "object {name}")
    objects = _objects_of(domain)
    for o in problem.objects:
        const = domain.constant(o.name)
        if const is not None:
            raise ctx.error(
                f"object {o.name!r} - {_show_types(o.types)} re-declares the domain's "
                f"constant {o.name!r} - {_show_types(const.types)}: remove it from :objects "
                "(Fast Downward refuses a name declared twice)",
                o.pos,
            )
        objects[o.name] = o.types
    predicates = {p.name: p.parameters for p in domain.predicates}
    functions = {f.name: f.parameters for f in domain.functions}
    scope = _Scope(ctx, types, predicates, functions, objects, ":init", strict_variables=True)
    derived = {d.head.name for d in domain.derived}
    for e in problem.init:
        if isinstance(e, NumericInit):
            scope.numeric(e.target, {})
            continue
        atom = e.arg if isinstance(e, Not) else e
        if not isinstance(atom, Atom):  # pragma: no cover - the grammar allows only these
            continue
        if atom.predicate in derived:
            raise ctx.error(
                f"{atom.predicate!r} is a derived predicate: it cannot be stated in :init",
                atom.pos,
            )
        scope.atom(atom, {})
    if problem.goal is not None:
        scope.where = ":goal"
        scope.formula(problem.goal, {})
    if problem.metric is not None:
        scope.where = ":metric"
        scope.numeric(problem.metric.expression, {})
    _namespace_warnings(ctx, domain, problem.objects, actions=False)
    _requirement_warnings(ctx, problem.requirements, problem.source, problem.pos)
    if not ctx.warnings:
        return problem
    return replace(problem, warnings=(*problem.warnings, *ctx.warnings))
