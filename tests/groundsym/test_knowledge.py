"""The knowledge base: eq. 5/6, preposition shares, the default tables, the ontology fallback."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import ClassVar

import pytest
from hypothesis import given
from hypothesis import strategies as st

from groundsym.errors import KnowledgeBaseError, UnknownNameError
from groundsym.knowledge import (
    KnowledgeBase,
    KnowledgeFileError,
    KnowledgeValueError,
    Source,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "corpus"


def table_one() -> dict[str, dict[str, float]]:
    with (DATA / "table1_p_location_given_object.csv").open(newline="") as fh:
        return {
            row.pop("object"): {k: float(v or 0) for k, v in row.items()}
            for row in csv.DictReader(fh)
        }


def table_two() -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    with (DATA / "table2_prepositions.csv").open(newline="") as fh:
        for row in csv.DictReader(fh):
            out[row["location"]] = {
                row[f"{r}_preposition"]: float(row[f"{r}_share"])
                for r in ("first", "second")
                if row[f"{r}_preposition"]
            }
    return out


def counted() -> KnowledgeBase:
    return KnowledgeBase(
        objects=("milk", "juice", "cup"),
        locations={"fridge": ("fridge", "refrigerator"), "table": ("table",), "oven": ("oven",)},
        counts={"milk": {"fridge": 6, "table": 2}, "juice": {"fridge": 3, "table": 1}, "cup": {}},
        object_totals={"milk": 20, "juice": 4, "cup": 7},
        preposition_shares={"fridge": {"in": 0.75, "from": 0.25}, "table": {"on": 1.0}},
        pair_preposition_shares={"milk": {"fridge": {"in": 1.0}}},
        lines_read=10,
        sources=(Source("a.gz", 10),),
    )


class SmallOntology:
    """parent links: drink -> food -> thing; milk, juice -> drink; soda -> drink; mug -> ware."""

    PARENTS: ClassVar[dict[str, str | None]] = {
        "thing": None,
        "food": "thing",
        "drink": "food",
        "milk": "drink",
        "juice": "drink",
        "soda": "drink",
        "ware": "thing",
        "mug": "ware",
        "rock": "mineral",
        "mineral": None,
    }

    def parent(self, cls: str) -> str | None:
        return self.PARENTS[cls]

    def descendants(self, cls: str) -> tuple[str, ...]:
        out: list[str] = []
        for c in self.PARENTS:
            p = self.PARENTS[c]
            while p is not None:
                if p == cls:
                    out.append(c)
                    break
                p = self.PARENTS[p]
        return tuple(out)

    def __contains__(self, cls: object) -> bool:
        return cls in self.PARENTS


# -- the default knowledge base ------------------------------------------------------------


def test_default_reproduces_table_one_exactly() -> None:
    kb = KnowledgeBase.default()
    expected = table_one()
    assert kb.objects == tuple(expected)
    assert kb.location_names() == tuple(next(iter(expected.values())))
    for obj, row in expected.items():
        assert kb.p_restricted(obj) == row


def test_default_reproduces_table_two_exactly() -> None:
    kb = KnowledgeBase.default()
    for loc, shares in table_two().items():
        assert kb.prepositions(loc) == shares
        assert list(kb.prepositions(loc)) == list(shares)  # largest first


def test_default_fridge_has_both_surface_words_and_no_counts() -> None:
    kb = KnowledgeBase.default()
    assert kb.locations["fridge"] == ("fridge", "refrigerator")
    assert kb.locations["table"] == ("table",)
    assert not kb.has_counts
    with pytest.raises(KnowledgeBaseError, match="needs corpus counts"):
        kb.p_loc_given_obj("milk")


def test_default_restricted_renormalises_the_stored_row() -> None:
    kb = KnowledgeBase.default()
    p = kb.p_restricted("milk", ["fridge", "table"])
    assert list(p) == ["fridge", "table"]
    assert p["fridge"] == pytest.approx(0.3832 / (0.3832 + 0.3586))
    assert sum(p.values()) == pytest.approx(1.0)


def test_restricted_to_locations_with_nothing_is_all_zero() -> None:
    kb = KnowledgeBase.default()
    assert kb.p_restricted("beer", ["dishwasher", "drawer"]) == {"dishwasher": 0.0, "drawer": 0.0}


def test_function_rule_on_default() -> None:
    kb = KnowledgeBase.default()
    functions = {loc: kb.function(loc) for loc in kb.location_names()}
    assert {loc for loc, f in functions.items() if f == "on"} == {"counter", "shelf", "table"}
    assert functions["fridge"] == "in"


# -- counts: eq. 5 and eq. 6 ---------------------------------------------------------------


def test_eq5_divides_by_the_whole_vocabulary_total() -> None:
    kb = counted()
    assert kb.p_loc_given_obj("milk") == {"fridge": 6 / 20, "table": 2 / 20, "oven": 0.0}
    assert kb.p_loc_given_obj("cup") == {"fridge": 0.0, "table": 0.0, "oven": 0.0}


def test_eq6_divides_by_the_sum_over_l() -> None:
    kb = counted()
    assert kb.p_restricted("milk") == {"fridge": 6 / 8, "table": 2 / 8, "oven": 0.0}
    assert kb.p_restricted("milk", ["table", "oven"]) == {"table": 1.0, "oven": 0.0}
    assert kb.p_restricted("milk", ["oven"]) == {"oven": 0.0}
    assert kb.p_restricted("cup") == {"fridge": 0.0, "table": 0.0, "oven": 0.0}


def test_unknown_names_say_what_is_known() -> None:
    kb = counted()
    with pytest.raises(UnknownNameError) as err:
        kb.p_restricted("milck")
    assert (
        str(err.value) == "unknown object 'milck' (known: cup, juice, milk). Did you mean 'milk'?"
    )
    with pytest.raises(UnknownNameError) as err2:
        kb.p_restricted("milk", ["fridge", "frige"])
    assert str(err2.value) == (
        "unknown location 'frige' (known: fridge, oven, table). Did you mean 'fridge'?"
    )
    with pytest.raises(UnknownNameError):
        kb.prepositions("sink")


def test_prepositions_and_pair_prepositions() -> None:
    kb = counted()
    assert kb.prepositions("fridge") == {"in": 0.75, "from": 0.25}
    assert kb.prepositions("oven") == {}
    assert kb.pair_prepositions("milk", "fridge") == {"in": 1.0}
    assert kb.pair_prepositions("juice", "fridge") == {}
    assert kb.function("oven") == "on"  # no evidence: a surface
    assert kb.function("fridge") == "in"


def test_save_load_round_trip_and_schema(tmp_path: Path) -> None:
    kb = counted()
    path = kb.save(tmp_path / "kb.json")
    data = json.loads(path.read_text())
    assert set(data) >= {
        "objects",
        "locations",
        "counts",
        "object_totals",
        "p_loc_given_obj",
        "p_restricted",
        "prepositions",
        "lines_read",
        "malformed_lines",
        "malformed_checked",
        "sources",
    }
    assert data["malformed_checked"] == "candidate lines"
    assert data["counts"]["cup"] == {"fridge": 0, "table": 0, "oven": 0}
    assert data["p_loc_given_obj"]["milk"]["fridge"] == 0.3
    assert data["p_restricted"]["juice"] == {"fridge": 0.75, "table": 0.25, "oven": 0.0}
    assert data["sources"] == [{"path": "a.gz", "lines": 10}]
    again = KnowledgeBase.load(path)
    assert again.to_json() == kb.to_json()
    assert list(tmp_path.iterdir()) == [path]  # no temporary left behind


def test_malformed_checked_round_trips_and_defaults_to_candidate_lines(tmp_path: Path) -> None:
    path = tmp_path / "kb.json"
    kb = KnowledgeBase(
        objects=("milk",),
        locations={"fridge": ("fridge",)},
        counts={"milk": {"fridge": 1}},
        malformed_lines=4,
        malformed_checked="every line",
    )
    kb.save(path)
    assert KnowledgeBase.load(path).malformed_checked == "every line"
    data = json.loads(path.read_text())
    del data["malformed_checked"]  # a file written before the key existed
    path.write_text(json.dumps(data))
    again = KnowledgeBase.load(path)
    assert (again.malformed_lines, again.malformed_checked) == (4, "candidate lines")


def test_default_round_trips(tmp_path: Path) -> None:
    kb = KnowledgeBase.default()
    again = KnowledgeBase.load(kb.save(tmp_path / "d.json"))
    assert again.to_json() == kb.to_json()


# -- the ontology fallback -----------------------------------------------------------------


def test_answer_direct() -> None:
    kb = counted()
    ans = kb.answer("milk", ["fridge", "table"])
    assert ans.probabilities == {"fridge": 0.75, "table": 0.25}
    assert ans.source == "knowledge base"


def test_answer_missing_object_pools_counts_of_the_parent_class() -> None:
    kb = counted()
    ans = kb.answer("soda", ontology=SmallOntology())
    # drink has milk (6, 2, 0) and juice (3, 1, 0): pooled 9, 3, 0
    assert ans.probabilities == {"fridge": 9 / 12, "table": 3 / 12, "oven": 0.0}
    assert ans.source == "ontology: class 'drink' above 'soda', pooled over milk, juice"
    assert ans.pooled == ("milk", "juice")
    assert ans.via == "drink"


def test_answer_class_name_pools_its_own_descendants() -> None:
    ans = counted().answer("food", ["fridge", "table"], ontology=SmallOntology())
    assert ans.source == "ontology: class 'food', pooled over milk, juice"
    assert ans.probabilities == {"fridge": 0.75, "table": 0.25}


def test_answer_climbs_until_a_class_has_known_objects() -> None:
    # mug -> ware (nothing known) -> thing (milk, juice known; cup is not in the ontology)
    ans = counted().answer("mug", ontology=SmallOntology())
    assert ans.via == "thing"
    assert ans.pooled == ("milk", "juice")


def test_answer_without_counts_averages_the_rows() -> None:
    kb = KnowledgeBase.default()
    ans = kb.answer("soda", ["fridge", "table"], ontology=SmallOntology())
    milk = kb.p_restricted("milk", ["fridge", "table"])
    juice = kb.p_restricted("juice", ["fridge", "table"])
    assert ans.probabilities["fridge"] == pytest.approx((milk["fridge"] + juice["fridge"]) / 2)
    assert sum(ans.probabilities.values()) == pytest.approx(1.0)


def test_answer_fails_without_ontology_or_known_ancestor() -> None:
    kb = counted()
    with pytest.raises(UnknownNameError, match="unknown object 'soda'"):
        kb.answer("soda")
    with pytest.raises(UnknownNameError, match="unknown object 'rock'"):
        kb.answer("rock", ontology=SmallOntology())
    with pytest.raises(UnknownNameError, match="unknown object 'sofa'"):
        kb.answer("sofa", ontology=SmallOntology())


# -- validation ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"objects": ()}, "a knowledge base needs at least one object, got none"),
        ({"objects": ("milk", "milk")}, "object 'milk' is listed twice; list each object once"),
        ({"locations": {}}, "a knowledge base needs at least one location, got none"),
        (
            {"locations": {"fridge": ()}},
            "location 'fridge': expected one or more non-empty surface words, got []",
        ),
        (
            {"counts": {"milk": {"fridge": -1}}},
            "counts['milk']['fridge']: expected a non-negative integer below 10^18, got -1",
        ),
        (
            {"counts": {"milk": {"fridge": 10**26}}},
            "counts['milk']['fridge']: expected a non-negative integer below 10^18, "
            "got 100000000000000000000000000",
        ),
        (
            {"counts": {"tea": {"fridge": 1}}},
            "counts: unknown object 'tea' (known: milk)",
        ),
        (
            {"counts": {"milk": {"fridge": 5}}, "object_totals": {"milk": 4}},
            "object_totals['milk'] = 4 is smaller than the sum of its location counts (5): "
            "N_obj counts every location of the vocabulary, so it can only be larger",
        ),
        (
            {"counts": None, "table": {"milk": {"fridge": 1.5}}},
            "table['milk']['fridge']: expected a number in [0, 1], got 1.5",
        ),
        (
            {"counts": None, "table": {}},
            "table: expected a row for every object, object 'milk' has none",
        ),
        (
            {"counts": None},
            "a knowledge base needs counts or a table of P_L(loc|obj), got neither",
        ),
        (
            {"preposition_shares": {"fridge": {"in": 2}}},
            "prepositions['fridge']['in']: expected a number in [0, 1], got 2",
        ),
        ({"lines_read": -3}, "lines_read: expected a non-negative integer, got -3"),
        (
            {"malformed_checked": "all"},
            "malformed_checked: expected one of 'candidate lines', 'every line', got 'all'",
        ),
    ],
)
def test_validation(kwargs: dict[str, object], message: str) -> None:
    base: dict[str, object] = {
        "objects": ("milk",),
        "locations": {"fridge": ("fridge",)},
        "counts": {"milk": {"fridge": 1}},
    }
    base.update(kwargs)
    with pytest.raises(KnowledgeValueError) as err:
        KnowledgeBase(**base)  # type: ignore[arg-type]
    assert str(err.value) == message
    assert isinstance(err.value, ValueError)


def test_load_reports_bad_json_with_place(tmp_path: Path) -> None:
    path = tmp_path / "kb.json"
    path.write_text('{"objects": ["milk",\n  ]}\n')
    with pytest.raises(KnowledgeFileError) as err:
        KnowledgeBase.load(path)
    assert str(err.value) == (
        f"{path}:2:3: expected a JSON knowledge base, expecting value\n      ]}}\n      ^"
    )


def test_load_reports_missing_key_and_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "kb.json"
    path.write_text('{"objects": ["milk"]}')
    with pytest.raises(KnowledgeFileError) as err:
        KnowledgeBase.load(path)
    assert str(err.value) == (
        f"{path}: expected the key 'locations' of a groundsym knowledge base, found none; "
        "regenerate the file with `groundsym corpus count`"
    )
    with pytest.raises(KnowledgeBaseError, match="no such knowledge base file"):
        KnowledgeBase.load(tmp_path / "missing.json")


def test_load_reports_inconsistent_content(tmp_path: Path) -> None:
    path = tmp_path / "kb.json"
    data = counted().to_json()
    data["counts"]["milk"]["sink"] = 3
    path.write_text(json.dumps(data))
    with pytest.raises(KnowledgeFileError) as err:
        KnowledgeBase.load(path)
    assert str(err.value).startswith(f"{path}: counts['milk']: unknown location 'sink'")


def test_answer_with_the_shipped_ontology() -> None:
    from groundsym.ontology import Ontology

    kb, onto = KnowledgeBase.default(), Ontology.default()
    mug = kb.answer("mug", ["fridge", "table"], ontology=onto)
    assert mug.via == onto.parent("mug")
    assert mug.pooled == ("cup",)
    assert mug.probabilities == kb.p_restricted("cup", ["fridge", "table"])
    tea = kb.answer("tea", ontology=onto)
    assert tea.via == "drink"
    assert set(tea.pooled) == {"beer", "coffee", "juice", "wine"}
    assert tea.source == f"ontology: class 'drink' above 'tea', pooled over {', '.join(tea.pooled)}"
    assert sum(tea.probabilities.values()) == pytest.approx(1.0)


def test_load_reports_a_malformed_entry(tmp_path: Path) -> None:
    path = tmp_path / "kb.json"
    data = counted().to_json()
    data["sources"] = [{"lines": 3}]
    path.write_text(json.dumps(data))
    with pytest.raises(KnowledgeFileError) as err:
        KnowledgeBase.load(path)
    assert str(err.value) == (
        f"{path}: expected a groundsym knowledge base, found a malformed entry ('path'); "
        "regenerate the file with `groundsym corpus count`"
    )


@given(
    counts=st.lists(st.integers(0, 1000), min_size=4, max_size=4),
    extra=st.integers(0, 1000),
    subset=st.sets(st.sampled_from(["a", "b", "c", "d"]), min_size=1),
)
def test_eq6_is_eq5_renormalised_over_l(counts: list[int], extra: int, subset: set[str]) -> None:
    locs = ("a", "b", "c", "d")
    kb = KnowledgeBase(
        objects=("o",),
        locations={loc: (loc,) for loc in locs},
        counts={"o": dict(zip(locs, counts, strict=True))},
        object_totals={"o": sum(counts) + extra},
    )
    chosen = [loc for loc in locs if loc in subset]
    restricted = kb.p_restricted("o", chosen)
    eq5 = kb.p_loc_given_obj("o")
    mass = sum(eq5[loc] for loc in chosen)
    if mass == 0:
        assert set(restricted.values()) == {0.0}
    else:
        assert sum(restricted.values()) == pytest.approx(1.0)
        for loc in chosen:
            assert restricted[loc] == pytest.approx(eq5[loc] / mass)
