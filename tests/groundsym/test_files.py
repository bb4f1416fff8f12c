from __future__ import annotations

from pathlib import Path

import pytest

from groundsym.errors import InputError, SourceError
from groundsym.files import (
    atomic_output,
    parse_json,
    source_line,
    write_bytes_atomic,
    write_text_atomic,
)


def test_text_and_bytes_are_written_and_replace_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    assert write_text_atomic(target, "first\n") == target
    assert write_text_atomic(str(target), "später\n") == target
    assert target.read_text(encoding="utf-8") == "später\n"
    write_bytes_atomic(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_the_temporary_file_is_beside_the_target_with_the_suffix(tmp_path: Path) -> None:
    target = tmp_path / "figure.png"
    with atomic_output(target, suffix=".png") as temporary:
        assert temporary.parent == tmp_path
        assert temporary.name.startswith(".figure.png.")
        assert temporary.suffix == ".png"
        assert not target.exists()
        temporary.write_bytes(b"png")
    assert target.read_bytes() == b"png"
    assert not temporary.exists()


def test_a_failure_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "kept.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"), atomic_output(target) as temporary:
        temporary.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["kept.txt"]


def test_a_failure_before_anything_exists_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(KeyboardInterrupt), atomic_output(tmp_path / "new.txt"):
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_a_missing_folder_says_to_create_it(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "out.json"
    with pytest.raises(InputError) as error:
        write_text_atomic(target, "{}")
    assert str(error.value) == (
        f"{target}: the folder {target.parent} does not exist; create it first"
    )
    assert list(tmp_path.iterdir()) == []


def test_without_overwrite_an_existing_file_stands(tmp_path: Path) -> None:
    target = tmp_path / "once.db"
    with atomic_output(target, overwrite=False) as temporary:
        temporary.write_text("mine")
    assert target.read_text() == "mine"
    with atomic_output(target, overwrite=False) as temporary:
        temporary.write_text("theirs")
    assert target.read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["once.db"]


def test_a_relative_path_in_the_working_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    write_text_atomic("here.txt", "x")
    assert (tmp_path / "here.txt").read_text() == "x"
    assert [p.name for p in tmp_path.iterdir()] == ["here.txt"]


class _DemoError(SourceError):
    """A test file of the wrong kind."""


def test_parse_json_returns_the_value_or_points_at_the_bad_place() -> None:
    assert parse_json('{"a": [1, 2]}', "x.json", _DemoError) == {"a": [1, 2]}
    with pytest.raises(_DemoError) as error:
        parse_json('{\n  "a": ,\n}', "x.json", _DemoError)
    assert str(error.value) == (
        'x.json:2:8: expected JSON: Expecting value\n      "a": ,\n' + " " * 11 + "^"
    )
    with pytest.raises(_DemoError) as error:
        parse_json("", None, _DemoError, lambda reason: f"expected a list, {reason.lower()}")
    assert str(error.value) == "<input>:1:1: expected a list, expecting value"


def test_source_line_quotes_a_line_or_none() -> None:
    text = "first\nsecond\n"
    assert source_line(text, 1) == "first"
    assert source_line(text, 2) == "second"
    assert [source_line(text, n) for n in (0, -1, 3)] == [None, None, None]
    assert source_line(None, 1) is None
