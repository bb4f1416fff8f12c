"""The built PDDL parser is cached on disk, keyed by the grammar, lark's and Python's versions."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import lark
import lark.lark
import pytest

from groundsym.pddl.parser import (
    _GRAMMAR,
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


def test_a_built_parser_is_written_once_and_then_loaded_without_building(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = parser_cache_file(GRAMMAR, tmp_path)
    assert cache is not None and cache.parent == tmp_path
    built = make_parser(GRAMMAR, cache)
    assert [p.name for p in tmp_path.iterdir()] == [cache.name]  # no temporary file left
    monkeypatch.setattr(lark.lark, "load_grammar", no_building)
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
    with pytest.raises(lark.exceptions.UnexpectedInput):
        parser.parse("(define (domain d))", start="start")


def test_another_lark_or_python_version_gets_another_cache_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    now = parser_cache_file(GRAMMAR, tmp_path)
    assert parser_cache_file(GRAMMAR, tmp_path) == now
    monkeypatch.setattr(lark, "__version__", "0.0.1")
    other_lark = parser_cache_file(GRAMMAR, tmp_path)
    monkeypatch.undo()
    monkeypatch.setattr("sys.version_info", (3, 99, 0, "final", 0))
    other_python = parser_cache_file(GRAMMAR, tmp_path)
    assert len({now, other_lark, other_python}) == 3


def test_a_damaged_cache_file_is_built_anew(tmp_path: Path) -> None:
    cache = parser_cache_file(GRAMMAR, tmp_path)
    assert cache is not None
    cache.write_bytes(b"not a parser\n\x80\x04garbage")
    parser = make_parser(GRAMMAR, cache)
    assert parser.parse(KITCHEN, start="start").name == "kitchen"
    assert make_parser(GRAMMAR, cache).parse(KITCHEN, start="start").name == "kitchen"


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
