"""`groundsym ground`, `groundsym symbols ...` and `groundsym experiment fridge`."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from executive.cli import main
from groundsym.knowledge import KnowledgeBase
from groundsym.observation import Observation
from groundsym.store import open_memory, read_observations
from groundsym.symbols import SymbolTable

DATA = Path(__file__).parents[1] / "data" / "grounding"


@pytest.fixture
def memory(tmp_path: Path) -> Path:
    path = tmp_path / "kitchen.db"
    with open_memory(path, create=True) as store:
        store.add(read_observations(DATA / "kitchen.jsonl"))
    return path


def ground(memory: Path, out: Path, *extra: str) -> int:
    return main(["ground", "--memory", str(memory), "-o", str(out), *extra])


def test_ground_binds_fridge_table_and_leaves_the_shelf_cluster_unnamed(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "symbols.json"
    assert (
        ground(memory, out, "--locations", "fridge,table", "--plot", str(tmp_path / "f.png")) == 0
    )
    text = capsys.readouterr().out
    assert text.splitlines()[0].split() == [
        "symbol",
        "cluster",
        "P",
        "margin",
        "function",
        "state",
        "members",
    ]
    assert "P(symbol | cluster):" in text
    assert text.strip().endswith(f"wrote {out} and {tmp_path / 'f.png'}")
    data = json.loads(out.read_text())
    assert [s["name"] for s in data["symbols"]] == ["fridge", "table"]
    fridge = data["symbols"][0]
    assert fridge["function"] == "in"
    assert set(fridge["members"]) == {"beer", "juice", "milk"}
    assert len(data["unnamed"]) == 1
    assert set(data["unnamed"][0]["members"]) == {"cereal", "wine"}
    assert set(data["matrix"]) == {"c0", "c1", "c2"}
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    # the far-away 'seen' cup grounds nothing
    table = SymbolTable.load(out)
    assert table.locate([5.0, 5.0, 0.5]) == "unknown"
    assert table.locate(table.get("fridge").mean) == "fridge"


def test_seen_observations_ground_only_when_asked(memory: Path, tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    assert ground(memory, out, "--locations", "fridge,table") == 0
    without = SymbolTable.load(out)
    assert ground(memory, out, "--locations", "fridge,table", "--include-seen") == 0
    with_seen = SymbolTable.load(out)
    assert len(with_seen.regions()) == len(without.regions()) + 1


def test_ground_refuses_a_missing_memory_and_an_unknown_location(
    tmp_path: Path, memory: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "none.db"
    assert ground(missing, tmp_path / "s.json") == 2
    assert capsys.readouterr().err == (
        f"groundsym ground: {missing}: no such memory file; create it by adding observations "
        "(`groundsym memory add`)\n"
    )
    assert ground(memory, tmp_path / "s.json", "--locations", "fridge,tabel") == 2
    known = ", ".join(sorted(KnowledgeBase.default().location_names()))
    assert capsys.readouterr().err == (
        f"groundsym ground: unknown location 'tabel' (known: {known}). Did you mean 'table'?\n"
    )
    assert not (tmp_path / "s.json").exists()


def test_symbols_show_and_locate(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    capsys.readouterr()
    assert main(["symbols", "show", "-s", str(out), "--locate", "0.2,0.2,1.1"]) == 0
    assert capsys.readouterr().out == "fridge\n"
    assert main(["symbols", "show", "-s", str(out), "--locate", "9,9,9"]) == 0
    assert capsys.readouterr().out == "unknown\n"
    assert main(["symbols", "show", "-s", str(out), "--locate", "1,2"]) == 2
    assert capsys.readouterr().err == (
        "groundsym symbols: expected --locate X,Y,Z (metres), got '1,2'\n"
    )
    assert main(["symbols", "show", "-s", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["locations"] == ["fridge", "table"]


def test_symbols_add_binds_a_new_name_and_borrows_a_column(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    shelf_cluster = SymbolTable.load(out).unnamed[0].cluster
    assert main(["symbols", "add", "shelf-2", "-s", str(out), "--like", "shelf"]) == 0
    assert capsys.readouterr().out.strip().endswith(f"added 'shelf-2': bound to {shelf_cluster}")
    table = SymbolTable.load(out)
    assert table.locations == ("fridge", "table", "shelf-2")
    assert table.get("shelf-2").cluster == shelf_cluster
    assert table.get("shelf-2").function == "on"  # shelf's function
    assert table.like == {"shelf-2": "shelf"}
    assert main(["symbols", "add", "attic", "-s", str(out)]) == 0
    assert (
        capsys.readouterr()
        .out.strip()
        .endswith("added 'attic': not bound yet; run `groundsym symbols confirm` to ask a teacher")
    )
    assert main(["symbols", "add", "table", "-s", str(out)]) == 2
    assert capsys.readouterr().err == (
        "groundsym symbols: location 'table' is already in the table's set "
        "(fridge, table, shelf-2, attic); choose another name\n"
    )


def test_symbols_suggest_offers_the_best_remaining_name(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    capsys.readouterr()
    assert main(["symbols", "suggest", "-s", str(out), "--add"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    cid, rest = first.split(": ")
    name = rest.split(" ")[0]
    assert name not in ("fridge", "table")
    table = SymbolTable.load(out)
    assert table.get(name).cluster == cid


def test_symbols_confirm_with_an_oracle_records_and_counts(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table,shelf,cupboard")
    capsys.readouterr()
    truth = str(DATA / "truth.json")
    assert main(["symbols", "confirm", "-s", str(out), "--oracle", truth, "--all"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    table = SymbolTable.load(out)
    n = table.question_count()
    assert last == f"asked {n} questions ({n} answered in all); wrote {out}"
    assert {s.name for s in table.symbols} == {"fridge", "table", "shelf"}
    assert json.loads(out.read_text())["teacher"]["questions"] == n
    assert main(["symbols", "confirm", "-s", str(out), "--oracle", truth, "--all"]) == 0
    assert "asked 0 questions" in capsys.readouterr().out


def test_symbols_confirm_asks_the_person_at_the_terminal(
    memory: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    capsys.readouterr()
    monkeypatch.setattr("sys.stdin", io.StringIO("y\ny\n"))
    assert main(["symbols", "confirm", "-s", str(out), "--all", "--max-questions", "2"]) == 0
    text = capsys.readouterr().out
    assert "is this cluster the fridge? [y/n] " in text
    assert SymbolTable.load(out).question_count() == 2
    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    ground(memory, out, "--locations", "fridge,table")
    capsys.readouterr()
    assert main(["symbols", "confirm", "-s", str(out), "--all"]) == 2
    assert capsys.readouterr().err.endswith(
        "(end of input); answer y or n, or let a scripted teacher answer from a ground-truth file\n"
    )
    assert SymbolTable.load(out).question_count() == 0  # nothing written on failure


def test_symbols_confirm_draws_a_picture_per_question(
    memory: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    monkeypatch.setattr("sys.stdin", io.StringIO("y\n"))
    folder = tmp_path / "pictures"
    command = ["symbols", "confirm", "-s", str(out), "--all", "--max-questions", "1"]
    assert main([*command, "--pictures", str(folder)]) == 0
    assert [p.suffix for p in folder.iterdir()] == [".png"]
    assert "  picture: " in capsys.readouterr().out
    (tmp_path / "file").write_text("")
    assert main([*command, "--pictures", str(tmp_path / "file")]) == 2
    assert "--pictures" in capsys.readouterr().err
    assert main([*command, "--scene", "shipped"]) == 2
    assert "give --pictures too" in capsys.readouterr().err


def test_symbols_confirm_shows_a_camera_view_in_the_simulated_kitchen(
    memory: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    out = tmp_path / "s.json"
    ground(memory, out, "--locations", "fridge,table")
    monkeypatch.setattr("sys.stdin", io.StringIO("y\n"))
    folder = tmp_path / "pictures"
    command = ["symbols", "confirm", "-s", str(out), "--all", "--max-questions", "1"]
    assert main([*command, "--pictures", str(folder), "--scene", "shipped"]) == 0
    names = sorted(p.name for p in folder.iterdir())
    assert len(names) == 2 and names[0].endswith("-camera.png")
    assert (folder / names[0]).read_bytes()[:4] == b"\x89PNG"
    assert "  camera view: " in capsys.readouterr().out


def test_symbols_on_a_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "s.json"
    assert main(["symbols", "show", "-s", str(missing)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym symbols: {missing}: no such symbols file; ground a memory into it first "
        "(`groundsym ground`)\n"
    )


def test_experiment_fridge(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "fig7.png"
    assert main(["experiment", "fridge", "--seed", "3", "--seeds", "2", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[1].startswith("3     2")
    assert "over 2 seeds: P(fridge | fridge cluster) = " in text
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["experiment", "fridge", "--seeds", "1", "--swap", "0", "--method", "west"]) == 0
    assert "P(fridge | fridge cluster) = 0.531 ± 0.000" in capsys.readouterr().out
    assert main(["experiment", "fridge", "--seeds", "0"]) == 2
    assert capsys.readouterr().err == "groundsym experiment: expected --seeds > 0, got 0\n"


def test_ground_option_errors(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    assert ground(memory, out, "--like", "shelf2") == 2
    assert capsys.readouterr().err == (
        "groundsym ground: expected --like NEW=SYMBOL, got 'shelf2'\n"
    )
    assert ground(memory, out, "--threshold", "1.5") == 2
    assert capsys.readouterr().err == (
        "groundsym ground: expected --threshold in [0, 1], got 1.5\n"
    )
    assert ground(memory, out, "--max-deviation", "0") == 2
    assert capsys.readouterr().err == "groundsym ground: expected --max-deviation > 0, got 0.0\n"
    empty = tmp_path / "empty.db"
    open_memory(empty, create=True).close()
    assert ground(empty, out) == 2
    assert capsys.readouterr().err == (
        "groundsym ground: expected support locations in memory, found none; add pickup or "
        "putdown observations with `groundsym memory add`\n"
    )
    assert not out.exists()


def test_ground_with_a_borrowed_column_and_k_clusters(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    args = ["--locations", "fridge,table,shelf-2", "--like", "shelf-2=shelf", "--clusters", "3"]
    assert ground(memory, out, *args) == 0
    table = SymbolTable.load(out)
    assert len(table.regions()) == 3
    assert table.like == {"shelf-2": "shelf"}
    assert set(table.get("shelf-2").members) == {"cereal", "wine"}


def test_reground_keeps_the_teachers_answers_for_the_same_places(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, second = tmp_path / "first.json", tmp_path / "second.json"
    ground(memory, first, "--locations", "fridge,table,shelf")
    truth = str(DATA / "truth.json")
    main(["symbols", "confirm", "-s", str(first), "--oracle", truth, "--all"])
    asked = SymbolTable.load(first).question_count()
    assert asked >= 3
    # more experience: the fridge gets two more putdowns, which reorders nothing away
    with open_memory(memory) as store:
        store.add(
            Observation.isotropic("milk", [0.2, 0.2, 1.1 + 0.05 * k], 0.01, "putdown")
            for k in range(2)
        )
    capsys.readouterr()
    assert (
        ground(memory, second, "--locations", "fridge,table,shelf", "--keep-answers", str(first))
        == 0
    )
    assert f"kept {asked} of {asked} teacher answers" in capsys.readouterr().out
    assert main(["symbols", "confirm", "-s", str(second), "--oracle", truth, "--all"]) == 0
    assert "asked 0 questions" in capsys.readouterr().out
