"""`groundsym check` on third-party domains: no spatial predicate is no error."""

from __future__ import annotations

from pathlib import Path

import pytest

from executive.cli import main

ROOT = Path(__file__).parents[2]
PDDL = ROOT / "tests" / "data" / "pddl"


def test_check_reads_the_problem_of_a_domain_without_a_spatial_predicate(
    capsys: pytest.CaptureFixture[str],
) -> None:
    domain, problem = PDDL / "tolerated-domain.pddl", PDDL / "tolerated-problem.pddl"
    assert main(["check", str(domain), str(problem)]) == 0
    assert capsys.readouterr().out == (
        "domain workshop: 2 types, 0 constants, 3 predicates, 1 actions\n"
        "valid PDDL; no spatial predicate: groundsym can plan with it but not extend it\n"
        "problem workshop-1: 2 objects, 1 init facts, goal given\n"
        "planner: ready\n"
    )


def test_check_still_checks_the_problem_of_such_a_domain(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.pddl"
    bad.write_text(
        "(define (problem w) (:domain workshop) (:objects s1 - screw) (:goal (fastened s2)))\n"
    )
    assert main(["check", str(PDDL / "tolerated-domain.pddl"), str(bad)]) == 2
    assert (
        f"groundsym check: {bad}:1:79: unknown object or constant 's2' (known: s1)"
        in capsys.readouterr().err
    )


def test_check_exits_2_when_the_predicate_named_by_at_is_missing(
    capsys: pytest.CaptureFixture[str],
) -> None:
    domain = PDDL / "tolerated-domain.pddl"
    assert main(["check", str(domain), "--at", "at"]) == 2
    assert capsys.readouterr().err.endswith(
        f"groundsym check: {domain}:2:17: unknown spatial predicate 'at' (known: fits, in) "
        "(name the domain's spatial predicate)\n"
        "    (define (domain workshop)\n"
        "                    ^\n"
    )
