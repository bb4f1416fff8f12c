"""Extend a domain with learned location symbols, as typed constants; pure.

A symbol whose function is ``in`` becomes a constant of the domain's container type,
one whose function is ``on`` of its surface type, when the domain has them (see
:func:`groundsym.pddl.signature.spatial_signature`); otherwise of the location type.
No name is ever declared twice: a constant the domain already has is kept, and
:func:`drop_constant_objects` removes from a problem the objects the domain now
declares as constants.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from groundsym.errors import InputError
from groundsym.records import replace

from .ast import NAME_PATTERN, Atom, Domain, Problem, TypedName
from .signature import SpatialSignature, spatial_signature

if TYPE_CHECKING:
    from groundsym.region import Symbol


class ExtensionError(InputError):
    """A location symbol cannot be added to a domain (bad name, clash with a declared name)."""


def constant_type(signature: SpatialSignature, function: str) -> str:
    """Return the type a symbol of this function ("in" or "on") gets as a constant."""
    if function == "in" and signature.container_type is not None:
        return signature.container_type
    if function == "on" and signature.surface_type is not None:
        return signature.surface_type
    return signature.location_type


def extend_domain(
    domain: Domain,
    symbols: Iterable[Symbol],
    *,
    at: str = "at",
    signature: SpatialSignature | None = None,
) -> Domain:
    """Return a new domain with each symbol as a constant of its location type."""
    sig = signature if signature is not None else spatial_signature(domain, at)
    taken = {
        **{t: "type" for t in domain.type_names()},
        **{p.name: "predicate" for p in domain.predicates},
        **{f.name: "function" for f in domain.functions},
        **{a.name: "action" for a in domain.actions},
    }
    constants = list(domain.constants)
    declared = {c.name: c for c in constants}
    for symbol in symbols:
        name = str(symbol.name).lower()
        function = str(symbol.function)
        if NAME_PATTERN.fullmatch(name) is None:
            raise ExtensionError(
                f"location symbol {symbol.name!r} is not a legal PDDL name: expected letters, "
                "digits, '-' and '_' starting with a letter; rename the symbol"
            )
        if function not in ("in", "on"):
            raise ExtensionError(
                f"location symbol {name!r} has function {function!r}: expected 'in' or 'on'"
            )
        kind = constant_type(sig, function)
        if name in declared:
            have = declared[name].type
            if domain.is_subtype(have, sig.location_type):
                continue  # already a location constant: never declare a name twice
            raise ExtensionError(
                f"location symbol {name!r} clashes with the domain's constant {name!r} - "
                f"{have}, which is not a {sig.location_type}; rename the symbol"
            )
        if name in taken and taken[name] == "type":
            raise ExtensionError(
                f"location symbol {name!r} has the name of a type of domain {domain.name!r}; "
                "rename the symbol"
            )
        tn = TypedName(name, (kind,) if domain.has_typing else ())
        constants.append(tn)
        declared[name] = tn
    if len(constants) == len(domain.constants):
        return domain
    return replace(domain, constants=tuple(constants))


def location_facts(signature: SpatialSignature, symbols: Iterable[Symbol]) -> tuple[Atom, ...]:
    """Return the static facts a problem must state about the symbols, e.g. (openable fridge).

    Constants cannot carry facts in a domain, so where a domain tells places by a static
    predicate (the signature's ``location_predicate``, as ``(place ?y)`` in untyped
    domains) or containers by one (``container_predicate``, as ``(openable ?y)``), the
    problem states it for each symbol: every symbol is a place, "in" symbols containers.
    """
    facts: list[Atom] = []
    for s in symbols:
        name = str(s.name).lower()
        if signature.location_predicate is not None:
            facts.append(Atom(signature.location_predicate, (name,)))
        if signature.container_predicate is not None and s.function == "in":
            facts.append(Atom(signature.container_predicate, (name,)))
    return tuple(facts)


def drop_constant_objects(problem: Problem, domain: Domain) -> Problem:
    """Return problem without the objects that domain declares as constants."""
    constants = {c.name for c in domain.constants}
    kept = tuple(o for o in problem.objects if o.name not in constants)
    if len(kept) == len(problem.objects):
        return problem
    return replace(problem, objects=kept)
