"""What a command finds at its output path is never destroyed (devices, FIFOs, symlinks)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from executive.cli import main

ROOT = Path(__file__).resolve().parents[2]
SYMBOLS = ROOT / "tests/data/pddl/symbols.json"


def extend(out: Path | str) -> int:
    return main(
        ["extend", str(ROOT / "domains/kitchen.pddl"), "--symbols", str(SYMBOLS), "-o", str(out)]
    )


def test_extend_onto_a_full_device_fails_clearly_and_keeps_the_node(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    full = tmp_path / "full"
    try:
        os.mknod(full, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except PermissionError:
        pytest.skip("making device nodes needs root")
    assert extend(full) == 2
    assert capsys.readouterr().err.endswith(
        f"groundsym extend: {full}: cannot write: No space left on device\n"
    )
    assert stat.S_ISCHR(full.stat().st_mode)


def test_extend_to_a_dash_prints_the_domain(capfd: pytest.CaptureFixture[str]) -> None:
    assert extend("-") == 0
    out = capfd.readouterr().out
    assert out.startswith("(define (domain kitchen)") and "fridge" in out
    assert not Path("-").exists()


def test_extend_through_a_symlink_keeps_the_link(tmp_path: Path) -> None:
    real = tmp_path / "real.pddl"
    link = tmp_path / "link.pddl"
    link.symlink_to(real)
    assert extend(link) == 0
    assert link.is_symlink() and real.read_text().startswith("(define (domain kitchen)")


def test_extend_into_a_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert extend(tmp_path) == 2
    assert capsys.readouterr().err.endswith(
        f"groundsym extend: {tmp_path}: is a folder; name a file to write\n"
    )


# -- an output that is one of the command's inputs is refused before any work ------------


@pytest.fixture
def memory(tmp_path: Path) -> Path:
    path = tmp_path / "m.db"
    observations = ROOT / "tests/data/memory/kitchen.jsonl"
    assert main(["memory", "add", "--memory", str(path), str(observations)]) == 0
    return path


def refused(argv: list[str], victim: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = victim.read_bytes()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "is the same file as the input" in err and "nothing was written" in err
    assert victim.read_bytes() == before


def test_ground_onto_its_own_memory_is_refused(
    memory: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    refused(["ground", "--memory", str(memory), "-o", str(memory)], memory, capsys)


def test_world_snapshot_onto_its_memory_is_refused_even_under_another_name(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    alias = tmp_path / "alias.db"
    os.link(memory, alias)  # the same inode: the same file
    symbols = ROOT / "tests/data/pddl/symbols.json"
    argv = ["world", "snapshot", "--memory", str(memory), "--symbols", str(symbols)]
    refused([*argv, "-o", str(alias)], memory, capsys)


def test_corpus_count_onto_its_input_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = tmp_path / "a.txt"
    text.write_bytes((ROOT / "tests/data/corpus/arcs-a.txt").read_bytes())
    refused(["corpus", "count", str(text), "-o", str(text)], text, capsys)


def test_plan_onto_its_problem_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = tmp_path / "p.pddl"
    problem.write_bytes((ROOT / "problems/set-table-1.pddl").read_bytes())
    domain = str(ROOT / "domains/kitchen.pddl")
    refused(["plan", domain, str(problem), "-o", str(problem)], problem, capsys)
