"""The evidence model: what a cluster holds, containment, height, stacking; groups; claims."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from groundsym.gaussian import Cluster
from groundsym.grounding import ground
from groundsym.grounding.assignment import CLAIM_PROBABILITY, claim, decide
from groundsym.grounding.evidence import (
    EvidenceSettings,
    group_clusters,
    height_likelihood,
    kb_containment,
    log_evidence,
    normalise,
    stacked,
)
from groundsym.grounding.pool import kb_rows, probability_matrix
from groundsym.grounding.teacher import OracleTeacher, confirm
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.symbols import SymbolFileError, SymbolTable

KB = KnowledgeBase.default()
L = ("fridge", "table", "cupboard", "shelf", "counter", "drawer")


def cluster(
    x: float,
    z: float,
    members: dict[str, float],
    enclosed: float | None = None,
    n: int = 3,
    y: float = 0.0,
) -> Cluster:
    """Return a cluster of n components along x at height z, all or none enclosed."""
    means = np.array([[x + 0.05 * i, y, z] for i in range(n)])
    covs = np.repeat((np.eye(3) * 0.02**2)[None], n, axis=0)
    total = float(sum(members.values()))
    known = 0.0 if enclosed is None else total
    return Cluster.from_components(
        np.full(n, total / n), means, covs, members, (enclosed or 0.0) * known, known
    )


def posterior(clusters: list[Cluster], locations: tuple[str, ...] = L) -> np.ndarray:
    labels = {label for c in clusters for label in c.members}
    rows = kb_rows(KB, labels, locations)
    return normalise(log_evidence(clusters, rows, locations, kb_containment(KB, locations)))


def test_the_knowledge_bases_in_share_says_which_places_are_containers() -> None:
    f = kb_containment(KB, L)
    assert {s for s, v in f.items() if v > 0.5} == {"fridge", "cupboard", "drawer"}
    assert kb_containment(KB, ["attic"])["attic"] == 0.5  # nothing known: no opinion


def test_a_cluster_holding_what_a_fridge_holds_is_surely_the_fridge_not_partly_the_table() -> None:
    cups = cluster(0.0, 0.80, {"cup": 4.0, "cereal": 2.0, "bread": 2.0}, enclosed=0.0)
    food = cluster(3.0, 1.00, {"milk": 3.0, "juice": 3.0, "beer": 3.0}, enclosed=1.0)
    p = posterior([cups, food])
    assert L[int(np.argmax(p[1]))] == "fridge" and p[1].max() > 0.95
    assert L[int(np.argmax(p[0]))] == "table"
    # the pool leaves a third of the food cluster to the table ("on the table" is the
    # commonest context of milk, juice and beer); the evidence model almost nothing
    rows = kb_rows(KB, {"milk", "juice", "beer", "cup", "cereal", "bread"}, L)
    pooled = probability_matrix([cups, food], rows, L)
    assert pooled[1].argmax() == L.index("fridge")
    assert pooled[1, L.index("table")] > 0.25 > 0.05 > p[1, L.index("table")]


def test_containment_separates_a_drawer_from_the_counter_top_above_it() -> None:
    # the same classes, the same footprint; only the opening of the drawer tells them apart
    top = cluster(0.0, 0.95, {"knife": 2.0, "bread": 2.0}, enclosed=0.0)
    drawer = cluster(0.0, 0.70, {"knife": 2.0, "bread": 2.0}, enclosed=1.0)
    p = posterior([top, drawer], ("counter", "drawer"))
    assert p[0, 0] > 0.9 and p[1, 1] > 0.9
    unknown = cluster(0.0, 0.70, {"knife": 2.0, "bread": 2.0})
    p_unknown = posterior([top, unknown], ("counter", "drawer"))
    assert p_unknown[1, 1] < p[1, 1]  # without containment the drawer is less sure


def test_no_table_stands_at_shelf_height() -> None:
    assert height_likelihood(0.80, "table", 0.05) > 10 * height_likelihood(1.35, "table", 0.05)
    assert height_likelihood(1.35, "shelf", 0.05) == height_likelihood(0.8, "shelf", 0.05)
    wine_low = cluster(0.0, 0.82, {"wine": 3.0}, enclosed=0.0)
    wine_high = cluster(3.0, 1.35, {"wine": 3.0}, enclosed=0.0)
    p = posterior([wine_low, wine_high], ("table", "shelf"))
    assert p[0, 0] > 0.5 > p[1, 0]


def test_stacked_marks_a_cluster_with_another_directly_over_it() -> None:
    low = cluster(0.0, 0.7, {"knife": 1.0})
    high = cluster(0.05, 1.0, {"bread": 1.0})
    beside = cluster(2.0, 1.0, {"bread": 1.0})
    assert stacked([low, high, beside]) == [True, False, False]


def test_groups_join_a_long_table_and_the_boards_of_a_fridge_but_not_a_drawer() -> None:
    table_a = cluster(0.0, 0.80, {"cup": 3.0}, enclosed=0.0)
    table_b = cluster(0.35, 0.81, {"cup": 2.0, "bread": 1.0}, enclosed=0.0)
    board_1 = cluster(3.0, 0.45, {"milk": 3.0}, enclosed=1.0)
    board_2 = cluster(3.0, 0.85, {"juice": 2.0, "beer": 1.0}, enclosed=1.0)
    top = cluster(6.0, 0.95, {"bread": 3.0}, enclosed=0.0)
    drawer = cluster(6.0, 0.68, {"knife": 3.0}, enclosed=1.0)
    clusters = [table_a, table_b, board_1, board_2, top, drawer]
    labels = {label for c in clusters for label in c.members}
    scores = log_evidence(clusters, kb_rows(KB, labels, L), L, kb_containment(KB, L))
    assert group_clusters(clusters, scores) == [[0, 1], [2, 3], [4], [5]]


def test_the_claim_rule_abstains_keeps_the_strongest_claim_and_fills_what_is_left() -> None:
    p = np.array(
        [
            [0.95, 0.05, 0.00],  # claims 0
            [0.85, 0.15, 0.00],  # also claims 0, less strongly: left unnamed
            [0.10, 0.50, 0.40],  # not sure: unnamed, but the only taker of symbol 1
            [0.60, 0.25, 0.15],  # leans to a taken symbol, too weak for a free one
        ]
    )
    # clusters 0 and 1 stand 0.3 m apart (1 may be a part of 0's place), 2 and 3 far off
    at = np.array([[0.0, 0.0], [0.3, 0.0], [5.0, 0.0], [10.0, 0.0]])
    assert claim(p, positions=at) == {0: 0, 2: 1}
    assert claim(p, fill=0.6, positions=at) == {0: 0}  # nothing filled below the fill
    # a teacher's yes is bound and takes its symbol; a no takes its mass out of the row
    assert claim(p, yes=[(1, 0)], positions=at) == {1: 0, 2: 1}
    assert claim(p, no=[(0, 0)], positions=at) == {0: 1, 1: 0, 2: 2}
    # all far apart: a taken symbol is ruled out for everyone else, so cluster 1, sure
    # it is not symbol 0, is symbol 1
    far = np.array([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0], [9.0, 0.0]])
    assert claim(p, positions=far) == {0: 0, 1: 1, 2: 2}
    assert decide("pool", p, 0.1) != decide("evidence", p, CLAIM_PROBABILITY)
    with pytest.raises(ValueError, match="model must be"):
        decide("vote", p, 0.5)


def kitchen_memory(rng: np.random.Generator, n: int = 60) -> tuple[SpatialMemory, dict[str, Box]]:
    """A kitchen whose table is 1.4 m long and whose fridge has two boards."""
    places = {
        "table": Box(np.array([0.0, 0.0, 0.72]), np.array([1.4, 0.6, 0.86])),
        "fridge": Box(np.array([3.0, 0.0, 0.30]), np.array([3.5, 0.5, 1.00])),
        "counter": Box(np.array([0.0, 3.0, 0.92]), np.array([1.0, 3.6, 1.05])),
    }
    boards = {
        "table": [(0.0, 1.4, 0.77)],
        "fridge": [(3.0, 3.5, 0.35), (3.0, 3.5, 0.85)],
        "counter": [(0.0, 1.0, 0.96)],
    }
    y0 = {"table": 0.0, "fridge": 0.0, "counter": 3.0}
    homes = {"table": ["cup", "cereal"], "fridge": ["milk", "juice"], "counter": ["bread", "pot"]}
    memory = SpatialMemory()
    for k in range(n):
        place = ("table", "fridge", "counter")[k % 3]
        x0, x1, z = boards[place][int(rng.integers(len(boards[place])))]
        spot = [rng.uniform(x0, x1), y0[place] + rng.uniform(0.05, 0.5), z + 0.05]
        label = homes[place][int(rng.integers(2))]
        for action in ("putdown", "pickup"):
            memory.add(
                Observation.isotropic(
                    label, spot, 0.02, action, enclosed=place == "fridge", time=float(k)
                )
            )
    return memory, places


def test_ground_binds_a_place_of_several_clusters_and_keeps_its_parts(tmp_path: Path) -> None:
    memory, places = kitchen_memory(np.random.default_rng(0))
    locations = ("table", "fridge", "counter")
    table = ground(memory, KB, locations)
    assert table.model == "evidence"
    oracle = OracleTeacher(places)
    assert set(table.names()) == set(locations)
    for symbol in table.symbols:
        assert oracle.truth(symbol) == symbol.name
    parts = {s.name: table.parts(s.cluster) for s in table}
    assert parts["table"] and parts["fridge"]  # the long table and the two boards
    path = tmp_path / "symbols.json"
    table.save(path)
    data = json.loads(path.read_text())
    assert data["model"] == "evidence" and data["merged"]
    assert all("enclosed" in s and "known" in s for s in data["symbols"])
    back = SymbolTable.load(path)
    assert back.model == "evidence" and dict(back.merged) == dict(table.merged)
    fridge = back.get("fridge")
    assert fridge.known > 0 and fridge.enclosed == pytest.approx(fridge.known)
    # a teacher asked about every place says yes at once
    teacher = OracleTeacher(places)
    done = confirm(back, teacher, everything=True)
    assert teacher.questions == len(done.regions()) and done.names() == back.names()


def test_the_pool_model_is_the_papers_binding() -> None:
    memory, _ = kitchen_memory(np.random.default_rng(1))
    table = ground(memory, KB, ("table", "fridge", "counter"), model="pool")
    assert table.model == "pool" and not table.merged and table.threshold == 0.1
    assert len(table.symbols) <= 3 < len(table.regions())


def test_a_bad_model_is_refused(tmp_path: Path) -> None:
    memory, _ = kitchen_memory(np.random.default_rng(2), n=9)
    with pytest.raises(Exception, match="unknown grounding model 'vote'"):
        ground(memory, KB, ("table",), model="vote")
    table = ground(memory, KB, ("table", "fridge", "counter"))
    data = table.to_json() | {"model": "vote"}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SymbolFileError, match='expected "model" to be one of evidence, pool'):
        SymbolTable.load(path)


def test_settings_weigh_the_terms() -> None:
    food = cluster(3.0, 1.00, {"milk": 3.0}, enclosed=0.0)  # milk on an open surface
    rows = kb_rows(KB, {"milk"}, ("fridge", "table"))
    f = kb_containment(KB, ("fridge", "table"))
    plain = normalise(log_evidence([food], rows, ("fridge", "table"), f))
    no_containment = EvidenceSettings(containment=0.0)
    blind = normalise(log_evidence([food], rows, ("fridge", "table"), f, no_containment))
    assert plain[0, 1] > blind[0, 1]  # not having opened a door speaks for the table
