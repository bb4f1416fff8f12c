"""Edits of a symbol table: bind it anew, add a location to L, suggest names for clusters."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from groundsym.errors import UnknownNameError
from groundsym.grounding.assignment import BIND_THRESHOLD, assign
from groundsym.grounding.binding import GroundingError, bind, check_locations, table_clusters
from groundsym.grounding.evidence import kb_containment
from groundsym.grounding.pool import kb_functions, kb_rows, probability_matrix
from groundsym.ontology import Ontology
from groundsym.symbols import SymbolTable

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase


def rebind(
    table: SymbolTable,
    kb: KnowledgeBase,
    locations: Sequence[str] | None = None,
    *,
    like: Mapping[str, str] | None = None,
    functions: Mapping[str, str] | None = None,
    threshold: float | None = None,
    ontology: Ontology | None = None,
) -> SymbolTable:
    """Return the table's clusters bound anew over locations (default: the table's L).

    Keeps the cluster ids, the table's grounding model and every teacher answer that
    still applies. Under the evidence model each of the table's places is scored as one
    cluster (its parts were joined when it was grounded).
    """
    names = check_locations(tuple(locations) if locations is not None else table.locations)
    like = dict(table.like) | dict(like or {})
    like = {k: v for k, v in like.items() if k in names}
    clusters = table_clusters(table)
    ids = [r.cluster for r in table.regions()]
    labels = {label for c in clusters for label in c.members}
    rows = kb_rows(kb, labels, names, like, ontology)
    given = kb_functions(kb, names, like)
    given.update({s: f for s, f in table.functions.items() if s in names and s not in like})
    given.update(functions or {})
    return bind(
        clusters,
        names,
        rows,
        given,
        threshold=table.threshold if threshold is None else threshold,
        ids=ids,
        answers=table.answers,
        like=like,
        merged=table.merged,
        model=table.model,
        containment=kb_containment(kb, names, like),
    )


def add_location(
    table: SymbolTable,
    kb: KnowledgeBase,
    name: str,
    *,
    like: str | None = None,
    function: str | None = None,
    ontology: Ontology | None = None,
) -> SymbolTable:
    """Return the table with name added to L and the binding recomputed.

    A name the knowledge base has no column for borrows the column (and the function) of
    ``like``; without ``like`` its column is 0, so only a teacher can bind it
    (``symbols confirm``).
    """
    if name in table.locations:
        raise GroundingError(
            f"location {name!r} is already in the table's set "
            f"({', '.join(table.locations)}); choose another name"
        )
    known = set(kb.location_names())
    if like is not None and like not in known:
        borrowed = table.like.get(like)
        if borrowed is None:
            raise UnknownNameError("location to borrow from", like, known)
        like = borrowed
    if like is not None and name in known:
        raise GroundingError(
            f"location {name!r} has its own column in the knowledge base; add it without "
            "borrowing another location's column"
        )
    if function is not None and function not in ("in", "on"):
        raise GroundingError(f"expected function 'in' or 'on', got {function!r}")
    extra_like = {name: like} if like is not None else {}
    extra_function = {name: function} if function is not None else {}
    return rebind(
        table,
        kb,
        (*table.locations, check_locations([name])[0]),
        like=extra_like,
        functions=extra_function,
        ontology=ontology,
    )


def suggest_names(
    table: SymbolTable, kb: KnowledgeBase, ontology: Ontology | None = None
) -> list[tuple[str, str, float]]:
    """Return (cluster id, name, P) offering each unnamed cluster a name not yet in L.

    The pool runs over the knowledge base's whole vocabulary; the names are assigned to the
    unnamed clusters optimally (one name each), and pairs below the pool's threshold
    (:data:`~groundsym.grounding.assignment.BIND_THRESHOLD`) are left out.
    """
    vocabulary = [s for s in kb.location_names() if s not in table.locations]
    if not table.unnamed or not vocabulary:
        return []
    everything = kb.location_names()
    clusters = [u.to_cluster(u.members) for u in table.unnamed]
    labels = {label for c in clusters for label in c.members}
    rows = kb_rows(kb, labels, everything, ontology=ontology)
    full = probability_matrix(clusters, rows, everything)
    columns = [everything.index(s) for s in vocabulary]
    matrix = full[:, columns]
    binding = assign(matrix, BIND_THRESHOLD)
    return [
        (table.unnamed[c].cluster, vocabulary[s], float(matrix[c, s]))
        for c, s in sorted(binding.items())
    ]
