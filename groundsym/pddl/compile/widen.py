"""Predicate types widened to the terms they are used with.

Fast Downward ignores predicate types; unified-planning checks them, so a predicate used
with terms of a wider type than declared gets the wider type (the same atoms hold).
"""

from __future__ import annotations

from collections.abc import Mapping

from groundsym.files import source_line
from groundsym.records import record, replace

from ..ast import (
    OBJECT,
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
    Predicate,
    Problem,
    TypedName,
    When,
)
from .hierarchy import TypeTree


@record
class Widened:
    """A domain whose predicates take every term they are used with, and what was widened."""

    domain: Domain
    warnings: tuple[Diagnostic, ...] = ()


def _uses(domain: Domain, problem: Problem) -> dict[str, list[set[str]]]:
    """The types of the terms each predicate's arguments are given, over both files."""
    declared = [*domain.constants, *problem.objects]
    object_types = {o.name: o.types for o in declared}
    uses: dict[str, list[set[str]]] = {
        x.name: [set() for _ in x.parameters] for x in domain.predicates
    }

    def visit(f: Formula | None, scope: Mapping[str, str]) -> None:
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
                    elif arg in object_types:
                        ts = object_types[arg]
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
                inner.update({v.name: v.type for v in node.variables})
                stack.append((node.body, inner))

    for a in domain.actions:
        scope = {x.name: x.type for x in a.parameters}
        visit(a.precondition, scope)
        visit(a.effect, scope)
    for e in problem.init:
        if isinstance(e, Atom | Not):
            visit(e, {})
    visit(problem.goal, {})
    return uses


def widen_predicates(domain: Domain, problem: Problem) -> Widened:
    """Return domain with each predicate's types widened to the terms problem and domain use.

    Expects no either types (see :func:`compile_either`); a parameter typed ``object``
    is given untyped.
    """
    tree = TypeTree.of(domain)
    uses = _uses(domain, problem)
    warnings: list[Diagnostic] = []
    predicates = []
    for pred in domain.predicates:
        params: list[TypedName] = []
        for x, used in zip(pred.parameters, uses[pred.name], strict=True):
            base = tree.common(x.types) if x.types else OBJECT
            wide = tree.common({base, *used})
            if wide != base:
                warnings.append(
                    Diagnostic(
                        f"predicate {pred.name!r} takes {x.name} - {wide} in the planner's "
                        f"task (declared {base}, used with wider terms)",
                        domain.path,
                        x.pos.line or None,
                        x.pos.column or None,
                        source_line(domain.source, x.pos.line),
                    )
                )
            params.append(replace(x, types=() if wide == OBJECT else (wide,)))
        predicates.append(Predicate(pred.name, tuple(params), pos=pred.pos))
    return Widened(replace(domain, predicates=tuple(predicates)), tuple(warnings))
