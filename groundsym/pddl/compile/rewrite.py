"""Rebuild a formula with its atoms, variables and function terms rewritten."""

from __future__ import annotations

from collections.abc import Callable

from groundsym.records import replace

from ..ast import (
    And,
    Atom,
    Exists,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Increase,
    Not,
    NumericExpression,
    Operation,
    Or,
    TypedName,
    When,
)


def map_formula(
    f: Formula,
    atom: Callable[[Atom], Atom],
    names: Callable[[TypedName], TypedName],
    numeric: Callable[[FunctionTerm], FunctionTerm],
) -> Formula:
    """Return f with atom applied to each atom, names to each bound variable, numeric to terms."""
    if isinstance(f, Atom):
        return atom(f)
    if isinstance(f, Not):
        return replace(f, arg=map_formula(f.arg, atom, names, numeric))
    if isinstance(f, And | Or):
        return replace(f, parts=tuple(map_formula(p, atom, names, numeric) for p in f.parts))
    if isinstance(f, Imply):
        return replace(
            f,
            condition=map_formula(f.condition, atom, names, numeric),
            consequence=map_formula(f.consequence, atom, names, numeric),
        )
    if isinstance(f, Exists | Forall):
        return replace(
            f,
            variables=tuple(names(v) for v in f.variables),
            body=map_formula(f.body, atom, names, numeric),
        )
    if isinstance(f, When):
        return replace(
            f,
            condition=map_formula(f.condition, atom, names, numeric),
            effect=map_formula(f.effect, atom, names, numeric),
        )
    if isinstance(f, Increase):
        return replace(f, target=numeric(f.target), value=map_numeric(f.value, numeric))
    return f


def map_numeric(
    e: NumericExpression, function: Callable[[FunctionTerm], FunctionTerm]
) -> NumericExpression:
    """Return e with function applied to each function term in it."""
    if isinstance(e, FunctionTerm):
        return function(e)
    if isinstance(e, Operation):
        return replace(e, args=tuple(map_numeric(x, function) for x in e.args))
    return e
