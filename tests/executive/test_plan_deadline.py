"""Issue 15, finding 6: ``plan --timeout`` is a real deadline and no child outlives the planner.

The time limit covers reading, translating, searching and validating: ``plan`` returns
within it and :data:`GRACE` seconds to stop and clean up, with the timeout exit code 4.
SIGTERM and SIGHUP stop ``plan`` with the translator and search processes killed and the
``groundsym-plan-*`` folders removed; on Linux those processes die with the planner even
when it is killed by SIGKILL.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from executive.cli import main
from executive.planning.planner import MAX_SECONDS

ROOT = Path(__file__).parents[2]
KITCHEN = str(ROOT / "domains" / "kitchen.pddl")

#: What ``plan`` may take beyond its time limit to stop its processes and clean up (s).
GRACE = 2.0
#: Slack on a loaded test machine, on top of the grace (s); the bound stays far below
#: the minute the unbounded command takes.
SLACK = 3.0

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def kitchen_problem(path: Path, items: int) -> Path:
    """Write a kitchen problem moving `items` items from the shelf to the table."""
    names = " ".join(f"i-{k}" for k in range(items))
    init = " ".join(f"(at i-{k} shelf)" for k in range(items))
    goal = " ".join(f"(at i-{k} table)" for k in range(items))
    path.write_text(
        f"(define (problem many-{items}) (:domain kitchen)\n"
        f"  (:objects {names} - item fridge - container table shelf - surface hand-1 - hand)\n"
        f"  (:init {init} (handempty hand-1) (accessible table) (accessible shelf))\n"
        f"  (:goal (and {goal})))\n"
    )
    return path


def pigeonhole(folder: Path, balls: int = 14) -> tuple[Path, Path]:
    """Write a task whose search runs for ever: `balls` balls, one box fewer, all stored.

    Every goal is reachable when deletes are ignored, so the heuristics see no dead end
    and the search goes through the arrangements of balls in boxes, far more than it can
    in a test's time.
    """
    domain = folder / "holes.pddl"
    domain.write_text(
        "(define (domain holes) (:requirements :strips :typing) (:types ball box)\n"
        "  (:predicates (free ?b - box) (out ?x - ball) (in ?x - ball ?b - box)"
        " (stored ?x - ball))\n"
        "  (:action put :parameters (?x - ball ?b - box)\n"
        "    :precondition (and (out ?x) (free ?b))\n"
        "    :effect (and (in ?x ?b) (stored ?x) (not (out ?x)) (not (free ?b))))\n"
        "  (:action take :parameters (?x - ball ?b - box)\n"
        "    :precondition (in ?x ?b)\n"
        "    :effect (and (out ?x) (free ?b) (not (in ?x ?b)) (not (stored ?x)))))\n"
    )
    problem = folder / "holes-problem.pddl"
    names = range(balls)
    problem.write_text(
        "(define (problem too-few-boxes) (:domain holes)\n"
        f"  (:objects {' '.join(f'b{k}' for k in names)} - ball"
        f" {' '.join(f'x{k}' for k in names[:-1])} - box)\n"
        f"  (:init {' '.join(f'(out b{k})' for k in names)}"
        f" {' '.join(f'(free x{k})' for k in names[:-1])})\n"
        f"  (:goal (and {' '.join(f'(stored b{k})' for k in names)})))\n"
    )
    return domain, problem


@pytest.mark.parametrize(
    ("items", "stage"),
    [(20_000, "reading the domain and problem"), (1_500, "translating, searching or validating")],
)
def test_finding_6_plan_timeout_covers_reading_translating_searching_and_validating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], items: int, stage: str
) -> None:
    # Unbounded, 20,000 items take about a minute (most of it reading); 1,500 read in a
    # fraction of the limit and then take longer than it to translate and plan.
    problem = kitchen_problem(tmp_path / "many.pddl", items)
    out = tmp_path / "plan.txt"
    start = time.monotonic()
    code = main(["plan", KITCHEN, str(problem), "--timeout", "2", "-o", str(out)])
    took = time.monotonic() - start
    assert code == 4
    # On a loaded machine the 1,500 items may still be being read when the time runs out;
    # either way the message names the stage it ran out in.
    stages = {stage, "reading the domain and problem"}
    assert capsys.readouterr().err.splitlines()[-1] in {
        "groundsym plan: no plan within the time limit of 2 s (--timeout), which ran out "
        f"while {s}; raise --timeout or simplify the problem"
        for s in stages
    }
    assert took < 2 + GRACE + SLACK
    assert not out.exists()


def test_finding_6_a_timeout_of_1e10_is_held_to_a_week(
    capsys: pytest.CaptureFixture[str],
) -> None:
    problem = str(ROOT / "problems" / "set-table-1.pddl")
    assert main(["plan", KITCHEN, problem, "--timeout", "1e10"]) == 0
    assert "(pickup cup-1 cupboard hand)" in capsys.readouterr().out
    assert MAX_SECONDS == 7 * 24 * 3600


def _children(pid: int) -> set[int]:
    """Return the processes whose parent is pid."""
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # ended meanwhile
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            found.add(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    """Return True when pid is a process that has not ended (zombies have ended)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _command(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def wide(folder: Path, things: int = 40) -> tuple[Path, Path]:
    """Write a task whose translation runs for minutes: an action over 4 of `things` things."""
    domain = folder / "wide.pddl"
    domain.write_text(
        "(define (domain wide) (:requirements :strips :typing) (:types thing)\n"
        "  (:predicates (q ?a - thing) (p ?a ?b ?c ?d - thing))\n"
        "  (:action link :parameters (?a ?b ?c ?d - thing)\n"
        "    :precondition (and (q ?a) (q ?b) (q ?c) (q ?d)) :effect (p ?a ?b ?c ?d)))\n"
    )
    problem = folder / "wide-problem.pddl"
    names = [f"t{k}" for k in range(things)]
    problem.write_text(
        f"(define (problem wide) (:domain wide) (:objects {' '.join(names)} - thing)\n"
        f"  (:init {' '.join(f'(q {name})' for name in names)}) (:goal (p t0 t1 t2 t3)))\n"
    )
    return domain, problem


def _cpu_seconds(pid: int) -> float:
    """Return the processor time pid has used (s), 0 when it has ended."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _descendants(pid: int) -> set[int]:
    """Return the processes below pid: its children, theirs, and so on."""
    found = _children(pid)
    for child in list(found):
        found |= _descendants(child)
    return found


def _start(
    tmp_path: Path, stage: str, backend: str = "direct"
) -> tuple[subprocess.Popen[bytes], set[int], Path]:
    """Start ``groundsym plan``; return it, its children and its TMPDIR once at `stage`.

    ``"searching"``: the search binary runs (beside the warm translator);
    ``"translating"``: the translator has worked on the task for half a second.
    """
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    domain, problem = pigeonhole(tmp_path) if stage == "searching" else wide(tmp_path)
    process = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from executive.cli import main; sys.exit(main())",
            "plan",
            str(domain),
            str(problem),
            "--timeout",
            "600",
            "--backend",
            backend,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "TMPDIR": str(temporary)},
        cwd=tmp_path,  # unified-planning's driver writes output.sas here
    )
    for _ in range(1200):  # until the stage is reached, at most about a minute
        children = _children(process.pid) if backend == "direct" else _descendants(process.pid)
        programs = {child: _command(child) for child in children}
        searching = [c for c, line in programs.items() if "downward" in line.split(" ", 1)[0]]
        translating = [c for c, line in programs.items() if "translate_worker" in line]
        if stage == "searching" and searching and backend != "direct":
            return process, children, temporary  # the driver and the search
        if stage == "searching" and searching:
            assert len(children) == 2  # the warm translator and the search
            assert any(temporary.iterdir())  # the search's folder
            return process, children, temporary
        if stage == "translating" and translating and _cpu_seconds(translating[0]) >= 0.5:
            assert not searching
            return process, children, temporary
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    process.kill()
    raise AssertionError(f"planning never got to {stage}")


@linux_only
@pytest.mark.parametrize(
    ("signum", "stage", "backend"),
    [
        (signal.SIGTERM, "searching", "direct"),
        (signal.SIGHUP, "searching", "direct"),
        (signal.SIGTERM, "translating", "direct"),
        (signal.SIGTERM, "searching", "unified-planning"),
    ],
)
def test_finding_6_a_stopping_signal_kills_the_children_and_removes_the_temporary_folders(
    tmp_path: Path, signum: signal.Signals, stage: str, backend: str
) -> None:
    process, children, temporary = _start(tmp_path, stage, backend)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum
    assert err.decode().splitlines()[-1] == (
        f"groundsym plan: stopped by {signum.name} while translating, searching or "
        "validating; the planner's processes were stopped and its temporary files removed"
    )
    assert [child for child in children if _alive(child)] == []
    assert list(temporary.iterdir()) == []


@linux_only
@pytest.mark.parametrize("stage", ["translating", "searching"])
def test_finding_6_the_children_die_with_the_planner_even_on_sigkill(
    tmp_path: Path, stage: str
) -> None:
    # A busy translator notices no closed pipe until it answers, minutes later; the
    # kernel kills it (and the search) as the planner ends.
    process, children, _ = _start(tmp_path, stage)
    process.kill()
    process.communicate(timeout=60)
    for _ in range(100):  # the kernel signals them as the planner ends: a moment
        if not any(_alive(child) for child in children):
            break
        time.sleep(0.05)
    left = [child for child in children if _alive(child)]
    for child in left:  # do not leave them running if the test fails
        os.kill(child, signal.SIGKILL)
    assert left == []


def test_a_deadline_that_strikes_inside_a_finalizer_is_delivered_again() -> None:
    from executive.planning.deadline import Guard, Stopped

    class Slow:
        def __del__(self) -> None:
            end = time.monotonic() + 0.3
            while time.monotonic() < end:  # the alarm strikes here, in the finalizer
                pass

    stopped_in = ""
    with pytest.raises(Stopped), Guard(0.05):
        item = Slow()
        del item  # Stopped raised inside __del__ is swallowed by Python
        stopped_in = "after the finalizer"
        end = time.monotonic() + 5
        while time.monotonic() < end:
            pass
        stopped_in = "never"
    assert stopped_in == "after the finalizer"
