"""Teachers and the confirm loop: questions in prior order, answers recorded and counted."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from groundsym.gaussian import Cluster
from groundsym.grounding.binding import bind, uncertain
from groundsym.grounding.describe import describe_table
from groundsym.grounding.edits import add_location
from groundsym.grounding.pool import kb_functions, kb_rows
from groundsym.grounding.teacher import (
    Box,
    GroundTruthError,
    OracleTeacher,
    TeacherError,
    TerminalTeacher,
    confirm,
)
from groundsym.knowledge import KnowledgeBase
from groundsym.symbols import Answer, SymbolTable

KB = KnowledgeBase.default()
PLACES = {
    "fridge": Box(np.array([-0.3, -0.3, 0.5]), np.array([0.3, 0.3, 1.5])),
    "table": Box(np.array([1.5, -0.5, 0.7]), np.array([2.5, 0.5, 0.9])),
    "counter": Box(np.array([3.5, -0.5, 0.85]), np.array([4.5, 0.5, 1.0])),
    "shelf": Box(np.array([6.0, -0.3, 1.4]), np.array([6.8, 0.3, 1.6])),
}


def cluster_in(box: Box, members: dict[str, float], n: int = 4) -> Cluster:
    rng = np.random.default_rng(len(members) + n)
    means = rng.uniform(box.lo, box.hi, size=(n, 3))
    covs = np.repeat((np.eye(3) * 0.01**2)[None], n, axis=0)
    return Cluster.from_components(np.ones(n), means, covs, members)


def kitchen_table(locations: tuple[str, ...]) -> SymbolTable:
    clusters = [
        cluster_in(PLACES["fridge"], {"milk": 2.0, "beer": 1.0, "juice": 1.0}),
        cluster_in(PLACES["table"], {"cup": 3.0, "coffee": 1.0}),
        cluster_in(PLACES["counter"], {"bread": 1.0, "pot": 1.0, "dough": 1.0}),
        cluster_in(PLACES["shelf"], {"cereal": 1.0, "wine": 1.0}),
    ]
    labels = {m for c in clusters for m in c.members}
    return bind(clusters, locations, kb_rows(KB, labels, locations), kb_functions(KB, locations))


def test_oracle_answers_from_ground_truth_boxes() -> None:
    oracle = OracleTeacher(PLACES)
    table = kitchen_table(("fridge", "table", "counter", "shelf"))
    fridge = table.region("c0")
    assert oracle.truth(fridge) == "fridge"
    assert oracle.ask(fridge, "fridge") is True
    assert oracle.ask(fridge, "table") is False
    assert oracle.questions == 2


def test_confirm_asks_uncertain_clusters_in_prior_order_and_records_answers() -> None:
    locations = ("fridge", "table", "counter", "shelf")
    table = kitchen_table(locations)
    oracle = OracleTeacher(PLACES)
    done = confirm(table, oracle, everything=True)
    assert done.question_count() == oracle.questions
    assert done.answers[: len(table.answers)] == table.answers
    truth = {r.cluster: oracle.truth(r) for r in table.regions()}
    assert {s.name: s.cluster for s in done.symbols} == {
        name: cid for cid, name in truth.items() if name is not None
    }
    # the prior is good here: one question per cluster, and never more than uniform
    assert oracle.questions == 4
    uniform = OracleTeacher(PLACES)
    confirm(table, uniform, everything=True, order="uniform", rng=np.random.default_rng(1))
    assert uniform.questions >= oracle.questions


def test_a_no_moves_the_symbol_to_the_next_best_cluster() -> None:
    locations = ("fridge", "table", "counter", "shelf")
    table = kitchen_table(locations)
    wrong = table.get("counter").cluster
    answers = (Answer(wrong, "counter", False),)
    again = bind(
        [r.to_cluster(r.members) for r in table.regions()],
        locations,
        kb_rows(KB, {m for r in table.regions() for m in r.members}, locations),
        answers=answers,
    )
    assert "counter" not in again or again.get("counter").cluster != wrong


def test_confirmed_answers_survive_a_save_and_are_not_asked_again(tmp_path: Path) -> None:
    locations = ("fridge", "table", "counter", "shelf")
    table = confirm(kitchen_table(locations), OracleTeacher(PLACES), everything=True)
    table.save(tmp_path / "symbols.json")
    loaded = SymbolTable.load(tmp_path / "symbols.json")
    second = OracleTeacher(PLACES)
    again = confirm(loaded, second, everything=True)
    assert second.questions == 0
    assert again.names() == table.names()


def test_max_questions_bounds_the_loop() -> None:
    table = kitchen_table(("fridge", "table", "counter", "shelf"))
    oracle = OracleTeacher(PLACES)
    confirm(table, oracle, everything=True, max_questions=2)
    assert oracle.questions == 2


def test_terminal_teacher_asks_until_y_or_n() -> None:
    table = kitchen_table(("fridge", "table"))
    out = io.StringIO()
    teacher = TerminalTeacher(io.StringIO("maybe\ny\n"), out)
    assert teacher.ask(table.region("c0"), "fridge") is True
    text = out.getvalue()
    assert text.startswith("cluster c0: centre x ")
    assert "  holds: milk 2, beer 1, juice 1" in text
    assert "  reached: not known whether a door or drawer was opened" in text
    assert text.count("is this cluster the fridge? [y/n] ") == 2
    assert "please answer y or n" in text
    with pytest.raises(TeacherError) as error:
        TerminalTeacher(io.StringIO(""), io.StringIO()).ask(table.region("c0"), "table")
    assert str(error.value) == (
        "no answer to 'is this cluster the table?' (end of input); "
        "answer y or n, or let a scripted teacher answer from a ground-truth file"
    )


def test_oracle_file_and_its_errors(tmp_path: Path) -> None:
    path = tmp_path / "truth.json"
    path.write_text(json.dumps({"places": {"fridge": {"min": [0, 0, 0], "max": [1, 1, 1]}}}))
    assert set(OracleTeacher.load(path).places) == {"fridge"}
    path.write_text(json.dumps({"table": {"lo": [0, 0, 0], "hi": [1, 1, 1]}}))
    assert OracleTeacher.load(path).places["table"].hi.tolist() == [1.0, 1.0, 1.0]
    path.write_text(json.dumps({"fridge": {"min": [0, 0, 0]}}))
    with pytest.raises(GroundTruthError) as error:
        OracleTeacher.load(path)
    assert str(error.value) == (
        f'{path}: expected place \'fridge\' to be {{"min": [x, y, z], "max": [x, y, z]}}'
    )
    with pytest.raises(ValueError, match="must be >= low"):
        Box(np.ones(3), np.zeros(3))


def test_uniform_order_needs_a_generator() -> None:
    with pytest.raises(ValueError, match="needs a numpy Generator"):
        confirm(kitchen_table(("fridge", "table")), OracleTeacher(PLACES), order="uniform")


def test_by_default_only_uncertain_bindings_are_asked_about() -> None:
    clusters = [
        cluster_in(PLACES["fridge"], {"milk": 2.0, "beer": 1.0, "juice": 1.0}),
        cluster_in(PLACES["table"], {"cup": 3.0, "coffee": 1.0}),
        cluster_in(PLACES["shelf"], {"cereal": 1.0, "wine": 1.0}),
    ]
    locations = ("fridge", "table")
    labels = {m for c in clusters for m in c.members}
    table = bind(clusters, locations, kb_rows(KB, labels, locations))
    # the shelf's cereal and wine look like a table too: the table's margin is small
    assert uncertain(table) == [table.get("table").cluster]
    oracle = OracleTeacher(PLACES)
    done = confirm(table, oracle, merge=False)
    assert done.answers == (Answer(table.get("table").cluster, "table", True),)
    assert oracle.questions == 1
    assert uncertain(done) == []
    # by default the unnamed cluster is also asked whether it is part of a bound symbol,
    # the most probable first
    merged = confirm(table, OracleTeacher(PLACES))
    assert merged.answers == (
        Answer(table.get("table").cluster, "table", True),
        Answer(table.unnamed[0].cluster, "table", False),
        Answer(table.unnamed[0].cluster, "fridge", False),
    )


def test_a_place_split_in_two_clusters_is_merged_by_the_teacher(tmp_path: Path) -> None:
    low = Box(np.array([-0.3, -0.3, 0.4]), np.array([0.3, 0.3, 0.5]))
    high = Box(np.array([-0.3, -0.3, 1.4]), np.array([0.3, 0.3, 1.5]))
    clusters = [
        cluster_in(low, {"milk": 2.0, "beer": 1.0}),
        cluster_in(PLACES["table"], {"cup": 3.0, "coffee": 1.0}),
        cluster_in(high, {"juice": 1.0, "milk": 1.0}, n=3),
    ]
    locations = ("fridge", "table", "cupboard")
    labels = {m for c in clusters for m in c.members}
    table = bind(clusters, locations, kb_rows(KB, labels, locations), kb_functions(KB, locations))
    first = table.get("fridge").cluster
    (second,) = [u.cluster for u in table.unnamed]  # the other shelf stays unnamed
    oracle = OracleTeacher({"fridge": PLACES["fridge"], "table": PLACES["table"]})
    done = confirm(table, oracle, everything=True)
    fridge = done.get("fridge")
    assert fridge.cluster == first
    assert len(fridge.weights) == 4 + 3  # both shelves
    assert fridge.members == {"milk": 3.0, "beer": 1.0, "juice": 1.0}
    assert done.merged == {second: first}
    assert done.unnamed == ()
    assert done.locate(clusters[0].mean) == "fridge"
    assert done.locate(clusters[2].mean) == "fridge"
    assert Answer(second, "fridge", True) in done.answers
    assert second not in done.matrix
    # the merge survives a save and a rebinding with one more location
    assert "fridge        " + f"{first}+{second}" in describe_table(done)
    done.save(tmp_path / "symbols.json")
    loaded = SymbolTable.load(tmp_path / "symbols.json")
    assert loaded.merged == {second: first}
    assert len(loaded.get("fridge").weights) == 7
    again = add_location(loaded, KB, "shelf")
    assert len(again.get("fridge").weights) == 7
    assert again.merged == {second: first}


def test_a_name_without_a_column_is_bound_by_the_teacher() -> None:
    locations = ("fridge", "table", "counter")
    table = kitchen_table(locations)
    truth = OracleTeacher(PLACES).truth
    shelf_cluster = next(r.cluster for r in table.regions() if truth(r) == "shelf")
    # Table I thinks cereal and wine are table things: the table is bound to the shelf
    assert table.get("table").cluster == shelf_cluster
    pantry = add_location(table, KB, "pantry")  # the knowledge base has no column for it
    assert "pantry" not in pantry
    places = {name: box for name, box in PLACES.items() if name != "shelf"}
    places["pantry"] = PLACES["shelf"]
    oracle = OracleTeacher(places)
    done = confirm(pantry, oracle)
    assert done.get("pantry").cluster == shelf_cluster
    assert Answer(shelf_cluster, "pantry", True) in done.answers
    assert truth(done.region(done.get("table").cluster)) == "table"


def test_the_terminal_teacher_shows_neighbours_and_draws_each_question(tmp_path: Path) -> None:
    table = kitchen_table(("fridge", "table", "counter"))
    out = io.StringIO()
    teacher = TerminalTeacher(io.StringIO("n\ny\n"), out, table, tmp_path)
    first, second = table.regions()[0], table.regions()[1]
    assert teacher.ask(first, "table") is False
    assert teacher.ask(second, "fridge") is True
    text = out.getvalue()
    assert "  near: " in text and " m from the " in text
    pictures = sorted(p.name for p in tmp_path.iterdir())
    assert pictures == [
        f"question-01-{first.cluster}-table.png",
        f"question-02-{second.cluster}-fridge.png",
    ]
    assert (tmp_path / pictures[0]).read_bytes()[:4] == b"\x89PNG"
    assert f"  picture: {tmp_path / pictures[0]}" in text
