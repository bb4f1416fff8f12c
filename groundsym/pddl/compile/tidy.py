"""What the planner needs no more of, dropped.

Requirements Fast Downward does not know, a type's self-reference and repeated entries
(a type listed as a subtype of itself is declared once, without it), negative initial
facts (the closed world assumption says so already) and the parser's warnings.
"""

from __future__ import annotations

from groundsym.records import replace

from ..ast import Atom, Domain, Not, NumericInit, Problem, TypedName
from ..checks import PLANNER_REQUIREMENTS


def _types(domain: Domain) -> tuple[TypedName, ...]:
    types: list[TypedName] = []
    index: dict[str, int] = {}
    for t in domain.types:
        parent = tuple(p for p in t.types if p != t.name)
        entry = TypedName(t.name, parent, pos=t.pos)
        if t.name in index:
            if parent:  # a real parent beats a self-reference or no parent
                types[index[t.name]] = entry
            continue
        index[t.name] = len(types)
        types.append(entry)
    return tuple(types)


def tidy(domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
    """Return domain and problem without what the planner needs no more of."""
    new_domain = replace(
        domain,
        requirements=tuple(r for r in domain.requirements if r in PLANNER_REQUIREMENTS),
        types=_types(domain),
        warnings=(),
    )
    init: tuple[Atom | NumericInit, ...] = tuple(e for e in problem.init if not isinstance(e, Not))
    new_problem = replace(
        problem,
        requirements=tuple(r for r in problem.requirements if r in PLANNER_REQUIREMENTS),
        init=init,
        warnings=(),
    )
    return new_domain, new_problem
