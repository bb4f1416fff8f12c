"""Teacher answers carried over to a new set of clusters that cover the same places."""

from __future__ import annotations

from collections.abc import Sequence

from groundsym.gaussian import Cluster
from groundsym.grounding.binding import cluster_ids
from groundsym.symbols import Answer, SymbolTable, UnnamedCluster


def carry_answers(
    previous: SymbolTable, clusters: Sequence[Cluster], ids: Sequence[str] | None = None
) -> list[Answer]:
    """Return the previous table's teacher answers moved to the clusters of the same places.

    An old cluster and a new one cover the same place when each one's region contains the
    other's mean (:meth:`LocationSymbol.contains`); an old cluster with no such new one
    loses its answers (the place has moved or gone, so the teacher must be asked again).
    """
    ids = list(ids) if ids is not None else cluster_ids(len(clusters))
    fresh = [UnnamedCluster.from_cluster(c, 0.0, cid) for c, cid in zip(clusters, ids, strict=True)]
    moved: dict[str, str] = {}
    taken: set[str] = set()
    answered = {previous.root(a.cluster) for a in previous.answers}
    for old in previous.regions():
        if old.cluster not in answered:
            continue
        matches = sorted(
            (new.mahalanobis(old.mean), new.cluster)
            for new in fresh
            if new.cluster not in taken and new.contains(old.mean) and old.contains(new.mean)
        )
        if matches:
            moved[old.cluster] = matches[0][1]
            taken.add(matches[0][1])
    return [
        Answer(moved[previous.root(a.cluster)], a.symbol, a.answer)
        for a in previous.answers
        if previous.root(a.cluster) in moved
    ]
