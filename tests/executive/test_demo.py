"""``groundsym demo``: the whole pipeline from an empty memory, every stage's file written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from executive.cli import main
from executive.episode import EpisodeLog
from groundsym.pddl import load_domain

pytestmark = [pytest.mark.slow, pytest.mark.physics]


def test_the_demo_runs_the_whole_pipeline(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--seed", "0"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    for name in (
        "observations.jsonl",
        "memory.db",
        "symbols.json",
        "kitchen-extended.pddl",
        "set-table.pddl",
        "set-table.plan",
        "set-table.jsonl",
        "stow-away.pddl",
        "stow-away.jsonl",
        "report.txt",
    ):
        assert (out / name).exists(), name
    # Progress is printed stage by stage, the teacher's answers are counted.
    for stage in ("[demonstrations]", "[grounding]", "[domain]", "[set-table]", "[stow-away]"):
        assert stage in printed
    symbols = json.loads((out / "symbols.json").read_text())
    assert {"fridge", "table"} <= {s["name"] for s in symbols["symbols"]}
    assert "question(s)" in printed
    report = (out / "report.txt").read_text()
    # Both tasks are judged by the household: goals fixed from the truth at the start.
    assert report.count("[household: success]") == 2, report
    log = EpisodeLog.load(out / "set-table.jsonl")
    household = log.events("household")[0]
    assert household["items"] == ["cup", "plate", "knife", "milk", "cereal"]
    verdict = log.records[-1]
    assert verdict["event"] == "verdict" and verdict["outcome"] == "success"
    assert verdict["failures"] == [] and verdict["grounding"] == {}
    stow = EpisodeLog.load(out / "stow-away.jsonl").events("household")[0]
    assert stow["homes"]["knife-1"] == ["drawer"] and "drawer" in stow["closed"]
    # The extended domain declares the symbols once, as constants of their kind.
    domain = load_domain(out / "kitchen-extended.pddl")
    kinds = {c.name: c.type for c in domain.constants}
    assert kinds["fridge"] == "container" and kinds["table"] == "surface"

    # Each stage can be run on its own: the robot of the demo sets the table again, and
    # clears it in the same kitchen.
    log = tmp_path / "run.jsonl"
    args = ["--memory", str(out / "memory.db"), "--symbols", str(out / "symbols.json")]
    code = main(["run", "set-table", "stow-away", *args, "--seed", "0", "--log", str(log)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "set-table: reached its goal" in printed and "stow-away: reached its goal" in printed
    assert printed.count("[household: success]") == 2
    records = EpisodeLog.load(log).records
    assert [r["task"] for r in records if r["event"] == "start"] == ["set-table", "stow-away"]
