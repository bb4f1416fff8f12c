"""Each predicate, action, constant and object given to the planner once.

The checks allow a declaration to be repeated only the same way, so the first one says
all; an object that re-declares a domain constant is the constant, and is dropped. A
parameter name given twice in a predicate (``(in ?obj ?obj)``, which Fast Downward
reads) is given once, the second one renamed: a predicate's parameter names say nothing
but its arity and types.
"""

from __future__ import annotations

from collections.abc import Iterable

from groundsym.records import replace

from ..ast import Action, Domain, Predicate, Problem, TypedName

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import TypeVar

    _Named = TypeVar("_Named", TypedName, Predicate, Action)


def first_of_each(nodes: Iterable[_Named]) -> tuple[_Named, ...]:
    """Return the nodes with a name not seen before, in order."""
    seen: set[str] = set()
    out = []
    for n in nodes:
        if n.name not in seen:
            seen.add(n.name)
            out.append(n)
    return tuple(out)


def _distinct_parameters(p: Predicate) -> Predicate:
    """Return p with each parameter name given once (later repeats renamed ?x-2, ?x-3, ...)."""
    names = [x.name for x in p.parameters]
    if len(set(names)) == len(names):
        return p
    taken = set(names)
    seen: set[str] = set()
    parameters = []
    for x in p.parameters:
        if x.name in seen:
            count = 2
            while f"{x.name}-{count}" in taken:
                count += 1
            x = replace(x, name=f"{x.name}-{count}")
            taken.add(x.name)
        seen.add(x.name)
        parameters.append(x)
    return replace(p, parameters=tuple(parameters))


def drop_repeats(domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
    """Return domain and problem with repeated declarations and re-declared constants dropped."""
    constants = {c.name for c in domain.constants}
    new_domain = replace(
        domain,
        constants=first_of_each(domain.constants),
        predicates=tuple(_distinct_parameters(p) for p in first_of_each(domain.predicates)),
        actions=first_of_each(domain.actions),
    )
    objects = tuple(o for o in first_of_each(problem.objects) if o.name not in constants)
    return new_domain, replace(problem, objects=objects)
