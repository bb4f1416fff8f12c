from __future__ import annotations

import os
import stat
import threading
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


# -- what sits at the output path is never destroyed ------------------------------------


def test_a_character_device_is_written_to_not_replaced(tmp_path: Path) -> None:
    null = tmp_path / "null"
    full = tmp_path / "full"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        os.mknod(full, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except PermissionError:
        pytest.skip("making device nodes needs root")
    write_text_atomic(null, "gone\n")
    assert stat.S_ISCHR(null.stat().st_mode)
    with pytest.raises(InputError) as error:
        write_text_atomic(full, "no room\n")
    assert str(error.value) == f"{full}: cannot write: No space left on device"
    assert stat.S_ISCHR(full.stat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full", "null"]


def test_a_fifo_is_streamed_to(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    write_text_atomic(fifo, "through the pipe\n")
    reader.join(timeout=10)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_a_dash_is_standard_output(capfd: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    write_text_atomic("-", "to the terminal\n")
    assert capfd.readouterr().out == "to the terminal\n"
    assert not Path("-").exists()


def test_a_symlink_is_written_through_to_its_target(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old\n")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_text_atomic(link, "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    dangling = tmp_path / "dangling.txt"
    dangling.symlink_to(tmp_path / "made.txt")
    write_text_atomic(dangling, "made\n")
    assert dangling.is_symlink() and (tmp_path / "made.txt").read_text() == "made\n"


def test_a_file_keeps_its_mode_and_a_new_one_follows_the_umask(tmp_path: Path) -> None:
    kept = tmp_path / "kept.txt"
    kept.write_text("old\n")
    kept.chmod(0o640)
    write_text_atomic(kept, "new\n")
    assert stat.S_IMODE(kept.stat().st_mode) == 0o640
    old = os.umask(0o027)
    try:
        write_text_atomic(tmp_path / "new.txt", "new\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o666 & ~0o027


def test_a_folder_at_the_output_path_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError) as error:
        write_text_atomic(tmp_path, "x")
    assert str(error.value) == f"{tmp_path}: is a folder; name a file to write"
