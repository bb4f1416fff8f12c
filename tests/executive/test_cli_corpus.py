"""`groundsym corpus count` and `groundsym corpus show`."""

from __future__ import annotations

import contextlib
import gzip
import json
import socket
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from executive.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "corpus"
FILES = [str(DATA / n) for n in ("arcs-a.txt", "arcs-b.txt.gz", "arcs-c.txt.gz")]
ARGS = ["--objects", "milk,juice,knife", "--locations", "fridge,table,drawer"]
SYN = ["--synonyms", "refrigerator=fridge"]


def count(tmp_path: Path, *extra: str, name: str = "kb.json") -> tuple[int, Path]:
    out = tmp_path / name
    code = main(["corpus", "count", *FILES, *ARGS, *SYN, "-o", str(out), *extra])
    return code, out


def test_count_writes_the_schema_with_hand_worked_counts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out = count(tmp_path)
    assert code == 0
    captured = capsys.readouterr()
    assert captured.out == (
        f"wrote {out}: 3 objects, 3 locations, 28 lines from 3 files "
        "(159 object contexts, 2 malformed among candidate lines)\n"
    )
    assert captured.err == (
        "groundsym corpus count: warning: skipped 2 malformed lines among candidate lines; "
        "the first:\n"
        f"  {FILES[0]}:11: expected at least 3 tab-separated fields (head word, n-gram, "
        "count), found 2\n"
        f"  {FILES[1]}:4: expected an integer count in the third field, found 'ten'\n"
    )
    data = json.loads(out.read_text())
    assert list(data)[:11] == [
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
    ]
    assert data["objects"] == ["milk", "juice", "knife"]
    assert data["locations"] == {
        "fridge": ["fridge", "refrigerator"],
        "table": ["table"],
        "drawer": ["drawer"],
    }
    assert data["counts"]["milk"] == {"fridge": 65, "table": 9, "drawer": 0}
    assert data["object_totals"] == {"milk": 98, "juice": 45, "knife": 16}
    assert data["p_loc_given_obj"]["juice"] == {"fridge": 35 / 45, "table": 10 / 45, "drawer": 0}
    assert data["p_restricted"]["knife"] == {"fridge": 0, "table": 4 / 16, "drawer": 12 / 16}
    assert data["prepositions"]["table"] == {"on": 43 / 50, "at": 7 / 50}
    assert data["pair_prepositions"]["milk"]["fridge"] == {"in": 63 / 65, "from": 2 / 65}
    assert (data["lines_read"], data["malformed_lines"]) == (28, 2)
    assert data["malformed_checked"] == "candidate lines"
    assert data["sources"] == [
        {"path": FILES[0], "lines": 16},
        {"path": FILES[1], "lines": 5},
        {"path": FILES[2], "lines": 7},
    ]


def test_check_every_line_reports_every_malformed_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out = count(tmp_path, "--check-every-line")
    assert code == 0
    err = capsys.readouterr().err
    assert "skipped 3 malformed lines among every line; the first:" in err
    assert f"  {FILES[0]}:14: expected at least 3 tab-separated fields" in err
    data = json.loads(out.read_text())
    assert (data["malformed_lines"], data["malformed_checked"]) == (3, "every line")


