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


# -- every output is checked before the work starts: a refused command changes nothing ---


def test_run_with_a_log_in_a_missing_folder_fails_before_the_episode(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = ROOT / "tests/data/pddl/symbols.json"
    log = tmp_path / "missing" / "dir" / "x.jsonl"
    argv = ["run", "set-table", "--memory", str(memory), "--symbols", str(symbols)]
    refused_before_work([*argv, "--log", str(log)], memory, capsys)
    assert capsys.readouterr().err == ""  # said once, in refused_before_work


def test_ground_with_a_plot_in_a_missing_folder_writes_no_symbols(
    memory: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    plot = tmp_path / "missing" / "x.png"
    argv = ["ground", "--memory", str(memory), "-o", str(out), "--plot", str(plot)]
    refused_before_work(argv, memory, capsys)
    assert not out.exists()


def test_explore_with_observations_in_a_missing_folder_makes_no_memory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    memory = tmp_path / "new.db"
    out = tmp_path / "missing" / "o.jsonl"
    assert main(["explore", "--memory", str(memory), "--observations", str(out)]) == 2
    assert capsys.readouterr().err.endswith(
        f"{out}: the folder {out.parent} does not exist; create it first\n"
    )
    assert not memory.exists()


def refused_before_work(argv: list[str], memory: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = memory.read_bytes()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "does not exist; create it first\n" in err
    assert memory.read_bytes() == before


def test_memory_add_of_one_file_twice_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    observations = ROOT / "tests/data/memory/kitchen.jsonl"
    alias = tmp_path / "again.jsonl"
    alias.symlink_to(observations)  # another name for the same file
    path = tmp_path / "m.db"
    assert main(["memory", "add", "--memory", str(path), str(observations), str(alias)]) == 2
    assert capsys.readouterr().err == (
        f"groundsym memory: {alias}: given twice; each observation file is added once\n"
    )
    assert not path.exists()


def test_a_time_limit_beyond_the_timers_is_held_to_a_week(
    capsys: pytest.CaptureFixture[str],
) -> None:
    domain, problem = ROOT / "domains/kitchen.pddl", ROOT / "problems/set-table-1.pddl"
    assert main(["plan", str(domain), str(problem), "--timeout", "1e10"]) == 0
    assert capsys.readouterr().out.startswith("(")


@pytest.mark.parametrize(
    "argv",
    [
        ["explore", "--memory", "m.db"],
        ["sim", "render"],
        ["run", "set-table"],
        ["symbols", "confirm"],
    ],
)
def test_a_negative_seed_is_a_usage_error(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--seed", "-1"])
    assert exit_.value.code == 2
    assert "a seed is a whole number ≥ 0, got -1" in capsys.readouterr().err
