"""Grounding: name the clusters of support locations with common sense (paper Section IV).

For each cluster of a spatial generalization query and each symbol s of the location set L,
a linear opinion pool over the cluster's members gives

    P(s | cluster) = Σ_o w_o · P_L(s | label_o) / Σ_o w_o

with P_L eq. 6 restricted to L and w_o the member's weight in memory. Members the
knowledge base knows nothing about (no row, or a row that sums to 0 over L) give no
opinion and are left out of both sums. Negative evidence falls out of the pool: a cluster
full of cups is unlikely to be the fridge.

The binding is an optimal assignment on the matrix (one symbol per cluster, one cluster
per symbol) maximising the summed probability (``scipy.optimize.linear_sum_assignment``),
keeping only pairs whose probability is at least :data:`BIND_THRESHOLD`; other clusters
stay unnamed. The binding is a prior: a bound symbol whose :func:`margins` value is below
:data:`CONFIRM_MARGIN` is worth a teacher's answer (``groundsym symbols confirm``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError, KnowledgeBaseError, UnknownNameError
from groundsym.files import atomic_output
from groundsym.gaussian import Cluster
from groundsym.ontology import Ontology
from groundsym.symbols import (
    NAME,
    Answer,
    LocationSymbol,
    SymbolTable,
    UnnamedCluster,
    root_of,
)

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory

#: Smallest pooled probability a binding may have. A cluster whose assigned symbol is less
#: likely than this stays unnamed; 0.1 is about chance level over Table I's eleven locations
#: (1/11 ≈ 0.09), so a binding below it carries no evidence.
BIND_THRESHOLD: Final = 0.1
#: A bound symbol whose margin (see :func:`margins`) is below this value is uncertain, and
#: ``symbols confirm`` asks the teacher about it.
CONFIRM_MARGIN: Final = 0.15
#: Default maximum deviation (m) of the spatial generalization (the paper's M = 400 mm).
MAX_DEVIATION: Final = 0.4
#: Default function of a location the knowledge base has no preposition statistics for.
DEFAULT_FUNCTION: Final = "on"

#: P_L rows: object class -> {location: P_L(location | class)} over the location set L.
Rows = Mapping[str, Mapping[str, float]]


class GroundingError(InputError):
    """The grounding cannot be computed from the inputs given (no clusters, empty L, ...)."""


def check_locations(locations: Sequence[str]) -> tuple[str, ...]:
    """Return locations as a tuple; GroundingError if empty, duplicated or not lower-case."""
    names = tuple(locations)
    if not names:
        raise GroundingError("expected at least one location to ground, got none")
    for name in names:
        if not isinstance(name, str) or not NAME.match(name):
            raise GroundingError(
                f"expected lower-case PDDL location names, got {name!r}; "
                "write names like 'fridge' or 'shelf-2'"
            )
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise GroundingError(f"location {twice[0]!r} is given twice")
    return names


def opinion_pool(
    members: Mapping[str, float], rows: Rows, locations: Sequence[str]
) -> dict[str, float]:
    """Return P(s | cluster) for each s of locations: the members' weighted mean of P_L(s | o).

    Members without a row in rows, or whose row sums to 0 over locations, are left out;
    when no member gives an opinion every probability is 0.
    """
    total = 0.0
    pooled = np.zeros(len(locations))
    for label, weight in members.items():
        row = rows.get(label)
        if row is None or weight <= 0:
            continue
        values = np.array([float(row.get(s, 0.0)) for s in locations])
        mass = float(values.sum())
        if mass <= 0:
            continue
        pooled += weight * values / mass
        total += weight
    if total > 0:
        pooled /= total
    return {s: float(p) for s, p in zip(locations, pooled, strict=True)}


def probability_matrix(
    clusters: Sequence[Cluster], rows: Rows, locations: Sequence[str]
) -> NDArray[np.float64]:
    """Return the (clusters, locations) matrix of P(s | cluster) by the opinion pool."""
    matrix = np.zeros((len(clusters), len(locations)))
    for i, cluster in enumerate(clusters):
        pooled = opinion_pool(cluster.members, rows, locations)
        matrix[i] = [pooled[s] for s in locations]
    return matrix


def assign(
    matrix: NDArray[np.float64],
    threshold: float = BIND_THRESHOLD,
    yes: Iterable[tuple[int, int]] = (),
    no: Iterable[tuple[int, int]] = (),
) -> dict[int, int]:
    """Return the binding {cluster index: symbol index} of the optimal assignment on matrix.

    Maximises the summed probability with one symbol per cluster and one cluster per symbol;
    pairs below threshold are dropped. ``yes`` pairs (a teacher's confirmations) are always
    bound, ``no`` pairs never.
    """
    from scipy.optimize import linear_sum_assignment  # lazy: keeps the CLI quick to start

    probs = np.asarray(matrix, dtype=np.float64)
    if probs.ndim != 2:
        raise ValueError(f"matrix must be 2-D, got shape {probs.shape}")
    n_clusters, n_symbols = probs.shape
    if n_clusters == 0 or n_symbols == 0:
        return {}
    forced = {(int(c), int(s)) for c, s in yes}
    banned = {(int(c), int(s)) for c, s in no}
    allowed = probs >= threshold
    for c, s in banned:
        allowed[c, s] = False
    for c, s in forced:
        allowed[c, :] = False
        allowed[:, s] = False
    for c, s in forced:
        allowed[c, s] = True
    # A confirmed pair scores more than any sum of probabilities; a pair that is not allowed
    # scores far below anything allowed; one extra "unnamed" column per cluster scores 0, so
    # a cluster stays unnamed rather than take a pair that is not allowed.
    bonus = 2.0 + n_symbols
    score = np.where(allowed, probs, -bonus * (n_clusters + n_symbols))
    for c, s in forced:
        score[c, s] = bonus
    score = np.hstack([score, np.zeros((n_clusters, n_clusters))])
    rows, cols = linear_sum_assignment(score, maximize=True)
    binding = {}
    for c, s in zip(rows.tolist(), cols.tolist(), strict=True):
        if s < n_symbols and allowed[c, s]:
            binding[c] = s
    return binding


def margins(matrix: NDArray[np.float64], binding: Mapping[int, int]) -> dict[int, float]:
    """Return each bound cluster's margin: P(s|c) minus its runner-up's probability.

    The runner-up of a binding (c, s) is the strongest competitor either for the cluster
    (another symbol s' for c) or for the symbol (another cluster c' for s), so a small
    margin says that the teacher should be asked.
    """
    probs = np.asarray(matrix, dtype=np.float64)
    result = {}
    for c, s in binding.items():
        others = [probs[c, j] for j in range(probs.shape[1]) if j != s]
        others += [probs[i, s] for i in range(probs.shape[0]) if i != c]
        runner_up = max(others) if others else 0.0
        result[c] = float(probs[c, s] - runner_up)
    return result


def cluster_ids(n: int) -> list[str]:
    """Return the ids c0, c1, ... of n clusters."""
    return [f"c{i}" for i in range(n)]


def bind(
    clusters: Sequence[Cluster],
    locations: Sequence[str],
    rows: Rows,
    functions: Mapping[str, str] | None = None,
    *,
    threshold: float = BIND_THRESHOLD,
    ids: Sequence[str] | None = None,
    answers: Sequence[Answer] = (),
    like: Mapping[str, str] | None = None,
    merged: Mapping[str, str] | None = None,
) -> SymbolTable:
    """Return the symbol table binding locations to clusters by opinion pool and assignment.

    ``rows`` holds P_L(s | class) for the member classes over ``locations``; ``functions``
    the function of each location ("in" | "on", default :data:`DEFAULT_FUNCTION`);
    ``answers`` earlier teacher answers the binding must respect (clusters confirmed as
    the same place are merged first, see :func:`merge_confirmed`).
    """
    names = check_locations(locations)
    ids = list(ids) if ids is not None else cluster_ids(len(clusters))
    if len(ids) != len(clusters):
        raise ValueError(f"expected {len(clusters)} cluster ids, got {len(ids)}")
    joined, ids, alias, _ = merge_confirmed(clusters, ids, answers, merged)
    matrix = probability_matrix(joined, rows, names)
    return bind_matrix(
        joined,
        matrix,
        names,
        functions,
        threshold=threshold,
        ids=ids,
        answers=answers,
        like=like,
        merged=alias,
    )


def merge_confirmed(
    clusters: Sequence[Cluster],
    ids: Sequence[str],
    answers: Sequence[Answer],
    merged: Mapping[str, str] | None = None,
) -> tuple[list[Cluster], list[str], dict[str, str], dict[str, list[str]]]:
    """Return the clusters with those the teacher confirmed as one place merged into one.

    When the teacher says yes to "is this cluster the fridge?" for a second cluster, both
    are parts of the fridge (a tall fridge's shelves can fall into separate clusters): the
    later one is merged into the first (its id is kept). A cluster is one place, so only
    its first yes counts. ``merged`` holds earlier merges {merged id: kept id}. Returns
    (clusters, ids, all merges, {kept id: ids merged into it now, itself first}).
    """
    alias = dict(merged or {})

    present = set(ids)
    primary_of: dict[str, str] = {}
    symbol_of: dict[str, str] = {}
    groups: dict[str, list[str]] = {}
    for answer in answers:
        if not answer.answer:
            continue
        cid = root_of(alias, answer.cluster)
        if cid not in present or cid in symbol_of:
            continue
        symbol_of[cid] = answer.symbol
        primary = primary_of.setdefault(answer.symbol, cid)
        if primary != cid:
            alias[cid] = primary
            groups.setdefault(primary, [primary]).append(cid)
    if not groups:
        return list(clusters), list(ids), alias, {}
    by_id = dict(zip(ids, clusters, strict=True))
    result: list[Cluster] = []
    kept: list[str] = []
    for cid in ids:
        if root_of(alias, cid) != cid:
            continue
        if cid in groups:
            parts = [by_id[k] for k in groups[cid]]
            members: dict[str, float] = {}
            for part in parts:
                for label, weight in part.members.items():
                    members[label] = members.get(label, 0.0) + weight
            result.append(
                Cluster.from_components(
                    np.concatenate([p.weights for p in parts]),
                    np.concatenate([p.means for p in parts]),
                    np.concatenate([p.covs for p in parts]),
                    members,
                )
            )
        else:
            result.append(by_id[cid])
        kept.append(cid)
    return result, kept, alias, groups


def bind_matrix(
    clusters: Sequence[Cluster],
    matrix: NDArray[np.float64],
    locations: Sequence[str],
    functions: Mapping[str, str] | None = None,
    *,
    threshold: float = BIND_THRESHOLD,
    ids: Sequence[str] | None = None,
    answers: Sequence[Answer] = (),
    like: Mapping[str, str] | None = None,
    merged: Mapping[str, str] | None = None,
) -> SymbolTable:
    """Return the symbol table of the optimal assignment on a given probability matrix.

    Clusters the answers confirm as one place are merged first (:func:`merge_confirmed`);
    the row of a merged cluster is the weight-weighted mean of its parts' rows (the pool
    is linear in the members).
    """
    names = tuple(locations)
    ids = list(ids) if ids is not None else cluster_ids(len(clusters))
    functions = dict(functions or {})
    weight_of = {cid: c.weight for cid, c in zip(ids, clusters, strict=True)}
    row_of = {cid: np.asarray(matrix[i], dtype=np.float64) for i, cid in enumerate(ids)}
    clusters, ids, alias, groups = merge_confirmed(clusters, ids, answers, merged)
    rows_now = []
    for cid in ids:
        parts = groups.get(cid, [cid])
        total = sum(weight_of[k] for k in parts)
        rows_now.append(sum(weight_of[k] * row_of[k] for k in parts) / total)
    matrix = np.array(rows_now).reshape(len(ids), len(names))

    index_of_cluster = {cid: i for i, cid in enumerate(ids)}
    index_of_symbol = {s: j for j, s in enumerate(names)}
    yes: list[tuple[int, int]] = []
    no: list[tuple[int, int]] = []
    for answer in answers:
        ci = index_of_cluster.get(root_of(alias, answer.cluster))
        si = index_of_symbol.get(answer.symbol)
        if ci is None or si is None:
            continue  # about a cluster or symbol that is no longer in the table
        if answer.answer and any(c == ci for c, _ in yes):
            continue  # a cluster is one place: its first yes counts
        (yes if answer.answer else no).append((ci, si))
    binding = assign(matrix, threshold, yes, no)
    symbols = []
    unnamed = []
    for i, cluster in enumerate(clusters):
        if i in binding:
            s = names[binding[i]]
            symbols.append(
                LocationSymbol.from_cluster(
                    s,
                    cluster,
                    float(np.clip(matrix[i, binding[i]], 0.0, 1.0)),
                    functions.get(s, DEFAULT_FUNCTION),
                    ids[i],
                )
            )
        else:
            best = float(np.clip(matrix[i].max(), 0.0, 1.0)) if names else 0.0
            unnamed.append(UnnamedCluster.from_cluster(cluster, best, ids[i]))
    table_matrix = {
        ids[i]: {s: float(matrix[i, j]) for j, s in enumerate(names)} for i in range(len(clusters))
    }
    return SymbolTable(
        tuple(symbols),
        tuple(unnamed),
        table_matrix,
        names,
        dict(like or {}),
        tuple(answers),
        threshold,
        {s: functions.get(s, DEFAULT_FUNCTION) for s in names},
        alias,
    )


def table_matrix(table: SymbolTable) -> tuple[list[str], NDArray[np.float64]]:
    """Return (cluster ids, matrix (clusters, table.locations)) of the table's probabilities."""
    ids = [r.cluster for r in table.regions()]
    matrix = np.array(
        [[table.matrix.get(cid, {}).get(s, 0.0) for s in table.locations] for cid in ids]
    ).reshape(len(ids), len(table.locations))
    return ids, matrix


def uncertain(table: SymbolTable, margin: float = CONFIRM_MARGIN) -> list[str]:
    """Return the ids of the bound clusters whose margin is below margin and unconfirmed."""
    ids, matrix = table_matrix(table)
    index = {cid: i for i, cid in enumerate(ids)}
    where = {s: j for j, s in enumerate(table.locations)}
    binding = {index[s.cluster]: where[s.name] for s in table.symbols if s.name in where}
    confirmed = {(a.cluster, a.symbol) for a in table.answers if a.answer}
    result = []
    for c, value in margins(matrix, binding).items():
        name = table.locations[binding[c]]
        if value < margin and (ids[c], name) not in confirmed:
            result.append(ids[c])
    return result


def kb_rows(
    kb: KnowledgeBase,
    labels: Iterable[str],
    locations: Sequence[str],
    like: Mapping[str, str] | None = None,
    ontology: Ontology | None = None,
) -> Rows:
    """Return P_L rows over locations for each label the knowledge base can answer.

    A label the knowledge base has no row for is answered through the class ontology
    (default: the shipped kitchen ontology): a plate gets the pooled row of the known
    tableware. A location in ``like`` borrows the column of the location it maps to (eq. 6
    with that column counted once more); a location the knowledge base has no column for
    and no ``like`` for gets 0. Labels nothing can answer are left out.
    """
    tree = Ontology.default() if ontology is None else ontology
    like = dict(like or {})
    known = set(kb.location_names())
    base = [like.get(s, s) for s in locations]
    asked = sorted({b for b in base if b in known})
    rows: dict[str, dict[str, float]] = {}
    if not asked:
        return rows
    for label in sorted(set(labels)):
        try:
            probabilities = dict(kb.answer(label, asked, tree).probabilities)
        except (KnowledgeBaseError, UnknownNameError, KeyError):
            continue
        values = [float(probabilities.get(b, 0.0)) if b in known else 0.0 for b in base]
        total = sum(values)
        if total <= 0:
            continue
        rows[label] = {s: v / total for s, v in zip(locations, values, strict=True)}
    return rows


def kb_functions(
    kb: KnowledgeBase, locations: Sequence[str], like: Mapping[str, str] | None = None
) -> dict[str, str]:
    """Return the function ("in" | "on") of each location from the preposition statistics."""
    like = dict(like or {})
    known = set(kb.location_names())
    result: dict[str, str] = {}
    for s in locations:
        base = like.get(s, s)
        result[s] = kb.function(base) if base in known else DEFAULT_FUNCTION
    return result


def ground(
    memory: SpatialMemory,
    kb: KnowledgeBase,
    locations: Sequence[str] | None = None,
    method: str = "runnalls",
    max_deviation: float | None = None,
    clusters: int | None = None,
    include_seen: bool = False,
    *,
    threshold: float = BIND_THRESHOLD,
    like: Mapping[str, str] | None = None,
    ontology: Ontology | None = None,
    answers: Sequence[Answer] = (),
    functions: Mapping[str, str] | None = None,
    previous: SymbolTable | None = None,
) -> SymbolTable:
    """Return the symbol table grounding locations (default: all of kb's) in memory.

    Clusters come from ``memory.query`` over the support locations (pickup and putdown;
    with ``include_seen`` also the seen positions), down to ``clusters`` K or with deviation
    at most ``max_deviation`` M (m; default :data:`MAX_DEVIATION` unless K is given); they
    are ordered by weight, heaviest first, and numbered c0, c1, ... The teacher's answers
    of a ``previous`` table are kept for the clusters that cover the same places
    (:func:`carry_answers`).
    """
    names = check_locations(tuple(locations) if locations is not None else kb.location_names())
    found = query_clusters(memory, method, max_deviation, clusters, include_seen, ontology)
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
    return bind(found, names, rows, given, threshold=threshold, answers=answers, like=like)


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


def query_clusters(
    memory: SpatialMemory,
    method: str = "runnalls",
    max_deviation: float | None = None,
    clusters: int | None = None,
    include_seen: bool = False,
    ontology: Ontology | None = None,
) -> list[Cluster]:
    """Return the memory's clusters of support locations (and seen ones), heaviest first.

    Without ``clusters`` and ``max_deviation`` the reduction stops at :data:`MAX_DEVIATION`.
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
        )
    found.sort(key=lambda c: -c.weight)
    return found


def table_clusters(table: SymbolTable) -> list[Cluster]:
    """Return the table's clusters (named first, then unnamed) as Cluster values."""
    return [r.to_cluster(r.members) for r in table.regions()]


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

    Keeps the cluster ids and every teacher answer that still applies.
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
            f"location {name!r} has its own column in the knowledge base; add it without --like"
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
    unnamed clusters optimally (one name each), and pairs below the table's threshold are
    left out.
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
    binding = assign(matrix, table.threshold)
    return [
        (table.unnamed[c].cluster, vocabulary[s], float(matrix[c, s]))
        for c, s in sorted(binding.items())
    ]


def describe_table(table: SymbolTable, margin: float = CONFIRM_MARGIN) -> str:
    """Return the table as text: symbols with P and margin, unnamed clusters, the matrix."""
    ids, matrix = table_matrix(table)
    index = {cid: i for i, cid in enumerate(ids)}
    where = {s: j for j, s in enumerate(table.locations)}
    binding = {index[s.cluster]: where[s.name] for s in table.symbols if s.name in where}
    margin_of = margins(matrix, binding)
    confirmed = {(a.cluster, a.symbol) for a in table.answers if a.answer}

    def members(region: Any) -> str:
        items = sorted(region.members.items(), key=lambda kv: (-kv[1], kv[0]))
        text = ", ".join(f"{label} {weight:.3g}" for label, weight in items[:5])
        return text + (", ..." if len(items) > 5 else "")

    parts: dict[str, list[str]] = {}
    for part in table.merged:
        parts.setdefault(table.root(part), []).append(part)
    lines = ["symbol        cluster  P      margin  function  state      members"]
    for symbol in table.symbols:
        c = index[symbol.cluster]
        value = margin_of.get(c, float("nan"))
        if (symbol.cluster, symbol.name) in confirmed:
            state = "confirmed"
        elif value < margin:
            state = "uncertain"
        else:
            state = "prior"
        cid = "+".join([symbol.cluster, *sorted(parts.get(symbol.cluster, []))])
        lines.append(
            f"{symbol.name:<13} {cid:<8} {symbol.probability:<6.3f} "
            f"{value:<7.3f} {symbol.function:<9} {state:<10} {members(symbol)}"
        )
    if not table.symbols:
        lines.append("(no symbol bound)")
    for region in table.unnamed:
        row = matrix[index[region.cluster]]
        best = table.locations[int(np.argmax(row))] if len(row) else "-"
        lines.append(
            f"{'(unnamed)':<13} {region.cluster:<8} {region.probability:<6.3f} "
            f"{'-':<7} {'-':<9} {'best ' + best:<10} {members(region)}"
        )
    unbound = [s for s in table.locations if s not in table]
    if unbound:
        lines.append(f"unbound: {', '.join(unbound)}")
    lines.append("")
    lines.append("P(symbol | cluster):")
    width = max([7, *(len(s) + 1 for s in table.locations)])
    lines.append("cluster " + "".join(f"{s:>{width}}" for s in table.locations))
    for i in sorted(range(len(ids)), key=lambda k: (len(ids[k]), ids[k])):
        lines.append(f"{ids[i]:<8}" + "".join(f"{p:>{width}.3f}" for p in matrix[i]))
    yes = sum(1 for a in table.answers if a.answer)
    lines.append("")
    lines.append(f"teacher: {len(table.answers)} questions answered ({yes} yes)")
    return "\n".join(lines)


def plot_table(
    table: SymbolTable,
    path: str | Any,
    title: str | None = None,
    quantile: float | None = None,
) -> None:
    """Write a top view (x-y) of the table's regions to a PNG at path, atomically.

    Each cluster's components are drawn as 2-sigma ellipses and its merged Gaussian as a
    dashed ellipse at the membership quantile, labelled with its name and P.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse

    from groundsym.plotting import ellipse_shape
    from groundsym.region import MEMBERSHIP_QUANTILE, REGION_TOLERANCE, chi2_quantile

    def ellipse(ax: Any, mean: Any, cov: Any, scale: float, **style: Any) -> None:
        width, height, angle = ellipse_shape(np.asarray(cov)[:2, :2], scale, floor=1e-12)
        ax.add_patch(Ellipse((mean[0], mean[1]), width, height, angle=angle, **style))

    # the x-y shadow of the 3-D membership ellipsoid: the marginal ellipse at the same radius
    limit = float(np.sqrt(chi2_quantile(quantile or MEMBERSHIP_QUANTILE, 3)))
    fig, ax = plt.subplots(figsize=(7, 6))
    colours = plt.get_cmap("tab10")
    points = []
    for k, region in enumerate(table.regions()):
        colour = colours(k % 10) if isinstance(region, LocationSymbol) else "0.5"
        for mean, cov in zip(region.means, region.covs, strict=True):
            ellipse(ax, mean, cov, 2.0, fill=False, edgecolor=colour, linewidth=0.8)
        widened = region.cov + REGION_TOLERANCE**2 * np.eye(3)
        ellipse(
            ax,
            region.mean,
            widened,
            limit,
            fill=False,
            edgecolor=colour,
            linestyle="--",
            linewidth=1.5,
        )
        name = region.name if isinstance(region, LocationSymbol) else "(unnamed)"
        top = region.mean[1] + limit * float(np.sqrt(widened[1, 1])) + 0.02
        ax.annotate(
            f"{region.cluster} {name} P={region.probability:.2f} (z {region.mean[2]:.2f} m)",
            (region.mean[0], top),
            ha="center",
            va="bottom",
            fontsize=8,
            color=colour,
            weight="bold",
        )
        points.append(region.means[:, :2])
        points.append(np.array([[region.mean[0], top + 0.15]]))
    if points:
        stacked = np.vstack(points)
        low, high = stacked.min(axis=0), stacked.max(axis=0)
        pad = 0.3 + 0.1 * float(np.max(high - low))
        ax.set_xlim(low[0] - pad, high[0] + pad)
        ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or "grounded location symbols (top view)")
    ax.grid(True, linewidth=0.3)
    try:
        with atomic_output(path, suffix=".png") as temporary:
            fig.savefig(temporary, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
