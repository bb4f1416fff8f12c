"""The PDDL parser's tables are built by lark once and cached on disk, by grammar and Python."""

from __future__ import annotations

import marshal
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from groundsym.pddl import lalr
from groundsym.pddl.lalr import UnexpectedInputError
from groundsym.pddl.parser import (
    _GRAMMAR,
    START,
    _parser,
    cache_folder,
    make_parser,
    parse_domain,
    parser_cache_file,
)

ROOT = Path(__file__).parents[3]
KITCHEN = (ROOT / "domains" / "kitchen.pddl").read_text()
GRAMMAR = _GRAMMAR.read_text(encoding="utf-8")


@pytest.fixture(autouse=True)
def fresh_parser() -> Iterator[None]:
    """Let each test build the shipped parser anew, and the tests after it too."""
    _parser.cache_clear()
    yield
    _parser.cache_clear()


def no_building(*args: object, **kwargs: object) -> None:
    raise AssertionError("the grammar was compiled instead of loaded from the cache")


def test_built_tables_are_written_once_and_then_loaded_without_building(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = parser_cache_file(GRAMMAR, tmp_path)
    assert cache is not None and cache.parent == tmp_path
    built = make_parser(GRAMMAR, cache)
    assert [p.name for p in tmp_path.iterdir()] == [cache.name]  # no temporary file left
    monkeypatch.setattr(lalr, "build_tables", no_building)
    loaded = make_parser(GRAMMAR, cache)
    assert loaded.parse(KITCHEN, start="start") == built.parse(KITCHEN, start="start")


def test_a_changed_grammar_gets_its_own_cache_file_and_is_used(tmp_path: Path) -> None:
    changed = GRAMMAR.replace('_DEFINE: "define"i', '_DEFINE: "definiere"i')
    assert changed != GRAMMAR
    old, new = parser_cache_file(GRAMMAR, tmp_path), parser_cache_file(changed, tmp_path)
    assert old is not None and new is not None and old != new
    make_parser(GRAMMAR, old)
    parser = make_parser(changed, new)
    assert {p.name for p in tmp_path.iterdir()} == {old.name, new.name}
    tree = parser.parse("(definiere (domain d))", start="start")
    assert tree.name == "d"
    with pytest.raises(UnexpectedInputError):
        parser.parse("(define (domain d))", start="start")


def test_a_cache_file_of_another_grammar_under_the_same_name_is_built_anew(
    tmp_path: Path,
) -> None:
    changed = GRAMMAR.replace('_DEFINE: "define"i', '_DEFINE: "definiere"i')
    cache = parser_cache_file(GRAMMAR, tmp_path)
    assert cache is not None
    other = parser_cache_file(changed, tmp_path)
    assert other is not None
    make_parser(changed, other)
    other.replace(cache)  # as if two grammars had the same checksum
    parser = make_parser(GRAMMAR, cache)
    assert parser.parse(KITCHEN, start="start").name == "kitchen"
    assert marshal.loads(cache.read_bytes())[1] == GRAMMAR  # written again, for this grammar


def test_another_python_version_or_table_layout_gets_another_cache_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    now = parser_cache_file(GRAMMAR, tmp_path)
    assert parser_cache_file(GRAMMAR, tmp_path) == now
    monkeypatch.setattr("sys.version_info", (3, 99, 0, "final", 0))
    other_python = parser_cache_file(GRAMMAR, tmp_path)
    monkeypatch.undo()
    monkeypatch.setattr(lalr, "FORMAT", lalr.FORMAT + 1)
    other_layout = parser_cache_file(GRAMMAR, tmp_path)
    assert len({now, other_python, other_layout}) == 3


@pytest.mark.parametrize(
    "content",
    [b"not a parser\n\x80\x04garbage", b"", marshal.dumps((lalr.FORMAT + 1, GRAMMAR))],
    ids=["garbage", "empty", "another layout"],
)
def test_a_damaged_cache_file_is_built_anew(tmp_path: Path, content: bytes) -> None:
    cache = parser_cache_file(GRAMMAR, tmp_path)
    assert cache is not None
    cache.write_bytes(content)
    parser = make_parser(GRAMMAR, cache)
    assert parser.parse(KITCHEN, start="start").name == "kitchen"
    assert make_parser(GRAMMAR, cache).parse(KITCHEN, start="start").name == "kitchen"
    assert marshal.loads(cache.read_bytes())[0] == lalr.FORMAT


def test_the_shipped_parser_is_cached_under_xdg_cache_home(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_folder() == tmp_path / "groundsym"
    assert parse_domain(KITCHEN).name == "kitchen"
    assert [p for p in (tmp_path / "groundsym").iterdir()] == [parser_cache_file(GRAMMAR)]


def test_a_relative_xdg_cache_home_is_ignored_for_the_home_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("XDG_CACHE_HOME", "relative")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() == tmp_path / "home" / ".cache" / "groundsym"
    assert not (tmp_path / "relative").exists()


def test_a_cache_folder_that_cannot_be_made_means_building_every_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    assert cache_folder() is None
    assert parser_cache_file(GRAMMAR) is None
    assert parse_domain(KITCHEN).name == "kitchen"
    assert sorted(os.listdir(tmp_path)) == ["a-file"]


def test_a_process_with_the_tables_cached_parses_without_importing_lark(tmp_path: Path) -> None:
    code = (
        "import sys; from groundsym.pddl import load_domain, load_problem; "
        f"d = load_domain({str(ROOT / 'domains' / 'kitchen.pddl')!r}); "
        f"load_problem({str(ROOT / 'problems' / 'set-table-1.pddl')!r}, d); "
        "print(d.name, 'lark' in sys.modules)"
    )
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split() == ["kitchen", "True"]  # built: lark compiles the grammar
    assert again.stdout.split() == ["kitchen", "False"]  # loaded: lark is never imported


def test_the_start_rules_are_the_whole_file_and_a_formula() -> None:
    assert START == ("start", "formula")
    assert make_parser(GRAMMAR, None).parse("(at cup-1 table)", start="formula").args == (
        "cup-1",
        "table",
    )
