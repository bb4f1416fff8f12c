"""Reading corpus files: gzip by magic bytes, multi-member, truncation, corruption, blocks."""

from __future__ import annotations

import gzip
import shutil
import sys
import threading
from pathlib import Path

import pytest

from groundsym.corpus.reader import is_gzip, iter_blocks, iter_blocks_ahead, iter_chunks
from groundsym.errors import CorpusError

DATA = Path(__file__).resolve().parents[2] / "data" / "corpus"


def text_of(path: Path, read_size: int = 1 << 18) -> bytes:
    return b"".join(b.data[b.start : b.end] for b in iter_blocks(path, read_size=read_size))


def test_fixture_multi_member_gzip_has_two_members() -> None:
    raw = (DATA / "arcs-b.txt.gz").read_bytes()
    assert raw.count(b"\x1f\x8b\x08") == 2
    assert b"".join(iter_chunks(DATA / "arcs-b.txt.gz")) == (DATA / "arcs-b.txt").read_bytes()


def test_format_comes_from_magic_bytes_not_the_name(tmp_path: Path) -> None:
    plain_named_gz = tmp_path / "plain.gz"
    shutil.copy(DATA / "arcs-a.txt", plain_named_gz)
    gzip_named_txt = tmp_path / "packed.txt"
    shutil.copy(DATA / "arcs-c.txt.gz", gzip_named_txt)
    assert not is_gzip(plain_named_gz)
    assert is_gzip(gzip_named_txt)
    assert text_of(plain_named_gz) == (DATA / "arcs-a.txt").read_bytes()
    assert text_of(gzip_named_txt) == (DATA / "arcs-c.txt").read_bytes()


@pytest.mark.parametrize("read_size", [1, 2, 3, 7, 64, 1 << 18])
@pytest.mark.parametrize("name", ["arcs-a.txt", "arcs-b.txt.gz", "arcs-c.txt.gz"])
def test_blocks_hold_whole_lines_at_any_read_size(name: str, read_size: int) -> None:
    expected = (DATA / name.removesuffix(".gz")).read_bytes()
    blocks = list(iter_blocks(DATA / name, read_size=read_size))
    assert b"".join(b.data[b.start : b.end] for b in blocks) == expected
    for b in blocks[:-1]:
        assert b.data[b.end - 1 : b.end] == b"\n"
        assert b.start == 0 or b.data[b.start - 1 : b.start] == b"\n"


def test_many_members_and_empty_members(tmp_path: Path) -> None:
    path = tmp_path / "many.gz"
    parts = [b"a\tb\n", b"", b"c\t", b"d\n", b"e"]
    path.write_bytes(b"".join(gzip.compress(p) for p in parts))
    assert b"".join(iter_chunks(path, read_size=5)) == b"".join(parts)


def test_zero_padding_after_the_last_member_is_allowed(tmp_path: Path) -> None:
    path = tmp_path / "padded.gz"
    path.write_bytes(gzip.compress(b"x\n") + b"\x00" * 100)
    assert b"".join(iter_chunks(path)) == b"x\n"


def test_progress_counts_every_file_byte(tmp_path: Path) -> None:
    seen: list[int] = []
    list(iter_chunks(DATA / "arcs-b.txt.gz", seen.append, read_size=10))
    assert sum(seen) == (DATA / "arcs-b.txt.gz").stat().st_size
    seen.clear()
    list(iter_chunks(DATA / "arcs-a.txt", seen.append, read_size=100))
    assert sum(seen) == (DATA / "arcs-a.txt").stat().st_size


def test_truncated_gzip_names_the_file_and_how_far_it_got(tmp_path: Path) -> None:
    path = tmp_path / "cut.gz"
    text = "".join(f"milk\tmilk/NN/dobj/0\t{i * 7919 % 10007}\n" for i in range(2000))
    whole = gzip.compress(text.encode(), mtime=0)
    assert len(whole) > 1000
    path.write_bytes(whole[:200])
    with pytest.raises(CorpusError) as err:
        list(iter_chunks(path, read_size=64))
    message = str(err.value)
    assert message.startswith(
        f"{path}: the gzip stream ends inside member 1 after 200 compressed bytes ("
    )
    assert message.endswith(
        "bytes decompressed): the file was cut short or damaged before its end; download it again"
    )


