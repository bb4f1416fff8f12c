"""LocationSymbol and SymbolTable: membership, sampling, symbols.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from groundsym.errors import UnknownNameError
from groundsym.files import write_json_atomic
from groundsym.region import chi2_quantile
from groundsym.symbols import (
    Answer,
    LocationSymbol,
    SymbolFileError,
    SymbolTable,
    UnnamedCluster,
    table_of,
)

SIGMA = 0.01  # 1 cm putdown components


def table_top() -> LocationSymbol:
    """Eight putdowns spread over a 0.8 m x 0.5 m table at z = 0.78."""
    xy = [
        (-0.4, -0.25),
        (0.4, -0.25),
        (-0.4, 0.25),
        (0.4, 0.25),
        (0.0, 0.0),
        (-0.2, 0.1),
        (0.2, -0.1),
        (0.1, 0.2),
    ]
    means = np.array([[2.0 + x, 1.0 + y, 0.78] for x, y in xy])
    covs = np.repeat((np.eye(3) * SIGMA**2)[None], len(xy), axis=0)
    return LocationSymbol(
        "table", 0.6, "on", np.ones(len(xy)), means, covs, {"cup": 5.0, "bread": 3.0}, "c1"
    )


def fridge() -> LocationSymbol:
    means = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.2], [0.0, 0.1, 1.1]])
    covs = np.repeat((np.eye(3) * SIGMA**2)[None], 3, axis=0)
    return LocationSymbol(
        "fridge", 0.53, "in", np.ones(3), means, covs, {"milk": 2.0, "beer": 1.0}, "c0"
    )


def test_merged_gaussian_is_the_moment_merge_of_the_region() -> None:
    symbol = table_top()
    assert symbol.mean == pytest.approx(symbol.means.mean(axis=0), abs=1e-12)
    assert symbol.mean[2] == pytest.approx(0.78)
    spread = symbol.means[:, 0] - symbol.means[:, 0].mean()
    assert symbol.cov[0, 0] == pytest.approx(SIGMA**2 + np.mean(spread**2))


def test_a_putdown_20cm_from_earlier_ones_is_still_on_the_table() -> None:
    symbol = table_top()
    new = np.array([2.0, 1.0 - 0.2, 0.80])  # 2 cm higher, too: a taller object
    nearest = np.min(np.linalg.norm(symbol.means[:, :2] - new[:2], axis=1))
    assert nearest == pytest.approx(0.2)
    # every centimetre-wide component alone would reject it
    for mean in symbol.means:
        assert np.linalg.norm((new - mean) / SIGMA) > 10
    assert symbol.contains(new)
    assert table_of([symbol]).locate(new) == "table"


def test_membership_uses_the_chi2_quantile() -> None:
    symbol = table_top()
    limit = np.sqrt(chi2_quantile(0.99))
    assert limit == pytest.approx(3.368, abs=1e-3)
    far = symbol.mean + np.array([0.0, 0.0, 0.5])
    assert symbol.mahalanobis(far) > limit
    assert not symbol.contains(far)
    assert symbol.contains(far, quantile=0.999999999, tolerance=0.2)


def test_locate_picks_the_nearest_containing_symbol_or_unknown() -> None:
    table = table_of([fridge(), table_top()])
    assert table.locate([0.05, 0.05, 1.1]) == "fridge"
    assert table.containing([0.05, 0.05, 1.1]) == ["fridge"]
    assert table.locate([2.0, 1.0, 0.78]) == "table"
    assert table.locate([5.0, 5.0, 0.0]) == "unknown"
    assert table.containing([5.0, 5.0, 0.0]) == []


def test_samples_come_from_the_region_and_are_reproducible() -> None:
    symbol = table_top()
    a = symbol.sample(np.random.default_rng(3), 500)
    b = symbol.sample(np.random.default_rng(3), 500)
    assert a.shape == (500, 3)
    assert np.array_equal(a, b)
    nearest = np.min(np.linalg.norm(a[:, None, :] - symbol.means[None], axis=2), axis=1)
    assert np.all(nearest < 6 * SIGMA)
    assert all(symbol.contains(p) for p in a[:50])


def test_merged_spread_covers_the_region_between_earlier_spots() -> None:
    symbol = table_top()
    draws = symbol.sample(np.random.default_rng(1), 2000, spread="merged")
    assert np.mean(draws, axis=0) == pytest.approx(symbol.mean, abs=0.02)
    assert np.cov(draws.T) == pytest.approx(symbol.cov, abs=0.005)
    nearest = np.min(np.linalg.norm(draws[:, None, :] - symbol.means[None], axis=2), axis=1)
    assert np.mean(nearest > 6 * SIGMA) > 0.5  # most are away from the earlier spots
    with pytest.raises(ValueError, match="spread must be one of components, merged"):
        symbol.sample(np.random.default_rng(1), 1, spread="hull")


def test_get_unknown_symbol_suggests_a_name() -> None:
    table = table_of([fridge(), table_top()])
    assert table.get("fridge").name == "fridge"
    with pytest.raises(UnknownNameError) as error:
        table.get("fridg")
    assert str(error.value) == (
        "unknown location symbol 'fridg' (known: fridge, table). Did you mean 'fridge'?"
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"function": "under"}, "function of 'table' must be 'in' or 'on', got 'under'"),
        ({"name": "Table"}, "a symbol name must be a lower-case PDDL name, got 'Table'"),
        ({"name": "unknown"}, "'unknown' is reserved for positions no symbol contains"),
        ({"probability": 1.5}, "probability must be in [0, 1], got 1.5"),
        ({"weights": np.zeros(8)}, "region weights must be positive"),
        ({"covs": -np.ones((8, 3, 3))}, "region covariances must be symmetric positive-definite"),
    ],
)
def test_symbol_validation(change: dict[str, object], message: str) -> None:
    base = table_top()
    fields = {
        "name": base.name,
        "probability": base.probability,
        "function": base.function,
        "weights": base.weights,
        "means": base.means,
        "covs": base.covs,
    }
    fields.update(change)
    with pytest.raises(ValueError) as error:
        LocationSymbol(**fields)  # type: ignore[arg-type]
    assert message in str(error.value)


def test_symbols_json_round_trip_in_the_documented_format(tmp_path: Path) -> None:
    spare = UnnamedCluster(
        0.2, np.ones(1), [[9.0, 9.0, 0.5]], [np.eye(3) * 1e-4], {"pot": 1.0}, "c2"
    )
    table = SymbolTable(
        (fridge(), table_top()),
        (spare,),
        {
            "c0": {"fridge": 0.53, "table": 0.47},
            "c1": {"fridge": 0.1, "table": 0.9},
            "c2": {"fridge": 0.2, "table": 0.8},
        },
        ("fridge", "table"),
        {},
        (Answer("c0", "fridge", True),),
        0.1,
        {"fridge": "in", "table": "on"},
    )
    path = tmp_path / "symbols.json"
    table.save(path)
    data = json.loads(path.read_text())
    entry = data["symbols"][0]
    assert {"name", "probability", "function", "region", "members"} <= set(entry)
    assert entry["name"] == "fridge" and entry["probability"] == 0.53
    assert entry["function"] == "in"
    assert set(entry["region"]) == {"weights", "means", "covs"}
    assert entry["region"]["means"][1] == [0.1, 0.0, 1.2]
    assert entry["members"] == {"milk": 2.0, "beer": 1.0}
    assert "name" not in data["unnamed"][0]
    assert data["matrix"]["c1"] == {"fridge": 0.1, "table": 0.9}
    assert data["teacher"] == {
        "questions": 1,
        "answers": [{"cluster": "c0", "symbol": "fridge", "answer": True}],
    }
    back = SymbolTable.load(path)
    assert back.names() == ("fridge", "table")
    assert np.array_equal(back.get("table").means, table_top().means)
    assert back.unnamed[0].members == {"pot": 1.0}
    assert back.answers == table.answers
    assert back.question_count() == 1
    assert [p.name for p in tmp_path.iterdir()] == ["symbols.json"]  # no temp file left


def test_minimal_symbols_json_without_extras_loads(tmp_path: Path) -> None:
    path = tmp_path / "s.json"
    path.write_text(
        json.dumps(
            {
                "symbols": [
                    {
                        "name": "fridge",
                        "probability": 0.53,
                        "function": "in",
                        "region": {
                            "weights": [1.0],
                            "means": [[0, 0, 1]],
                            "covs": [[[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]],
                        },
                        "members": {"milk": 4.2},
                    }
                ],
                "unnamed": [],
                "matrix": {"c0": {"fridge": 0.53}},
            }
        )
    )
    table = SymbolTable.load(path)
    assert table.get("fridge").cluster == "c0"
    assert table.locate([0, 0, 1]) == "fridge"


def test_malformed_symbols_file_points_at_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"symbols": [\n  {"name": "fridge",,}\n]}\n')
    with pytest.raises(SymbolFileError) as error:
        SymbolTable.load(path)
    assert str(error.value) == (
        f"{path}:2:21: expected JSON: Expecting property name enclosed in double quotes\n"
        '      {"name": "fridge",,}\n'
        "                        ^"
    )


def test_symbols_file_with_a_bad_region_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"symbols": [{"name": "fridge"}]}))
    with pytest.raises(SymbolFileError) as error:
        SymbolTable.load(path)
    assert str(error.value) == (
        f'{path}: expected symbol 1 to have a "region" with "weights", "means" and "covs"'
    )


def test_missing_symbols_file_says_how_to_make_one(tmp_path: Path) -> None:
    with pytest.raises(SymbolFileError) as error:
        SymbolTable.load(tmp_path / "none.json")
    assert str(error.value) == (
        f"{tmp_path / 'none.json'}: no such symbols file; ground a memory into it first "
        "(`groundsym ground`)"
    )


def test_a_failed_write_leaves_neither_a_partial_file_nor_a_temp_file(tmp_path: Path) -> None:
    target = tmp_path / "symbols.json"
    with pytest.raises(TypeError):
        write_json_atomic(target, {"symbols": [object()]})
    assert list(tmp_path.iterdir()) == []
    table_of([fridge()]).save(target)
    before = target.read_text()
    with pytest.raises(TypeError):
        write_json_atomic(target, {"symbols": [object()]})
    assert target.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["symbols.json"]


def test_a_table_built_by_hand_grounds_its_own_names() -> None:
    table = SymbolTable((fridge(), table_top()))
    assert table.locations == ("fridge", "table")
    assert table.function("fridge") == "in"
    assert table.regions()[1].name == "table"
    with pytest.raises(ValueError, match="symbol 'fridge' is bound twice"):
        SymbolTable((fridge(), fridge()))
