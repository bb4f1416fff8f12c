"""The spatial signature of a domain: where things are, and how they are put there.

The spatial predicate (``at`` unless the domain calls it something else, such as
``item-at``) relates an item to a location; the location type is the type of its
second argument. Putdown-like actions take a parameter of the location type (or a
subtype) and add the spatial predicate with it. Where the domain tells containers
from surfaces, by a subtype of the location type that a door predicate (``open``)
ranges over, or by a static marker predicate (``openable``), the signature says so.
"""

from __future__ import annotations

from groundsym.errors import SemanticError, unknown_message
from groundsym.files import source_line
from groundsym.records import record

from .ast import (
    OBJECT,
    And,
    Atom,
    Domain,
    Exists,
    Forall,
    Formula,
    Imply,
    Not,
    Or,
    Predicate,
    effect_literals,
    walk,
)

_CONTAINER_WORDS = ("container", "receptacle", "box", "openable", "cabinet")
_SURFACE_WORDS = ("surface", "furniture", "support", "table", "counter", "shelf")


class SignatureError(SemanticError):
    """A domain has no spatial predicate or location type in the shape expected."""


@record
class SpatialSignature:
    """What a domain says about space (names as in the domain)."""

    predicate: str
    item_type: str
    location_type: str
    putdown_actions: tuple[str, ...]
    pickup_actions: tuple[str, ...] = ()
    container_type: str | None = None
    surface_type: str | None = None
    open_predicate: str | None = None
    container_predicate: str | None = None
    location_predicate: str | None = None

    def describe(self) -> str:
        """Return a few lines saying what was found."""
        lines = [
            f"spatial predicate: ({self.predicate} ?x - {self.item_type} "
            f"?y - {self.location_type})",
            f"location type: {self.location_type}",
            "putdown actions: " + (", ".join(self.putdown_actions) or "none"),
            "pickup actions: " + (", ".join(self.pickup_actions) or "none"),
            f"containers: {self.container_type or '-'} (type), "
            f"surfaces: {self.surface_type or '-'} (type)",
            f"door predicate: {self.open_predicate or '-'}, "
            f"container marker: {self.container_predicate or '-'}, "
            f"location marker: {self.location_predicate or '-'}",
        ]
        return "\n".join(lines)


def _error(domain: Domain, message: str, line: int = 0, column: int = 0) -> SignatureError:
    quoted = source_line(domain.source, line)
    return SignatureError(message, domain.path, line or None, column or None, quoted)


def _toggled(domain: Domain) -> tuple[set[str], set[str]]:
    added: set[str] = set()
    deleted: set[str] = set()
    for a in domain.actions:
        for positive, atom in effect_literals(a.effect):
            (added if positive else deleted).add(atom.predicate)
    return added, deleted


def _in_preconditions(domain: Domain) -> set[str]:
    used: set[str] = set()
    for a in domain.actions:
        for node in walk(a.precondition):
            if isinstance(node, Atom):
                used.add(node.predicate)
            elif isinstance(node, Not) and isinstance(node.arg, Atom):
                used.add(node.arg.predicate)
    return used


def _positive_atoms(f: Formula | None) -> list[Atom]:
    """The atoms of f that it asks to hold (not under an odd number of negations)."""
    out: list[Atom] = []
    stack: list[tuple[Formula, bool]] = [] if f is None else [(f, True)]
    while stack:
        node, positive = stack.pop()
        if isinstance(node, Atom):
            if positive:
                out.append(node)
        elif isinstance(node, Not):
            stack.append((node.arg, not positive))
        elif isinstance(node, And | Or):
            stack.extend((p, positive) for p in node.parts)
        elif isinstance(node, Imply):
            stack.extend(((node.condition, not positive), (node.consequence, positive)))
        elif isinstance(node, Exists | Forall):
            stack.append((node.body, positive))
    return out


def _unary_over(domain: Domain, location_type: str) -> list[Predicate]:
    return [
        p
        for p in domain.predicates
        if p.arity == 1 and domain.is_subtype(p.parameters[0].type, location_type)
    ]


