import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from executive.cli import main
from groundsym.store import open_memory, read_observations

DATA = Path(__file__).parent.parent / "data" / "memory"
KITCHEN = DATA / "kitchen.jsonl"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_add_creates_the_memory_and_show_summarises_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "m.db")
    code, out, _ = run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    assert code == 0
    assert out.startswith(f"added 90 observations from kitchen.jsonl to {db} (90 in all; 7 classes")
    code, out, _ = run(capsys, "memory", "show", "--memory", db, "--json")
    summary = json.loads(out)
    assert summary["observations"] == 90
    assert summary["settings"] == {"gamma": 0.99, "prune_below": 0.01, "merge_below": 2.0}
    kinds = {(m["kind"], m["class"]) for m in summary["mixtures"]}
    assert ("seen", "cup") in kinds
    assert ("support", "yoghurt") in kinds
    code, out, _ = run(capsys, "memory", "show", "--memory", db)
    assert code == 0
    assert out.splitlines()[0] == (
        f"{db}: 90 observations of 12 objects; gamma 0.99, prune_below 0.01, merge_below 2"
    )


def test_keep_every_observation_settings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "m.db")
    argv = ["memory", "add", "--memory", db, "--gamma", "1", "--prune-below", "0"]
    code, out, _ = run(capsys, *argv, "--merge-below", "0", str(KITCHEN))
    assert code == 0
    assert out.rstrip().endswith("(90 in all; 7 classes, 90 components)")
    code, _, err = run(capsys, "memory", "add", "--memory", db, "--gamma", "0.5", str(KITCHEN))
    assert code == 2
    assert err == (
        f"groundsym memory: {db}: the memory was created with gamma=1, prune_below=0, "
        "merge_below=0, got gamma=0.5, prune_below=0, merge_below=0; a memory's settings "
        "cannot change: leave them out, or create a new memory file\n"
    )
    code, out, _ = run(capsys, "memory", "add", "--memory", db, "--gamma", "1", str(KITCHEN))
    assert code == 0
    assert "(180 in all;" in out


def test_query_json_has_the_documented_shape(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "m.db")
    run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    code, out, _ = run(
        capsys, "memory", "query", "--memory", db, "--class", "cup", "--method", "williams",
        "--clusters", "2", "--json",
    )  # fmt: skip
    assert code == 0
    clusters = json.loads(out)["clusters"]
    assert len(clusters) == 2
    for cluster in clusters:
        assert set(cluster) == {"weight", "mean", "cov", "components", "members"}
        assert set(cluster["components"]) == {"weights", "means", "covs"}
        assert len(cluster["mean"]) == 3
        assert len(cluster["cov"]) == 3
        assert set(cluster["members"]) == {"cup"}
        assert sum(cluster["components"]["weights"]) == pytest.approx(cluster["weight"])
    code, out, _ = run(
        capsys, "memory", "query", "--memory", db, "--class", "dairy", "--class", "bowl",
        "--max-deviation", "0.3", "--json",
    )  # fmt: skip
    members = {name for c in json.loads(out)["clusters"] for name in c["members"]}
    assert members == {"milk", "yoghurt", "bowl"}
    code, out, _ = run(capsys, "memory", "query", "--memory", db, "--max-deviation", "0.5")
    assert code == 0
    assert len(out.splitlines()) == 3  # the fridge, the table, the cupboard
    assert all(line.startswith("cluster ") for line in out.splitlines())


def test_query_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = str(tmp_path / "m.db")
    run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    code, _, err = run(capsys, "memory", "query", "--memory", db, "--class", "cup")
    assert code == 2
    assert err == (
        "groundsym memory: memory query needs a stop condition: give --clusters K or "
        "--max-deviation M\n"
    )
    code, _, err = run(capsys, "memory", "query", "--memory", db, "--class", "yogurt",
                       "--clusters", "1")  # fmt: skip
    assert code == 2
    assert err.startswith("groundsym memory: unknown class 'yogurt' (known: ")
    assert err.endswith("Did you mean 'yoghurt'?\n")
    missing = str(tmp_path / "none.db")
    code, _, err = run(capsys, "memory", "show", "--memory", missing)
    assert code == 2
    assert err == (
        f"groundsym memory: {missing}: no such memory file; create it by adding observations "
        "(`groundsym memory add`)\n"
    )


