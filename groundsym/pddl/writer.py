"""Write the AST back as PDDL text that unified-planning and Fast Downward read.

The output is canonical: one section per kind in the order unified-planning requires
(``:constants`` before ``:predicates``), names grouped by type, one action part per
line. Parsing what :func:`write_domain` or :func:`write_problem` returns gives a tree
equal to the one written.
"""

from __future__ import annotations

from collections.abc import Sequence

from .ast import (
    And,
    Atom,
    Domain,
    Exists,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Increase,
    Not,
    Number,
    NumericExpression,
    NumericInit,
    Or,
    Problem,
    TypedName,
    When,
)


def _type(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else "(either " + " ".join(types) + ")"


def typed_groups(names: Sequence[TypedName]) -> list[str]:
    """Return names as ``a b - t`` groups, one string per run of names of the same type."""
    groups: list[tuple[tuple[str, ...], list[str]]] = []
    for n in names:
        if groups and groups[-1][0] == n.types:
            groups[-1][1].append(n.name)
        else:
            groups.append((n.types, [n.name]))
    out = []
    for i, (types, members) in enumerate(groups):
        text = " ".join(members)
        if types:
            text += " - " + _type(types)
        elif i + 1 < len(groups):
            # an untyped run before a typed one would take that type: say object
            text += " - object"
        out.append(text)
    return out


def typed_list(names: Sequence[TypedName]) -> str:
    """Return names as one PDDL typed list (``?x - item ?y - location``)."""
    return " ".join(typed_groups(names))


def write_numeric(expr: NumericExpression) -> str:
    """Return the PDDL text of a numeric expression."""
    if isinstance(expr, Number):
        return expr.value
    if isinstance(expr, FunctionTerm):
        return "(" + " ".join((expr.name, *expr.args)) + ")"
    return "(" + expr.op + " " + " ".join(write_numeric(a) for a in expr.args) + ")"


def write_formula(f: Formula) -> str:
    """Return the PDDL text of a formula (goal, precondition or effect) on one line."""
    if isinstance(f, Atom):
        return "(" + " ".join((f.predicate, *f.args)) + ")"
    if isinstance(f, Not):
        return "(not " + write_formula(f.arg) + ")"
    if isinstance(f, And):
        return "(and" + "".join(" " + write_formula(p) for p in f.parts) + ")"
    if isinstance(f, Or):
        return "(or" + "".join(" " + write_formula(p) for p in f.parts) + ")"
    if isinstance(f, Imply):
        return f"(imply {write_formula(f.condition)} {write_formula(f.consequence)})"
    if isinstance(f, Exists):
        return f"(exists ({typed_list(f.variables)}) {write_formula(f.body)})"
    if isinstance(f, Forall):
        return f"(forall ({typed_list(f.variables)}) {write_formula(f.body)})"
    if isinstance(f, When):
        return f"(when {write_formula(f.condition)} {write_formula(f.effect)})"
    if isinstance(f, Increase):
        return f"(increase {write_numeric(f.target)} {write_numeric(f.value)})"
    raise TypeError(f"expected a formula node, got {type(f).__name__}")


def _block(keyword: str, lines: Sequence[str], indent: str = "  ") -> list[str]:
    if not lines:
        return [f"{indent}({keyword})"]
    body = [f"{indent}  {ln}" for ln in lines]
    return [f"{indent}({keyword}", *body[:-1], body[-1] + ")"]


def _conjunction(f: Formula, indent: str) -> str:
    """A top-level and, one part per line; anything else on one line."""
    if isinstance(f, And) and len(f.parts) > 1:
        inner = ("\n" + indent + "  ").join(write_formula(p) for p in f.parts)
        return "(and\n" + indent + "  " + inner + ")"
    return write_formula(f)


def write_domain(domain: Domain) -> str:
    """Return the PDDL text of domain."""
    out = [f"(define (domain {domain.name})"]
    if domain.requirements:
        out.append("  (:requirements " + " ".join(domain.requirements) + ")")
    if domain.types:
        out += _block(":types", typed_groups(domain.types))
    if domain.constants:
        out += _block(":constants", typed_groups(domain.constants))
    if domain.predicates:
        out += _block(
            ":predicates",
            [
                "(" + " ".join((p.name, typed_list(p.parameters))).rstrip() + ")"
                for p in domain.predicates
            ],
        )
    if domain.functions:
        out += _block(
            ":functions",
            [
                "("
                + " ".join((f.name, typed_list(f.parameters))).rstrip()
                + ")"
                + (f" - {f.type}" if f.type else "")
                for f in domain.functions
            ],
        )
    for a in domain.actions:
        out.append(f"  (:action {a.name}")
        parts = [f"    :parameters ({typed_list(a.parameters)})"]
        if a.precondition is not None:
            parts.append("    :precondition " + _conjunction(a.precondition, "      "))
        if a.effect is not None:
            parts.append("    :effect " + _conjunction(a.effect, "      "))
        parts[-1] += ")"
        out += parts
    for d in domain.derived:
        head = "(" + " ".join((d.head.name, typed_list(d.head.parameters))).rstrip() + ")"
        out.append(f"  (:derived {head}")
        out.append("    " + _conjunction(d.body, "    ") + ")")
    out[-1] += ")"
    return "\n".join(out) + "\n"


def write_problem(problem: Problem) -> str:
    """Return the PDDL text of problem."""
    out = [f"(define (problem {problem.name})", f"  (:domain {problem.domain_name})"]
    if problem.requirements:
        out.append("  (:requirements " + " ".join(problem.requirements) + ")")
    out += _block(":objects", typed_groups(problem.objects))
    init = []
    for e in problem.init:
        if isinstance(e, NumericInit):
            init.append(f"(= {write_numeric(e.target)} {e.value.value})")
        else:
            init.append(write_formula(e))
    out += _block(":init", init)
    if problem.goal is not None:
        out.append("  (:goal " + _conjunction(problem.goal, "    ") + ")")
    if problem.metric is not None:
        m = problem.metric
        out.append(f"  (:metric {m.direction} {write_numeric(m.expression)})")
    out[-1] += ")"
    return "\n".join(out) + "\n"
