"""The planning stage's commands: plan, problem, world snapshot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from executive.cli import main
from groundsym.observation import Observation
from groundsym.pddl import load_domain, load_problem
from groundsym.store import open_memory
from groundsym.symbols import LocationSymbol, SymbolTable

ROOT = Path(__file__).parents[2]
KITCHEN = str(ROOT / "domains" / "kitchen.pddl")
DATA = ROOT / "tests" / "data" / "planning"

PLACES = {
    "fridge": ("in", (0.0, 0.0, 1.0), {"milk": 3.0}),
    "cupboard": ("in", (1.0, 0.0, 1.5), {"cup": 2.0}),
    "table": ("on", (2.0, 1.0, 0.78), {"cup": 4.0}),
    "shelf": ("on", (3.0, 0.0, 1.6), {"cereal": 1.0}),
}


def write_symbols(path: Path) -> Path:
    symbols = [
        LocationSymbol(
            name,
            0.9,
            function,
            np.ones(1),
            np.array([mean]),
            np.array([np.eye(3) * 0.05**2]),
            members,
            f"c{i}",
        )
        for i, (name, (function, mean, members)) in enumerate(PLACES.items())
    ]
    SymbolTable(tuple(symbols)).save(path)
    return path


def test_plan_writes_the_plan_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan.txt"
    problem = str(ROOT / "problems" / "set-table-2.pddl")
    assert main(["plan", KITCHEN, problem, "--backend", "direct", "-o", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[-1] == f"; cost = {len(lines) - 1} (unit cost)"
    assert "(close fridge hand)" in lines  # the goal closes the fridge the robot left open
    captured = capsys.readouterr()
    assert captured.out.startswith(f"wrote {out}: {len(lines) - 1} steps, cost ")
    assert "warning: action 'open' has the name of a predicate" in captured.err


def test_an_unsolvable_problem_exits_3_without_a_plan_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "plan.txt"
    code = main(
        ["plan", KITCHEN, str(DATA / "no-hand.pddl"), "--backend", "direct", "-o", str(out)]
    )
    assert code == 3
    assert capsys.readouterr().err.splitlines()[-1] == (
        "groundsym plan: the problem has no plan: Fast Downward proved the goal unreachable"
    )
    assert not out.exists()


def test_a_bad_timeout_is_an_input_error(capsys: pytest.CaptureFixture[str]) -> None:
    problem = str(ROOT / "problems" / "set-table-1.pddl")
    assert main(["plan", KITCHEN, problem, "--timeout", "0"]) == 2
    assert capsys.readouterr().err == (
        "groundsym plan: --timeout must be a positive number of seconds, got 0\n"
    )


def test_snapshot_then_problem_then_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = write_symbols(tmp_path / "symbols.json")
    with open_memory(tmp_path / "m.db", create=True) as memory:
        memory.add(
            [
                Observation.isotropic("cup", (1.0, 0.0, 1.5), 0.01, "putdown", object="cup-1"),
                Observation.isotropic("cup", (2.0, 1.0, 0.78), 0.01, "putdown", object="cup-1"),
                Observation.isotropic("milk", (0.0, 0.0, 1.0), 0.01, "putdown", object="milk-1"),
            ]
        )
    world = tmp_path / "world.json"
    args = ["world", "snapshot", "--memory", str(tmp_path / "m.db"), "--symbols", str(symbols)]
    assert main([*args, "-o", str(world)]) == 0
    assert json.loads(world.read_text()) == {
        "objects": [
            {"name": "cup-1", "class": "cup", "at": "table", "position": [2.0, 1.0, 0.78]},
            {"name": "milk-1", "class": "milk", "at": "fridge", "position": [0.0, 0.0, 1.0]},
        ],
        "open": {"fridge": False, "cupboard": False},
        "holding": {"hand": None},
    }
    problem = tmp_path / "stow.pddl"
    common = ["--world", str(world), "--symbols", str(symbols), "--domain", KITCHEN]
    memory_args = ["--memory", str(tmp_path / "m.db")]
    assert main(["problem", "--task", "stow-away", *common, *memory_args, "-o", str(problem)]) == 0
    parsed = load_problem(problem, load_domain(KITCHEN))
    assert parsed.name == "stow-away-kitchen"
    assert "(at cup-1 cupboard)" in problem.read_text()  # memory: the cupboard, not the table
    assert main(["plan", KITCHEN, str(problem), "--backend", "direct"]) == 0
    out = capsys.readouterr().out
    assert "(putdown cup-1 cupboard hand)" in out and "(close cupboard hand)" in out


def test_problem_refuses_an_unknown_goal_location(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "world.json"
    world.write_text(json.dumps({"objects": [{"name": "cup-1", "class": "cup", "at": "table"}]}))
    out = tmp_path / "p.pddl"
    code = main(
        [
            "problem",
            "--goal",
            "(at cup-1 fridg)",
            "--world",
            str(world),
            "--domain",
            KITCHEN,
            "-o",
            str(out),
        ]
    )
    assert code == 2
    assert capsys.readouterr().err == (
        "groundsym problem: unknown location 'fridg' (known: table)\n"
    )
    assert not out.exists()


def test_running_out_of_time_exits_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    problem = str(ROOT / "problems" / "stow-away-1.pddl")
    out = tmp_path / "plan.txt"
    args = ["plan", KITCHEN, problem, "--timeout", "0.001", "--backend", "direct", "-o", str(out)]
    assert main(args) == 4
    assert capsys.readouterr().err.splitlines()[-1] == (
        "groundsym plan: no plan within the time limit of 0.001 s (--timeout), which ran "
        "out while reading the domain and problem; raise --timeout or simplify the problem"
    )
    assert not out.exists()


def test_malformed_options_are_input_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = write_symbols(tmp_path / "symbols.json")
    with open_memory(tmp_path / "m.db", create=True):
        pass
    args = ["world", "snapshot", "--memory", str(tmp_path / "m.db"), "--symbols", str(symbols)]
    assert main([*args, "--holding", "hand", "-o", str(tmp_path / "w.json")]) == 2
    assert capsys.readouterr().err == (
        "groundsym world: --holding expects HAND=OBJECT, got 'hand'\n"
    )
    world = tmp_path / "world.json"
    world.write_text(json.dumps({"objects": [{"name": "cup-1", "class": "cup", "at": "table"}]}))
    problem = ["problem", "--task", "stow-away", "--item", "cup", "--world", str(world)]
    assert main([*problem, "--domain", KITCHEN, "-o", str(tmp_path / "p.pddl")]) == 2
    assert capsys.readouterr().err == (
        "groundsym problem: --item is for --task set-table; give other goals with --goal\n"
    )
    assert not (tmp_path / "w.json").exists() and not (tmp_path / "p.pddl").exists()


def test_problem_warns_about_objects_at_no_known_place(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "world.json"
    objects = [
        {"name": "cup-1", "class": "cup", "at": "table"},
        {"name": "milk-1", "class": "milk", "at": None},
    ]
    world.write_text(json.dumps({"objects": objects}))
    out = tmp_path / "p.pddl"
    goal = ["problem", "--goal", "(at cup-1 table)", "--world", str(world)]
    assert main([*goal, "--domain", KITCHEN, "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert (
        "warning: 1 object(s) at no known place, which no plan can move: milk-1 (their latest "
        "observations lie in no symbol's region; confirm the symbols or add demonstrations)\n"
    ) in err
    assert out.exists()


PDDL = ROOT / "tests" / "data" / "pddl"


def test_plan_gives_fast_downward_recursive_derived_predicates(
    capsys: pytest.CaptureFixture[str],
) -> None:
    domain, problem = PDDL / "recursive-domain.pddl", PDDL / "recursive-problem.pddl"
    assert main(["plan", str(domain), str(problem)]) == 0  # groundsym's validator
    assert capsys.readouterr().out == "(go hall pantry)\n; cost = 1 (unit cost)\n"
    assert main(["plan", str(domain), str(problem), "--validator", "unified-planning"]) == 0
    out, err = capsys.readouterr()
    assert out == "(go hall pantry)\n; cost = 1 (unit cost)\n"
    assert err.startswith(
        "unified-planning's plan validator cannot take this task: it takes no derived "
        "predicates; the plan was checked by groundsym's validator instead\n"
    )
    assert main(["plan", str(domain), str(problem), "--backend", "unified-planning"]) == 2
    assert "derived predicate 'reachable' is recursive" in capsys.readouterr().err


def test_plan_falls_back_to_groundsym_s_validator_where_unified_planning_has_none(
    capsys: pytest.CaptureFixture[str],
) -> None:
    domain, problem = PDDL / "costs-domain.pddl", PDDL / "undefined-cost-problem.pddl"
    assert main(["plan", str(domain), str(problem), "--validator", "unified-planning"]) == 0
    out, err = capsys.readouterr()
    assert out.endswith("; cost = 5 (general cost)\n")
    assert err.startswith(
        "unified-planning's plan validator cannot take this task: none of its engines takes "
        "all of the task's features (here: numeric values the problem's :init leaves "
        "undefined); the plan was checked by groundsym's validator instead\n"
    )
    assert "Traceback" not in err


def test_plan_checks_with_groundsym_s_validator_unless_told(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from executive.cli import build_parser

    parser = build_parser(("planning",))
    assert parser.parse_args(["plan", "d", "p"]).validator == "groundsym"
    problem = str(ROOT / "problems" / "set-table-1.pddl")
    plans = []
    for extra in ([], ["--validator", "unified-planning"]):
        out = tmp_path / f"plan{len(plans)}"
        assert main(["plan", KITCHEN, problem, "-o", str(out), *extra]) == 0
        plans.append(out.read_text())
    assert plans[0] == plans[1]
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    assert "groundsym's validator (default" in " ".join(capsys.readouterr().out.split())
