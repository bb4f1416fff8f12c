"""Grounding a spatial memory: the clusters of its support locations, bound to the set L."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Final

import numpy as np

from groundsym.gaussian import Cluster
from groundsym.grounding.answers import carry_answers
from groundsym.grounding.binding import (
    GroundingError,
    bind,
    bind_matrix,
    check_locations,
    cluster_ids,
    merge_clusters,
)
from groundsym.grounding.evidence import (
    DEFAULT_MODEL,
    MODELS,
    EvidenceSettings,
    group_clusters,
    kb_containment,
    log_evidence,
    normalise,
)
from groundsym.grounding.pool import kb_functions, kb_rows
from groundsym.ontology import Ontology
from groundsym.symbols import Answer, SymbolTable

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory

#: Default maximum deviation (m) of the spatial generalization (the paper's M = 400 mm).
MAX_DEVIATION: Final = 0.4
#: Default height gap (m) between support levels that are different places: a cluster is
#: cut where its heights jump by more than this. Objects on one support differ in centre
#: height by at most half the tallest object (0.145 m, a wine bottle); a drawer's
#: contents lie at least 0.2 m below the counter top above it, and boards are further
#: apart still. None keeps the paper's clusters (spatial deviation only).
LEVEL_GAP: Final = 0.15


def query_clusters(
    memory: SpatialMemory,
    method: str = "runnalls",
    max_deviation: float | None = None,
    clusters: int | None = None,
    include_seen: bool = False,
    ontology: Ontology | None = None,
    level_gap: float | None = LEVEL_GAP,
) -> list[Cluster]:
    """Return the memory's clusters of support locations (and seen ones), heaviest first.

    Without ``clusters`` and ``max_deviation`` the reduction stops at :data:`MAX_DEVIATION`.
    Clusters are cut into support levels more than ``level_gap`` m apart (default
    :data:`LEVEL_GAP`; None for the paper's clusters).
    """
    from groundsym.reduction import reduce_mixture

    if clusters is None and max_deviation is None:
        max_deviation = MAX_DEVIATION
    if not include_seen:
        found = list(
            memory.query(
                None,
                method=method,
                clusters=clusters,
                max_deviation=max_deviation,
                kind="support",
                ontology=ontology,
                level_gap=level_gap,
            )
        )
    else:
        mixtures = [
            memory.mixture(label, kind)
            for kind in ("support", "seen")
            for label in memory.classes(kind)
        ]
        mixtures = [m for m in mixtures if len(m)]
        if not mixtures:
            return []
        found = reduce_mixture(
            np.concatenate([m.weights for m in mixtures]),
            np.concatenate([m.means for m in mixtures]),
            np.concatenate([m.covs for m in mixtures]),
            method,
            clusters=clusters,
            max_deviation=max_deviation,
            members=[member for m in mixtures for member in m.members()],
            level_gap=level_gap,
            containment=[memory.containment(source) for m in mixtures for source in m.sources],
        )
    found.sort(key=lambda c: -c.weight)
    return found


def ground(
    memory: SpatialMemory,
    kb: KnowledgeBase,
    locations: Sequence[str] | None = None,
    method: str = "runnalls",
    max_deviation: float | None = None,
    clusters: int | None = None,
    include_seen: bool = False,
    *,
    threshold: float | None = None,
    like: Mapping[str, str] | None = None,
    ontology: Ontology | None = None,
    answers: Sequence[Answer] = (),
    functions: Mapping[str, str] | None = None,
    previous: SymbolTable | None = None,
    level_gap: float | None = LEVEL_GAP,
    model: str = DEFAULT_MODEL,
    settings: EvidenceSettings | None = None,
) -> SymbolTable:
    """Return the symbol table grounding locations (default: all of kb's) in memory.

    Clusters come from ``memory.query`` over the support locations (pickup and putdown;
    with ``include_seen`` also the seen positions), down to ``clusters`` K or with deviation
    at most ``max_deviation`` M (m; default :data:`MAX_DEVIATION` unless K is given); they
    are ordered by weight, heaviest first, and numbered c0, c1, ... The teacher's answers
    of a ``previous`` table are kept for the clusters that cover the same places
    (:func:`carry_answers`). Clusters are cut into support levels ``level_gap`` m apart
    (:data:`LEVEL_GAP`), so a drawer is not one cluster with the counter top above it.

    ``model`` is the grounding model (:mod:`~groundsym.grounding.evidence`): "evidence"
    (the default) scores every cluster by the evidence model, joins the clusters that
    make one place (:func:`~groundsym.grounding.evidence.group_clusters`; the ids of the
    parts go to the table's ``merged``, the place keeps its first part's id) and binds by
    the claim rule; "pool" is the paper's opinion pool and one-to-one assignment.
    ``threshold`` defaults to the model's (0.8 for the claim rule, 0.1 for the pool).
    """
    if model not in MODELS:
        raise GroundingError(f"unknown grounding model {model!r} (known: {', '.join(MODELS)})")
    names = check_locations(tuple(locations) if locations is not None else kb.location_names())
    found = query_clusters(
        memory, method, max_deviation, clusters, include_seen, ontology, level_gap
    )
    if not found:
        raise GroundingError(
            "expected support locations in memory, found none; add pickup or putdown "
            "observations with `groundsym memory add`"
        )
    if previous is not None:
        answers = [*carry_answers(previous, found), *answers]
    labels = {label for c in found for label in c.members}
    rows = kb_rows(kb, labels, names, like, ontology)
    given = dict(kb_functions(kb, names, like))
    given.update(functions or {})
    if model == "pool":
        return bind(found, names, rows, given, threshold=threshold, answers=answers, like=like)
    scores = log_evidence(found, rows, names, kb_containment(kb, names, like), settings)
    groups = group_clusters(found, scores)
    ids = cluster_ids(len(found))
    merged = {ids[k]: ids[g[0]] for g in groups for k in g[1:]}
    return bind_matrix(
        [merge_clusters([found[k] for k in g]) for g in groups],
        normalise(np.array([scores[g].sum(axis=0) for g in groups]).reshape(len(groups), -1)),
        names,
        given,
        threshold=threshold,
        ids=[ids[g[0]] for g in groups],
        answers=answers,
        like=like,
        merged=merged,
        model="evidence",
    )
