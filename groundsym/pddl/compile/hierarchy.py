"""A domain's types as a tree: each type under its first declared parent."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from groundsym.records import record

from ..ast import OBJECT, Domain


@record
class TypeTree:
    """Each type's declared parents (as ``Domain.type_parents``); the first one is its parent."""

    parents: Mapping[str, tuple[str, ...]]

    @classmethod
    def of(cls, domain: Domain) -> TypeTree:
        """Return the type tree of domain."""
        return cls(domain.type_parents())

    def ancestors(self, t: str) -> list[str]:
        """Return t, its parent, its parent's parent, ... ending with ``object``."""
        out = [t]
        while out[-1] != OBJECT:
            ps = self.parents.get(out[-1], (OBJECT,))
            out.append(ps[0] if ps else OBJECT)
            if len(out) > len(self.parents) + 2:
                break
        return out

    def common(self, types: Iterable[str]) -> str:
        """Return the nearest common supertype of types (``object`` when there are none)."""
        chains = [self.ancestors(t) for t in types]
        if not chains:
            return OBJECT
        for t in chains[0]:
            if all(t in c for c in chains[1:]):
                return t
        return OBJECT