def spatial_signature(domain: Domain, at: str = "at") -> SpatialSignature:
    """Return the spatial signature of domain, or raise SignatureError saying what is missing."""
    pred = domain.predicate(at)
    if pred is None:
        binary = sorted(p.name for p in domain.predicates if p.arity >= 2)
        raise _error(
            domain,
            unknown_message("spatial predicate", at, binary)
            + " (name the domain's spatial predicate)",
            domain.pos.line,
            domain.pos.column,
        )
    if pred.arity < 2:
        raise _error(
            domain,
            f"spatial predicate {at!r} takes {pred.arity} argument(s): expected "
            f"({at} ITEM LOCATION); name another spatial predicate",
            pred.pos.line,
            pred.pos.column,
        )
    location = pred.parameters[1]
    if location.is_either:
        raise _error(
            domain,
            f"the location argument of {at!r} has type (either {' '.join(location.types)}): "
            "expected a single location type",
            location.pos.line,
            location.pos.column,
        )
    location_type = location.type
    item_type = pred.parameters[0].type
    putdown: list[str] = []
    pickup: list[str] = []
    place_params: dict[str, set[str]] = {}
    for a in domain.actions:
        places = {
            p.name
            for p in a.parameters
            if not p.is_either and domain.is_subtype(p.type, location_type)
        }
        adds = deletes = False
        for positive, atom in effect_literals(a.effect):
            if atom.predicate == at and len(atom.args) >= 2 and atom.args[1] in places:
                if positive:
                    adds = True
                else:
                    deletes = True
        if adds:
            putdown.append(a.name)
            place_params[a.name] = {
                atom.args[1]
                for positive, atom in effect_literals(a.effect)
                if positive and atom.predicate == at and len(atom.args) >= 2
            }
        elif deletes:
            pickup.append(a.name)

    added, deleted = _toggled(domain)
    unary = _unary_over(domain, location_type)
    toggled = [p for p in unary if p.name in added and p.name in deleted and p.name != at]
    # a door predicate ranges over a proper subtype (containers); prefer it
    proper = [p for p in toggled if p.parameters[0].type != location_type]
    open_predicate = None
    container_type = None
    named = [p for p in (proper or toggled) if "open" in p.name]
    if proper:
        chosen = (named or proper)[0]
        open_predicate = chosen.name
        container_type = chosen.parameters[0].type
    elif named:
        open_predicate = named[0].name
    preconditions = _in_preconditions(domain)
    static = [
        p
        for p in unary
        if p.name not in added and p.name not in deleted and p.name in preconditions
    ]
    marker = [p for p in static if any(w in p.name for w in _CONTAINER_WORDS)]
    container_predicate = marker[0].name if marker else None
    # untyped domains tell places by a static predicate every putdown asks of its place
    statics = {p.name for p in domain.predicates if p.arity == 1} - added - deleted
    required: list[set[str]] = []
    for a in domain.actions:
        if a.name not in place_params:
            continue
        asked = {
            n.predicate
            for n in _positive_atoms(a.precondition)
            if len(n.args) == 1 and n.args[0] in place_params[a.name]
        }
        required.append(asked & statics)
    common = set.intersection(*required) - {container_predicate} if required else set()
    location_predicate = sorted(common)[0] if common else None

    subtypes = domain.subtypes(location_type)
    if container_type is None:
        for t in subtypes:
            if any(w in t for w in _CONTAINER_WORDS):
                container_type = t
                break
    if open_predicate is None and container_type is not None:
        doors = [p.name for p in unary if p.parameters[0].type == container_type]
        named_doors = [n for n in doors if "open" in n]
        open_predicate = named_doors[0] if named_doors else None
    # a surface type is a place and nothing else: a sibling of the container type that no
    # predicate or action takes as a parameter type (a robot may be a region, too)
    roles = {x.type for p in domain.predicates for x in p.parameters} | {
        x.type for a in domain.actions for x in a.parameters
    }
    surface_type = None
    others = [t for t in subtypes if t != container_type]
    named_surfaces = [t for t in others if any(w in t for w in _SURFACE_WORDS)]
    plain = [t for t in others if t not in roles]
    if named_surfaces:
        surface_type = named_surfaces[0]
    elif container_type is not None and len(plain) == 1:
        surface_type = plain[0]
    if container_type in (location_type, OBJECT):
        container_type = None
    return SpatialSignature(
        predicate=at,
        item_type=item_type,
        location_type=location_type,
        putdown_actions=tuple(putdown),
        pickup_actions=tuple(pickup),
        container_type=container_type,
        surface_type=surface_type,
        open_predicate=open_predicate,
        container_predicate=container_predicate,
        location_predicate=location_predicate,
    )
