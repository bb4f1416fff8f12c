"""Derived predicates inlined where they are used (unified-planning takes no ``:derived``).

Sound when they are not recursive: a derived atom holds exactly when its definition does,
and no action changes one. Recursive ones are refused, as unified-planning cannot plan
with them; the direct backend gives them to Fast Downward as they are.
"""

from __future__ import annotations

from collections.abc import Mapping

from groundsym.records import replace

from ..ast import (
    And,
    Atom,
    Diagnostic,
    Domain,
    Exists,
    Forall,
    Formula,
    Imply,
    Not,
    Or,
    Problem,
    When,
    walk,
)
from .unsupported import refuse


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
                raise refuse(
                    self.domain,
                    f"derived predicate {name!r} is recursive ({cycle}): unified-planning "
                    "cannot plan with it and it cannot be inlined; plan with the direct "
                    "backend, which gives it to Fast Downward as it is",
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


def inlined_warning(domain: Domain) -> Diagnostic:
    """Return the warning that domain's derived predicates are inlined for the planner."""
    derived = sorted({d.head.name for d in domain.derived})
    shown = ", ".join(repr(n) for n in derived[:_SHOWN])
    if len(derived) > _SHOWN:
        shown = f"{len(derived)} derived predicates ({shown}, and {len(derived) - _SHOWN} more)"
    else:
        shown = "derived predicate" + ("s " if len(derived) > 1 else " ") + shown
    return Diagnostic(
        shown + " inlined into the preconditions and goal that use them (unified-planning "
        "takes no :derived)",
        domain.path,
    )


# How many derived predicates the inlining warning names; it counts the rest.
_SHOWN = 5