def test_a_bad_line_adds_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "m.db"
    bad = tmp_path / "bad.jsonl"
    good = KITCHEN.read_text().splitlines()[:3]
    bad.write_text("\n".join([*good, '{"label": "cup", "mean": [0, 0], "sigma": 0.1}']) + "\n")
    code, _, err = run(capsys, "memory", "add", "--memory", str(db), str(KITCHEN), str(bad))
    assert code == 2
    assert err == (
        f"groundsym memory: {bad}:4: mean must have shape (3,), got (2,)\n"
        '    {"label": "cup", "mean": [0, 0], "sigma": 0.1}\n'
    )
    assert not db.exists()


def test_add_help_documents_the_order_and_the_defaults(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit):
        main(["memory", "add", "--help"])
    text = capsys.readouterr().out
    assert "1. aging" in text and "4. merging" in text
    assert "--gamma 0.99: half-life of about 69 observations" in text
    assert "--merge-below 2:" in text


def test_plot_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = str(tmp_path / "m.db")
    run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    figure = tmp_path / "fig.png"
    code, out, _ = run(
        capsys, "memory", "plot", "--memory", db, "--max-deviation", "0.5", "-o", str(figure)
    )
    assert code == 0
    assert out == f"wrote {figure}\n"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# -- finding 4: one accepted observation poisons the memory: remove and export repair it ----


def test_poisoned_memory_is_repaired_by_remove(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "m.db")
    run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    code, out, err = run(
        capsys, "memory", "remove", "--memory", db, "--id", "1", "--object", "yoghurt-1",
        "--label", "bread",
    )  # fmt: skip
    assert (code, err) == (0, "")
    lines = out.splitlines()
    assert lines[0].startswith(f"removed 13 observations from {db} (77 left; 5 classes, ")
    assert lines[1] == "  1: milk-1 (milk) putdown at (0.234, 2.458, 1.130) m"
    assert len(lines) == 14
    records = [json.loads(line) for line in KITCHEN.read_text().splitlines()]
    kept = [
        r
        for i, r in enumerate(records, 1)
        if i != 1 and r["object"] != "yoghurt-1" and r["label"] != "bread"
    ]
    rest = tmp_path / "rest.jsonl"
    rest.write_text("".join(json.dumps(r) + "\n" for r in kept))
    fresh = str(tmp_path / "fresh.db")
    run(capsys, "memory", "add", "--memory", fresh, str(rest))
    _, shown, _ = run(capsys, "memory", "show", "--memory", db, "--json")
    _, expected, _ = run(capsys, "memory", "show", "--memory", fresh, "--json")
    assert json.loads(shown)["mixtures"] == json.loads(expected)["mixtures"]
    assert json.loads(shown)["observations"] == 77


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ((), "nothing to remove: select observations with --id, --object or --label"),
        (("--id", "2", "--id", "91"), "no observation with id 91: the memory holds ids 1 to 90"),
        (("--id", "2", "--object", "milk-3"), "unknown object 'milk-3' (known: bowl-1, "),
        (("--object", "milk-1", "--label", "Milk"), "unknown class 'Milk' (known: bowl, bread, "),
    ],
    ids=["nothing", "id", "object", "label"],
)
def test_poisoned_memory_remove_refuses_an_empty_selection(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], message: str
) -> None:
    db = tmp_path / "m.db"
    run(capsys, "memory", "add", "--memory", str(db), str(KITCHEN))
    before = db.read_bytes()
    code, out, err = run(capsys, "memory", "remove", "--memory", str(db), *argv)
    assert (code, out) == (2, "")
    assert err.startswith(f"groundsym memory: {message}")
    assert db.read_bytes() == before


def test_poisoned_memory_export_is_read_back_by_add(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "m.db")
    run(capsys, "memory", "add", "--memory", db, str(KITCHEN))
    code, exported, err = run(capsys, "memory", "export", "--memory", db)
    assert (code, err) == (0, "")
    assert len(exported.splitlines()) == 90
    records = [json.loads(line) for line in KITCHEN.read_text().splitlines()]
    assert [json.loads(line)["time"] for line in exported.splitlines()] == [
        r["time"] for r in records
    ]
    again = tmp_path / "again.jsonl"
    code, out, _ = run(capsys, "memory", "export", "--memory", db, "-o", str(again))
    assert (code, out) == (0, f"exported 90 observations of {db} to {again}\n")
    assert again.read_text() == exported
    copy = str(tmp_path / "copy.db")
    run(capsys, "memory", "add", "--memory", copy, str(again))
    _, shown, _ = run(capsys, "memory", "show", "--memory", db, "--json")
    _, copied, _ = run(capsys, "memory", "show", "--memory", copy, "--json")
    assert json.loads(shown)["mixtures"] == json.loads(copied)["mixtures"]
    _, round_trip, _ = run(capsys, "memory", "export", "--memory", copy)
    assert round_trip == exported
    code, _, err = run(capsys, "memory", "export", "--memory", db, "-o", db)
    assert code == 2
    assert "groundsym memory: " in err and db in err