def test_count_with_years(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out = count(tmp_path, "--years", "1900-2008")
    assert code == 0
    data = json.loads(out.read_text())
    assert data["object_totals"] == {"milk": 44, "juice": 35, "knife": 12}
    assert data["counts"]["milk"] == {"fridge": 28, "table": 2, "drawer": 0}
    assert data["malformed_lines"] == 3
    assert f"{FILES[2]}:7: expected a year entry year,count, found 'nineteen,4'" in (
        capsys.readouterr().err
    )


def test_count_defaults_to_the_default_objects_and_locations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "kb.json"
    assert main(["corpus", "count", *FILES, "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert len(data["objects"]) == 12
    assert data["locations"]["fridge"] == ["fridge", "refrigerator"]
    assert data["counts"]["milk"]["fridge"] == 65
    assert data["counts"]["knife"]["drawer"] == 12


def test_truncated_gzip_fails_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = "".join(
        f"milk\tmilk/NN/dobj/0 in/IN/prep/1 fridge/NN/pobj/2\t{i * 7919 % 10007}\n"
        for i in range(3000)
    )
    whole = gzip.compress(text.encode(), mtime=0)
    cut = tmp_path / "cut.gz"
    cut.write_bytes(whole[:300])
    out = tmp_path / "kb.json"
    code = main(["corpus", "count", FILES[0], str(cut), *ARGS, "-o", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith(
        f"groundsym corpus: {cut}: the gzip stream ends inside member 1 after "
        "300 compressed bytes ("
    )
    assert err.endswith("the file was cut short or damaged before its end; download it again\n")
    assert list(tmp_path.iterdir()) == [cut]


def test_existing_output_survives_a_broken_stream(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "kb.json"
    out.write_text("old")
    bad = tmp_path / "bad.gz"
    bad.write_bytes(gzip.compress(b"x\n" * 100) + b"junk")
    assert main(["corpus", "count", str(bad), *ARGS, "-o", str(out)]) == 2
    assert out.read_text() == "old"
    assert "found other data; the file is damaged" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--synonyms", "frig=fridg"],
            "groundsym corpus: the synonym frig=fridg names 'fridg', which is neither an object "
            "(milk, juice, knife) nor a location (fridge, table, drawer)\n",
        ),
        (
            ["--years", "1900to2000"],
            "groundsym corpus: expected years as FROM-TO (e.g. 1900-2008), got '1900to2000'\n",
        ),
    ],
)
def test_count_option_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    out = tmp_path / "kb.json"
    assert main(["corpus", "count", FILES[0], *ARGS, *argv, "-o", str(out)]) == 2
    assert capsys.readouterr().err == message
    assert not out.exists()


def test_a_file_given_twice(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "kb.json"
    assert main(["corpus", "count", FILES[0], FILES[0], *ARGS, "-o", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym corpus: {FILES[0]}: given twice; each corpus file is counted once\n"
    )
    assert not out.exists()


def test_empty_object_list(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "kb.json"
    assert main(["corpus", "count", FILES[0], "--objects", "", "-o", str(out)]) == 2
    assert capsys.readouterr().err == (
        "groundsym corpus: expected at least one object to count, got none\n"
    )


def test_missing_corpus_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope.gz"
    assert main(["corpus", "count", str(missing), *ARGS, "-o", str(tmp_path / "k.json")]) == 2
    assert capsys.readouterr().err == f"groundsym corpus: {missing}: no such corpus file\n"


def test_unwritable_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "no-dir" / "kb.json"
    assert main(["corpus", "count", FILES[0], *ARGS, "-o", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym corpus: {out}: the folder {out.parent} does not exist; create it first\n"
    )


def test_progress_bar_only_on_a_terminal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    count(tmp_path, name="a.json")
    assert "counting" not in capsys.readouterr().err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    count(tmp_path, name="b.json")
    err = capsys.readouterr().err
    total = sum(Path(f).stat().st_size for f in FILES)
    assert "counting: 100%" in err
    assert f"{total / 1024:.2f}k/{total / 1024:.2f}k" in err
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_show_default_prints_table_one_and_two(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["corpus", "show"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "P_L(location | object) of the default knowledge base (a table without counts)"
    assert out[1].split() == [
        "object",
        "cellar",
        "counter",
        "cupboard",
        "dishwasher",
        "drawer",
        "freezer",
        "microwave",
        "oven",
        "fridge",
        "shelf",
        "table",
    ]
    table1 = (DATA / "table1_p_location_given_object.csv").read_text().splitlines()[1:]
    for csv_row, shown in zip(table1, out[3:15], strict=True):
        assert shown.split() == csv_row.split(",")
    preps = out[out.index("Prepositions") + 3 :]
    assert preps[0].split() == ["cellar", "in", "in", "0.69,", "from", "0.27"]
    assert preps[3].split() == ["dishwasher", "in", "in", "1.00"]
    assert preps[-1].split() == ["table", "on", "on", "0.73,", "at", "0.09"]


def test_show_a_counted_kb_restricted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, out = count(tmp_path)
    capsys.readouterr()
    assert main(["corpus", "show", str(out), "--locations", "table,drawer"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == (
        f"P_L(location | object) of {out} (28 lines from 3 files, 2 malformed among candidate "
        "lines)"
    )
    assert lines[1].split() == ["object", "table", "drawer", "N_obj"]
    assert lines[3].split() == ["milk", "1.0000", "0.0000", "98"]
    assert lines[5].split() == ["knife", "0.2500", "0.7500", "16"]


def test_show_unknown_location(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["corpus", "show", "--locations", "fridge,tabel"]) == 2
    assert capsys.readouterr().err == (
        "groundsym corpus: unknown location 'tabel' (known: cellar, counter, cupboard, "
        "dishwasher, drawer, freezer, fridge, microwave, oven, shelf, table). "
        "Did you mean 'table'?\n"
    )


def test_show_broken_kb(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "kb.json"
    path.write_text("{")
    assert main(["corpus", "show", str(path)]) == 2
    assert capsys.readouterr().err.startswith(f"groundsym corpus: {path}:1:2: expected a JSON")


@pytest.mark.slow
def test_two_workers_write_the_same_file_as_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from groundsym.corpus.distributed import local_cluster

    argv = ["corpus", "count", *FILES, *ARGS, *SYN, "-o"]
    outs = {}
    for label, extra in (("in-process", []), ("one worker", ["--workers", "1"])):
        out = tmp_path / f"{label}.json"
        assert main([*argv, str(out), *extra]) == 0
        outs[label] = out.read_bytes()
    # two workers, joined through --scheduler as a user would join a cluster
    with local_cluster(2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        out = tmp_path / "two.json"
        assert main([*argv, str(out), "--scheduler", client.scheduler.address]) == 0
        outs["two workers"] = out.read_bytes()
    assert outs["two workers"] == outs["one worker"] == outs["in-process"]
    assert json.loads(outs["two workers"])["counts"]["milk"]["fridge"] == 65


@contextlib.contextmanager
def _not_dask(greeting: bytes) -> Iterator[str]:
    """Yield the tcp:// address of a local listener that sends greeting, then stays silent."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def serve() -> None:
        with contextlib.suppress(OSError):
            while True:
                conn, _ = server.accept()
                held.append(conn)  # kept open, never read from
                conn.sendall(greeting)

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in held:
            conn.close()


@pytest.mark.parametrize(
    "greeting",
    [b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok", b"\x00\x01junk" * 100],
    ids=["http", "junk"],
)
def test_finding_7_a_scheduler_that_is_not_dask_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], greeting: bytes
) -> None:
    with _not_dask(greeting) as address:
        code, out = count(tmp_path, "--scheduler", address)
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"groundsym corpus: {address!r} is not a Dask scheduler (")
    assert err.count("\n") == 1 and "Traceback" not in err and "MemoryError" not in err
    assert not out.exists()


@pytest.mark.slow
def test_finding_7_a_silent_listener_fails_within_10_s_with_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with _not_dask(b"") as address:
        code, out = count(tmp_path, "--scheduler", address)
    assert code == 2
    assert capsys.readouterr().err.startswith(
        f"groundsym corpus: cannot reach the Dask scheduler at {address!r} within 10 s "
        "(no Dask handshake came in time)"
    )
    assert not out.exists()


@pytest.mark.parametrize("workers", ["100000", "0", "-3"])
def test_finding_7_too_many_workers_are_refused_before_anything_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], workers: str
) -> None:
    from groundsym.corpus.distributed import MAX_LOCAL_WORKERS

    out = tmp_path / "kb.json"
    # the corpus file does not even exist: the bound is checked first
    argv = ["corpus", "count", str(tmp_path / "missing.txt"), "-o", str(out)]
    assert main([*argv, "--workers", workers]) == 2
    assert capsys.readouterr().err == (
        f"groundsym corpus: --workers: expected 1 to {MAX_LOCAL_WORKERS} local workers "
        f"(four per CPU, at most 64), got {workers}\n"
    )
    assert not out.exists()