def test_truncated_second_member(tmp_path: Path) -> None:
    path = tmp_path / "cut2.gz"
    second = gzip.compress(b"b\n" * 100)
    path.write_bytes(gzip.compress(b"a\n") + second[:-4])
    with pytest.raises(CorpusError, match="ends inside member 2"):
        list(iter_chunks(path))


def test_corrupt_gzip_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "bad.gz"
    data = bytearray(gzip.compress(b"milk in the fridge\n" * 50))
    data[-8] ^= 0xFF  # the CRC of the member
    path.write_bytes(bytes(data))
    with pytest.raises(CorpusError) as err:
        list(iter_chunks(path))
    assert str(err.value).startswith(f"{path}: corrupt gzip stream in member 1 after 0 compressed")
    assert "the file is damaged, download it again" in str(err.value)


def test_other_data_after_a_member_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "tail.gz"
    member = gzip.compress(b"x\n")
    path.write_bytes(member + b"garbage")
    with pytest.raises(CorpusError) as err:
        list(iter_chunks(path))
    assert str(err.value) == (
        f"{path}: expected another gzip member or the end of the file after {len(member)} "
        "compressed bytes, found other data; the file is damaged"
    )


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(CorpusError) as err:
        list(iter_chunks(tmp_path / "none.gz"))
    assert str(err.value) == (
        f"{tmp_path / 'none.gz'}: cannot open the corpus file: No such file or directory"
    )


def test_empty_file_has_no_blocks(tmp_path: Path) -> None:
    path = tmp_path / "empty.txt"
    path.write_bytes(b"")
    assert list(iter_blocks(path)) == []


def _blocks(blocks: object) -> list[bytes]:
    return [b.data[b.start : b.end] for b in blocks]  # type: ignore[attr-defined]


@pytest.mark.parametrize("read_size", [7, 100, 1 << 18])
def test_reading_ahead_gives_the_blocks_progress_and_order_of_reading_in_turn(
    read_size: int,
) -> None:
    for name in ("arcs-a.txt", "arcs-b.txt.gz"):
        here: list[int] = []
        ahead: list[int] = []
        plain = _blocks(iter_blocks(DATA / name, here.append, read_size))
        assert _blocks(iter_blocks_ahead(DATA / name, ahead.append, read_size)) == plain
        assert sum(ahead) == sum(here) == (DATA / name).stat().st_size


def test_an_error_while_reading_ahead_reaches_the_caller_after_the_blocks_before_it(
    tmp_path: Path,
) -> None:
    path = tmp_path / "cut.gz"
    text = "".join(f"milk\tmilk/NN/dobj/0\t{i * 7919 % 10007}\n" for i in range(2000))
    path.write_bytes(gzip.compress(text.encode(), mtime=0)[:600])
    got: list[bytes] = []
    with pytest.raises(CorpusError, match="ends inside member 1"):
        for block in iter_blocks_ahead(path, read_size=64):
            got.append(block.data[block.start : block.end])
    assert got and b"".join(got) == text.encode()[: len(b"".join(got))]


def test_a_caller_that_stops_early_stops_the_reading_thread_and_the_switch_interval(
    tmp_path: Path,
) -> None:
    path = tmp_path / "many.txt"
    path.write_bytes(b"milk\tmilk/NN/dobj/0\t1\n" * 20000)
    interval = sys.getswitchinterval()
    before = threading.active_count()
    for _block in iter_blocks_ahead(path, read_size=64):
        assert sys.getswitchinterval() <= interval
        break
    else:
        raise AssertionError("no block")
    assert threading.active_count() == before
    assert sys.getswitchinterval() == interval