# -- finding 5: concurrent writers and scale ----------------------------------------------


def _groundsym(*argv: str, **options: Any) -> subprocess.CompletedProcess[str]:
    options.setdefault("stdout", subprocess.PIPE)
    options.setdefault("stderr", subprocess.PIPE)
    return subprocess.run(
        list(argv),
        text=True,
        check=False,
        cwd=Path(__file__).parent.parent.parent,
        **options,
    )


def test_concurrent_writers_two_adds_both_add(tmp_path: Path) -> None:
    db = tmp_path / "m.db"
    command = [sys.executable, "-m", "executive", "memory", "add", "--memory", str(db)]
    writers = [
        subprocess.Popen([*command, str(KITCHEN)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for _ in range(3)
    ]
    for writer in writers:
        _, err = writer.communicate()
        assert (writer.returncode, err) == (0, b""), err
    with open_memory(db) as memory:
        assert memory.memory.observation_count() == 270
        assert [o.to_json() for o in memory.observations()] == [
            o.to_json() for o in read_observations(KITCHEN)
        ] * 3


def _in_read_only(folder: Path, argv: list[str]) -> list[str]:
    """Return a command running argv with folder read-only (root may write anywhere else)."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return argv
    if shutil.which("unshare") is None:
        pytest.skip("needs unshare to make a folder read-only for root")
    mount = f"mount --bind {folder} {folder} && mount -o remount,ro,bind {folder} {folder}"
    probe = subprocess.run(["unshare", "-m", "sh", "-c", mount], capture_output=True, check=False)
    if probe.returncode != 0:
        pytest.skip("cannot mount a folder read-only here")
    return ["unshare", "-m", "sh", "-c", f'{mount} && exec "$@"', "sh", *argv]


def test_concurrent_writers_show_in_a_read_only_folder(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    db = folder / "m.db"
    with open_memory(db, create=True) as memory:
        memory.add(read_observations(KITCHEN))
    assert not Path(f"{db}-shm").exists()  # the last writer closed cleanly
    before = db.read_bytes()
    try:
        groundsym = [sys.executable, "-m", "executive", "memory"]
        shown = _groundsym(*_in_read_only(folder, [*groundsym, "show", "--memory", str(db)]))
        assert (shown.returncode, shown.stderr) == (0, "")
        assert shown.stdout.startswith(f"{db}: 90 observations of 12 objects;")
        add = [*groundsym, "add", "--memory", str(db), str(KITCHEN)]
        added = _groundsym(*_in_read_only(folder, add))
        assert added.returncode == 2
        assert added.stderr == (
            f"groundsym memory: {db}: the folder {folder} may not be written, so the memory "
            "was opened read-only; nothing was added\n"
        )
    finally:
        folder.chmod(0o755)
    assert sorted(p.name for p in folder.iterdir()) == ["m.db"]
    assert db.read_bytes() == before


# -- finding 3: a command that fails must have changed nothing ---------------------------


def _closed_pipe() -> int:
    """Return the writing end of a pipe whose reader is gone (writes fail with EPIPE)."""
    reader, writer = os.pipe()
    os.close(reader)
    return writer


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("stdout", ["full", "closed-pipe"])
def test_a_failing_command_changes_nothing_memory_add_and_remove(
    tmp_path: Path, stdout: str
) -> None:
    db = tmp_path / "m.db"
    groundsym = [sys.executable, "-m", "executive", "memory"]
    expected = {
        "full": (2, "groundsym memory: standard output: cannot write: No space left on device\n"),
        "closed-pipe": (141, ""),
    }[stdout]

    def failing(*argv: str) -> None:
        sink = os.open("/dev/full", os.O_WRONLY) if stdout == "full" else _closed_pipe()
        try:
            done = _groundsym(*groundsym, *argv, stdout=sink)
        finally:
            os.close(sink)
        assert (done.returncode, done.stderr) == expected

    failing("add", "--memory", str(db), str(KITCHEN))
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no memory created
    with open_memory(db, create=True) as memory:
        memory.add(read_observations(KITCHEN)[:30])
    before = db.read_bytes()
    failing("add", "--memory", str(db), str(KITCHEN))
    failing("remove", "--memory", str(db), "--label", "milk")
    assert db.read_bytes() == before
    with open_memory(db) as memory:
        assert memory.memory.observation_count() == 30
        assert [o.to_json() for o in memory.observations()] == [
            o.to_json() for o in read_observations(KITCHEN)[:30]
        ]
