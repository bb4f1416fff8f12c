"""The names a kitchen-style domain gives the ideas the executive needs (its signature).

Problem generation, the believed state's facts and the monitor use the domain's own
predicate and type names: ``at`` from items to locations, ``holding`` / ``handempty``
for hands, ``open`` for containers and ``accessible`` for what can be reached.
"""

from __future__ import annotations

from dataclasses import dataclass

from groundsym.pddl import Domain, spatial_signature


@dataclass(frozen=True, slots=True)
class KitchenSignature:
    """The names a kitchen-style domain uses for the ideas problem generation needs."""

    at: str
    item_type: str
    location_type: str
    container_type: str | None
    surface_type: str | None
    hand_type: str | None
    holding: str | None
    handempty: str | None
    open: str | None
    accessible: str | None


def kitchen_signature(domain: Domain, at: str = "at") -> KitchenSignature:
    """Return the predicate and type names of a kitchen-style domain; SignatureError if none."""
    found = spatial_signature(domain, at=at)
    opened = found.open_predicate
    holding = domain.predicate("holding")
    hand_type = holding.parameters[0].type if holding is not None and holding.arity == 2 else None
    handempty = _unary(domain, "handempty")
    if hand_type is None:
        hand_type = handempty
    return KitchenSignature(
        at=at,
        item_type=found.item_type,
        location_type=found.location_type,
        container_type=found.container_type,
        surface_type=found.surface_type,
        hand_type=hand_type,
        holding="holding" if hand_type is not None and holding is not None else None,
        handempty="handempty" if handempty is not None else None,
        open=opened if opened is not None and _unary(domain, opened) is not None else None,
        accessible="accessible" if _unary(domain, "accessible") is not None else None,
    )


def _unary(domain: Domain, name: str) -> str | None:
    """Return the parameter type of the unary predicate name, or None when it is not declared."""
    predicate = domain.predicate(name)
    if predicate is None or predicate.arity != 1:
        return None
    return predicate.parameters[0].type
