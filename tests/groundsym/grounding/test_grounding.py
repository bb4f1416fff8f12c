"""The opinion pool, negative evidence, the optimal assignment and the margin rule."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.gaussian import Cluster
from groundsym.grounding.answers import carry_answers
from groundsym.grounding.assignment import BIND_THRESHOLD, assign, margins
from groundsym.grounding.binding import (
    GroundingError,
    bind,
    bind_matrix,
    check_locations,
    table_clusters,
    table_matrix,
    uncertain,
)
from groundsym.grounding.edits import add_location, suggest_names
from groundsym.grounding.pool import kb_functions, kb_rows, opinion_pool, probability_matrix
from groundsym.grounding.query import ground
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.symbols import Answer, SymbolTable

TABLE_I = KnowledgeBase.default()


def cluster_at(x: float, members: dict[str, float], n: int = 3) -> Cluster:
    means = np.array([[x + 0.05 * i, 0.0, 0.8] for i in range(n)])
    covs = np.repeat((np.eye(3) * 0.01**2)[None], n, axis=0)
    return Cluster.from_components(np.ones(n), means, covs, members)


def test_fridge_cluster_of_beer_juice_milk_gives_the_papers_053() -> None:
    locations = TABLE_I.location_names()
    assert len(locations) == 11
    rows = kb_rows(TABLE_I, ["beer", "juice", "milk"], locations)
    pooled = opinion_pool({"beer": 1.0, "juice": 1.0, "milk": 1.0}, rows, locations)
    by_hand = (0.6045 + 0.6064 + 0.3832) / 3
    assert pooled["fridge"] == pytest.approx(by_hand, abs=1e-4)
    assert round(pooled["fridge"], 2) == 0.53
    assert sum(pooled.values()) == pytest.approx(1.0, abs=1e-3)


def test_pool_weights_members_by_their_memory_weight() -> None:
    rows = {"a": {"x": 0.8, "y": 0.2}, "b": {"x": 0.0, "y": 1.0}}
    pooled = opinion_pool({"a": 3.0, "b": 1.0}, rows, ["x", "y"])
    assert pooled == pytest.approx({"x": 0.6, "y": 0.4})


def test_pool_restricts_each_row_to_the_locations_asked_eq6() -> None:
    rows = {"a": {"x": 0.4, "y": 0.4, "z": 0.2}}
    assert opinion_pool({"a": 1.0}, rows, ["x", "y"]) == pytest.approx({"x": 0.5, "y": 0.5})


def test_members_without_knowledge_give_no_opinion() -> None:
    rows = {"a": {"x": 1.0, "y": 0.0}, "zero": {"x": 0.0, "y": 0.0}}
    assert opinion_pool({"a": 1.0, "ghost": 5.0, "zero": 2.0}, rows, ["x", "y"]) == {
        "x": 1.0,
        "y": 0.0,
    }
    assert opinion_pool({"ghost": 1.0}, rows, ["x", "y"]) == {"x": 0.0, "y": 0.0}


def test_negative_evidence_a_cluster_of_cups_is_not_the_fridge() -> None:
    locations = TABLE_I.location_names()
    rows = kb_rows(TABLE_I, ["cup", "milk"], locations)
    cups = opinion_pool({"cup": 5.0}, rows, locations)
    with_milk = opinion_pool({"cup": 5.0, "milk": 1.0}, rows, locations)
    assert cups["fridge"] < 0.01
    assert max(cups, key=cups.__getitem__) == "table"
    # one milk raises the fridge, five cups keep it low
    assert cups["fridge"] < with_milk["fridge"] < 0.1


def test_assignment_is_optimal_not_greedy() -> None:
    matrix = np.array([[0.5, 0.45], [0.9, 0.2]])
    # both rows prefer column 0; the optimum gives it to row 1
    assert assign(matrix) == {0: 1, 1: 0}


def test_assignment_drops_pairs_below_the_threshold_and_leaves_clusters_unnamed() -> None:
    matrix = np.array([[0.9, 0.05], [0.8, 0.09], [0.1, 0.6]])
    assert assign(matrix, threshold=BIND_THRESHOLD) == {0: 0, 2: 1}
    assert assign(matrix, threshold=0.0) == {0: 0, 2: 1}
    assert assign(matrix, threshold=0.95) == {}


def test_teacher_answers_constrain_the_assignment() -> None:
    matrix = np.array([[0.9, 0.1], [0.2, 0.8]])
    assert assign(matrix, yes=[(0, 1)]) == {0: 1, 1: 0}
    # without (0, 0) the best is to leave cluster 0 unnamed: 0.8 beats 0.1 + 0.2
    assert assign(matrix, no=[(0, 0)]) == {1: 1}
    assert assign(matrix, no=[(0, 0), (1, 1)]) == {0: 1, 1: 0}
    # a confirmed pair is kept even below the threshold
    assert assign(matrix, threshold=0.5, yes=[(1, 0)]) == {1: 0}


def test_margin_is_to_the_strongest_competitor_for_cluster_or_symbol() -> None:
    matrix = np.array([[0.6, 0.3], [0.5, 0.1]])
    binding = assign(matrix)
    assert binding == {0: 1, 1: 0}  # 0.3 + 0.5 beats 0.6 + 0.1
    result = margins(matrix, binding)
    assert result[0] == pytest.approx(0.3 - 0.6)
    assert result[1] == pytest.approx(0.5 - 0.6)


def test_bind_reports_the_full_matrix_and_names_clusters() -> None:
    fridge = cluster_at(0.0, {"beer": 1.0, "juice": 1.0, "milk": 1.0})
    table = cluster_at(2.0, {"cup": 2.0, "coffee": 1.0, "bread": 1.0})
    cups = cluster_at(4.0, {"cup": 1.0})
    locations = ["fridge", "table"]
    rows = kb_rows(TABLE_I, ["beer", "juice", "milk", "cup", "coffee", "bread"], locations)
    result = bind([fridge, table, cups], locations, rows, kb_functions(TABLE_I, locations))
    assert result.names() == ("fridge", "table")
    assert result.get("fridge").cluster == "c0"
    assert result.get("fridge").function == "in"
    assert result.get("table").function == "on"
    assert [u.cluster for u in result.unnamed] == ["c2"]
    assert set(result.matrix) == {"c0", "c1", "c2"}
    matrix = probability_matrix([fridge, table, cups], rows, locations)
    assert result.matrix["c2"]["table"] == pytest.approx(matrix[2, 1])
    assert result.get("fridge").probability == pytest.approx(matrix[0, 0])


def test_uncertain_lists_bindings_with_small_margins_until_confirmed() -> None:
    a = cluster_at(0.0, {"milk": 1.0})  # fridge 0.52 vs table 0.48 over {fridge, table}
    b = cluster_at(2.0, {"cup": 1.0})
    locations = ["fridge", "table"]
    rows = kb_rows(TABLE_I, ["milk", "cup"], locations)
    result = bind([a, b], locations, rows)
    assert result.get("fridge").cluster == "c0"
    assert uncertain(result, margin=0.15) == ["c0"]
    confirmed = bind([a, b], locations, rows, answers=[Answer("c0", "fridge", True)])
    assert uncertain(confirmed, margin=0.15) == []


def test_borrowed_column_counts_like_its_source() -> None:
    rows = kb_rows(TABLE_I, ["cereal"], ["shelf", "shelf-2"], like={"shelf-2": "shelf"})
    assert rows["cereal"] == pytest.approx({"shelf": 0.5, "shelf-2": 0.5})
    none = kb_rows(TABLE_I, ["cereal"], ["cupboard", "attic"])
    assert none["cereal"] == pytest.approx({"cupboard": 1.0, "attic": 0.0})


@pytest.mark.parametrize(
    ("locations", "message"),
    [
        ([], "expected at least one location to ground, got none"),
        (
            ["Fridge"],
            "expected lower-case PDDL location names, got 'Fridge'; "
            "write names like 'fridge' or 'shelf-2'",
        ),
        (["table", "table"], "location 'table' is given twice"),
    ],
)
def test_bad_location_sets_are_refused(locations: list[str], message: str) -> None:
    with pytest.raises(GroundingError) as error:
        check_locations(locations)
    assert str(error.value) == message


def three_places() -> list[Cluster]:
    return [
        cluster_at(0.0, {"beer": 1.0, "juice": 1.0, "milk": 1.0}),
        cluster_at(2.0, {"cup": 2.0, "coffee": 1.0}),
        cluster_at(4.0, {"cereal": 1.0, "wine": 1.0}),
    ]


def bound(locations: list[str]) -> SymbolTable:
    clusters = three_places()
    labels = {m for c in clusters for m in c.members}
    return bind(
        clusters, locations, kb_rows(TABLE_I, labels, locations), kb_functions(TABLE_I, locations)
    )


def test_adding_a_location_binds_it_and_keeps_the_others() -> None:
    table = bound(["fridge", "table"])
    assert [u.cluster for u in table.unnamed] == ["c2"]
    more = add_location(table, TABLE_I, "shelf")
    assert more.locations == ("fridge", "table", "shelf")
    assert more.get("shelf").cluster == "c2"
    assert more.get("shelf").function == "on"
    assert more.get("fridge").cluster == "c0"
    assert more.get("table").cluster == "c1"
    assert set(more.matrix["c2"]) == {"fridge", "table", "shelf"}


def test_a_new_name_borrows_the_column_of_like_or_waits_for_the_teacher() -> None:
    table = bound(["fridge", "table"])
    borrowed = add_location(table, TABLE_I, "shelf-2", like="shelf")
    assert borrowed.get("shelf-2").cluster == "c2"
    assert borrowed.like == {"shelf-2": "shelf"}
    alone = add_location(table, TABLE_I, "pantry")
    assert "pantry" not in alone
    assert alone.matrix["c2"]["pantry"] == 0.0
    taught = confirm_pair(alone, "c2", "pantry")
    assert taught.get("pantry").cluster == "c2"
    with pytest.raises(GroundingError) as error:
        add_location(table, TABLE_I, "fridge")
    assert str(error.value) == (
        "location 'fridge' is already in the table's set (fridge, table); choose another name"
    )
    with pytest.raises(GroundingError) as error:
        add_location(table, TABLE_I, "shelf", like="table")
    assert str(error.value) == (
        "location 'shelf' has its own column in the knowledge base; add it without "
        "borrowing another location's column"
    )


def confirm_pair(table: SymbolTable, cid: str, name: str) -> SymbolTable:
    return bind_matrix(
        table_clusters(table),
        table_matrix(table)[1],
        table.locations,
        table.functions,
        ids=[r.cluster for r in table.regions()],
        answers=[*table.answers, Answer(cid, name, True)],
    )


def test_suggest_offers_unnamed_clusters_the_best_remaining_name() -> None:
    table = bound(["fridge", "table"])
    offers = suggest_names(table, TABLE_I)
    assert len(offers) == 1
    cid, name, p = offers[0]
    assert cid == "c2"
    everything = TABLE_I.location_names()
    pooled = opinion_pool(
        {"cereal": 1.0, "wine": 1.0}, kb_rows(TABLE_I, ["cereal", "wine"], everything), everything
    )
    remaining = {s: v for s, v in pooled.items() if s not in ("fridge", "table")}
    assert name == max(remaining, key=remaining.__getitem__)
    assert p == pytest.approx(remaining[name])
    assert suggest_names(bound(["fridge", "table", "shelf"]), TABLE_I) == []


def test_classes_the_knowledge_base_lacks_answer_through_the_ontology() -> None:
    rows = kb_rows(TABLE_I, ["plate", "cup", "no-such-thing"], ["fridge", "table"])
    assert set(rows) == {"plate", "cup"}
    assert rows["plate"] == pytest.approx(rows["cup"])  # tableware: pooled over cup


def test_ground_reads_only_support_locations_of_memory() -> None:
    memory = SpatialMemory()
    rng = np.random.default_rng(0)
    for i in range(6):
        for label, x in (("milk", 0.0), ("cup", 2.0)):
            spot = np.array([x + 0.05 * i, 0.0, 1.0])
            memory.add(Observation.isotropic(label, spot + rng.normal(0, 0.01, 3), 0.01, "putdown"))
    memory.add(Observation.isotropic("cup", [5.0, 5.0, 0.5], 0.01, "seen"))
    table = ground(memory, TABLE_I, ["fridge", "table"])
    assert set(table.names()) == {"fridge", "table"}
    assert table.locate([0.1, 0.0, 1.0]) == "fridge"
    assert len(table.regions()) == 2
    assert len(ground(memory, TABLE_I, ["fridge", "table"], include_seen=True).regions()) == 3
    assert len(ground(memory, TABLE_I, ["fridge", "table"], clusters=1).regions()) == 1
    with pytest.raises(GroundingError) as error:
        ground(SpatialMemory(), TABLE_I)
    assert str(error.value) == (
        "expected support locations in memory, found none; add pickup or putdown "
        "observations with `groundsym memory add`"
    )


rows_strategy = st.dictionaries(
    st.sampled_from(["a", "b", "c"]),
    st.fixed_dictionaries({s: st.floats(0.0, 1.0) for s in ("x", "y", "z")}),
    min_size=1,
)


@settings(deadline=None, max_examples=60)
@given(
    rows=rows_strategy,
    weights=st.dictionaries(st.sampled_from(["a", "b", "c", "d"]), st.floats(0.01, 100.0)),
    scale=st.floats(0.1, 10.0),
)
def test_pool_is_a_convex_combination_of_the_members_rows(
    rows: dict[str, dict[str, float]], weights: dict[str, float], scale: float
) -> None:
    locations = ["x", "y", "z"]
    pooled = opinion_pool(weights, rows, locations)
    voters = [o for o in weights if o in rows and sum(rows[o].values()) > 0]
    if not voters:
        assert pooled == {"x": 0.0, "y": 0.0, "z": 0.0}
        return
    assert sum(pooled.values()) == pytest.approx(1.0)
    for s in locations:
        shares = [rows[o][s] / sum(rows[o].values()) for o in voters]
        assert min(shares) - 1e-9 <= pooled[s] <= max(shares) + 1e-9
    scaled = opinion_pool({o: w * scale for o, w in weights.items()}, rows, locations)
    assert scaled == pytest.approx(pooled)


def test_answers_follow_their_place_and_are_dropped_when_it_moved() -> None:
    old = bound(["fridge", "table"])
    answered = bind_matrix(
        table_clusters(old),
        table_matrix(old)[1],
        old.locations,
        ids=[r.cluster for r in old.regions()],
        answers=[Answer("c0", "fridge", True), Answer("c2", "table", False)],
    )
    moved_table = cluster_at(9.0, {"cup": 2.0, "coffee": 1.0})
    same_fridge = cluster_at(0.01, {"beer": 2.0, "juice": 1.0, "milk": 1.0})
    same_shelf = cluster_at(4.0, {"cereal": 1.0})
    carried = carry_answers(answered, [moved_table, same_shelf, same_fridge])
    assert carried == [Answer("c2", "fridge", True), Answer("c1", "table", False)]
    assert carry_answers(answered, [moved_table]) == []
