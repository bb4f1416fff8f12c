"""hierarchy: the nearest common supertype of types."""

from __future__ import annotations

from groundsym.pddl import parse_domain
from groundsym.pddl.compile.hierarchy import TypeTree


def test_the_common_supertype_is_the_nearest_shared_ancestor() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types cup plate - dish dish - item pan))"
    )
    tree = TypeTree.of(domain)
    assert tree.ancestors("cup") == ["cup", "dish", "item", "object"]
    assert tree.common(("cup", "plate")) == "dish"
    assert tree.common({"cup", "dish"}) == "dish"
    assert tree.common(("cup", "pan")) == "object"
    assert tree.common(()) == "object"
