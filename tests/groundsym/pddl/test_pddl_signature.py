"""The spatial signature, domain extension and the check/extend commands."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from executive.cli import main
from groundsym.errors import SemanticError
from groundsym.pddl import (
    Atom,
    Domain,
    ExtensionError,
    SignatureError,
    TypedName,
    check_problem,
    drop_constant_objects,
    extend_domain,
    load_domain,
    load_problem,
    location_facts,
    parse_domain,
    parse_problem,
    spatial_signature,
    write_domain,
    write_problem,
)

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests/data/pddl"


@dataclass(frozen=True)
class Symbol:
    name: str
    function: str


@pytest.fixture
def kitchen() -> Domain:
    return load_domain(ROOT / "domains/kitchen.pddl")


def test_kitchen_signature(kitchen: Domain) -> None:
    sig = spatial_signature(kitchen)
    assert (sig.predicate, sig.item_type, sig.location_type) == ("at", "item", "location")
    assert sig.putdown_actions == ("putdown",)
    assert sig.pickup_actions == ("pickup",)
    assert (sig.container_type, sig.surface_type) == ("container", "surface")
    assert sig.open_predicate == "open"


def test_third_party_signature_with_another_spatial_predicate() -> None:
    domain = load_domain(DATA / "regions-domain.pddl")
    sig = spatial_signature(domain, at="item-at")
    assert (sig.item_type, sig.location_type) == ("item", "region")
    assert sig.putdown_actions == ("putdown_to_region",)
    assert sig.pickup_actions == ("pick_from_region",)
    assert sig.container_type == "container"
    assert sig.open_predicate == "is-open"
    # robot is a subtype of region too, but it is a role, not a surface
    assert sig.surface_type is None


def test_signature_of_a_domain_with_constants_and_either() -> None:
    sig = spatial_signature(load_domain(DATA / "constants-domain.pddl"))
    assert (sig.item_type, sig.location_type) == ("dish", "place")
    assert sig.putdown_actions == ("place", "place-inside")
    assert (sig.container_type, sig.surface_type, sig.open_predicate) == (
        "cupboard",
        "shelf",
        "opened",
    )


def test_static_container_marker_is_found() -> None:
    domain = parse_domain(
        "(define (domain d) (:requirements :typing) (:types item place)"
        " (:predicates (at ?x - item ?p - place) (openable ?p - place) (held ?x - item))"
        " (:action put :parameters (?x - item ?p - place)"
        " :precondition (and (held ?x) (not (openable ?p))) :effect (at ?x ?p)))"
    )
    sig = spatial_signature(domain)
    assert sig.container_predicate == "openable"
    assert sig.container_type is None
    symbols = [Symbol("fridge", "in"), Symbol("table", "on")]
    extended = extend_domain(domain, symbols, signature=sig)
    assert {c.name: c.type for c in extended.constants} == {"fridge": "place", "table": "place"}
    assert sig.location_predicate is None  # asked not to hold: not a place marker
    assert location_facts(sig, symbols) == (Atom("openable", ("fridge",)),)
    assert (
        location_facts(spatial_signature(load_domain(ROOT / "domains/kitchen.pddl")), symbols) == ()
    )


def test_missing_spatial_predicate_is_a_clear_error(kitchen: Domain) -> None:
    with pytest.raises(SignatureError) as caught:
        spatial_signature(load_domain(DATA / "regions-domain.pddl"))
    assert str(caught.value) == (
        f"{DATA / 'regions-domain.pddl'}:4:17: unknown spatial predicate 'at' (known: "
        "in-gripper, item-at, robot-at) (name the domain's spatial predicate)\n"
        "    (define (domain region-kitchen)\n"
        "                    ^"
    )
    with pytest.raises(SignatureError, match="spatial predicate 'handempty' takes 1 argument"):
        spatial_signature(kitchen, at="handempty")


def test_extend_adds_typed_constants_by_function_and_is_pure(kitchen: Domain) -> None:
    before = write_domain(kitchen)
    symbols = [Symbol("fridge", "in"), Symbol("table", "on"), Symbol("Cupboard", "in")]
    extended = extend_domain(kitchen, symbols)
    assert write_domain(kitchen) == before
    assert kitchen.constants == ()
    assert extended.constants == (
        TypedName("fridge", ("container",)),
        TypedName("table", ("surface",)),
        TypedName("cupboard", ("container",)),
    )
    assert parse_domain(write_domain(extended)) == extended


def test_extend_never_declares_a_name_twice(kitchen: Domain) -> None:
    once = extend_domain(kitchen, [Symbol("fridge", "in")])
    twice = extend_domain(once, [Symbol("fridge", "in"), Symbol("table", "on")])
    assert [c.name for c in twice.constants] == ["fridge", "table"]
    assert extend_domain(twice, [Symbol("table", "on")]) is twice
    assert write_domain(twice).count("fridge") == 1


def test_extend_without_container_types_uses_the_location_type() -> None:
    domain = load_domain(DATA / "costs-domain.pddl")
    extended = extend_domain(domain, [Symbol("fridge", "in"), Symbol("table", "on")])
    assert {c.type for c in extended.constants} == {"location"}
    untyped = extend_domain(load_domain(DATA / "untyped-domain.pddl"), [Symbol("shelf", "on")])
    assert untyped.constants == (TypedName("shelf"),)
    assert "(:constants\n    shelf)" in write_domain(untyped)


@pytest.mark.parametrize(
    ("symbol", "message"),
    [
        (
            Symbol("top shelf", "on"),
            "location symbol 'top shelf' is not a legal PDDL name: expected letters, digits, "
            "'-' and '_' starting with a letter; rename the symbol",
        ),
        (
            Symbol("fridge", "under"),
            "location symbol 'fridge' has function 'under': expected 'in' or 'on'",
        ),
        (
            Symbol("hand", "on"),
            "location symbol 'hand' has the name of a type of domain 'kitchen'; rename the symbol",
        ),
    ],
)
def test_extend_refuses_bad_symbols(kitchen: Domain, symbol: Symbol, message: str) -> None:
    with pytest.raises(ExtensionError) as caught:
        extend_domain(kitchen, [symbol])
    assert str(caught.value) == message


def test_extend_refuses_a_symbol_named_like_a_non_location_constant() -> None:
    domain = load_domain(DATA / "constants-domain.pddl")
    with pytest.raises(ExtensionError) as caught:
        extend_domain(domain, [Symbol("right-hand", "on")])
    assert str(caught.value) == (
        "location symbol 'right-hand' clashes with the domain's constant 'right-hand' - hand, "
        "which is not a place; rename the symbol"
    )


def test_problem_objects_that_became_constants_are_dropped(kitchen: Domain) -> None:
    problem = load_problem(DATA / "hands-problem.pddl", kitchen)
    extended = extend_domain(kitchen, [Symbol("fridge", "in"), Symbol("table", "on")])
    # refused by the checks, as Fast Downward refuses it; dropped for good by the helper
    with pytest.raises(SemanticError, match="re-declares the domain's constant 'table'"):
        check_problem(problem, extended)
    clean = drop_constant_objects(problem, extended)
    assert [o.name for o in clean.objects] == ["cup", "hand"]
    again = parse_problem(write_problem(clean), domain=extended)
    assert not any("re-declares" in w.message for w in again.warnings)
    assert drop_constant_objects(clean, extended) is clean


def test_check_command_prints_the_signature(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    code = main(
        [
            "check",
            "tests/data/pddl/regions-domain.pddl",
            "tests/data/pddl/regions-problem.pddl",
            "--at",
            "item-at",
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0
    assert out == (
        "domain region-kitchen: 5 types, 0 constants, 5 predicates, 5 actions\n"
        "spatial predicate: (item-at ?x - item ?y - region)\n"
        "location type: region\n"
        "putdown actions: putdown_to_region\n"
        "pickup actions: pick_from_region\n"
        "containers: container (type), surfaces: - (type)\n"
        "door predicate: is-open, container marker: -, location marker: -\n"
        "problem region-kitchen-1: 7 objects, 4 init facts, goal given\n"
        "planner: ready\n"
    )
    assert err == (
        "tests/data/pddl/regions-domain.pddl:8:11: warning: type 'region' is listed as a "
        "subtype of itself; read as a type of its own (the planner gets it without the "
        "self-reference)\n"
        "        robot region container - region\n"
        "              ^\n"
    )


def test_extend_command_writes_a_domain_that_parses_back(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kitchen: Domain
) -> None:
    out = tmp_path / "kitchen-extended.pddl"
    code = main(
        [
            "extend",
            str(ROOT / "domains/kitchen.pddl"),
            "--symbols",
            str(DATA / "symbols.json"),
            "-o",
            str(out),
        ]
    )
    assert code == 0
    assert capsys.readouterr().out == (
        f"wrote {out}: 2 location constants added to domain kitchen\n"
    )
    extended = load_domain(out)
    assert extended == extend_domain(kitchen, [Symbol("fridge", "in"), Symbol("table", "on")])


def test_extend_command_leaves_no_file_on_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = tmp_path / "symbols.json"
    table = json.loads((DATA / "symbols.json").read_text())
    table["symbols"][0]["name"] = "hand"
    symbols.write_text(json.dumps(table))
    out = tmp_path / "out.pddl"
    code = main(
        ["extend", str(ROOT / "domains/kitchen.pddl"), "--symbols", str(symbols), "-o", str(out)]
    )
    assert code == 2
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [symbols]
    assert capsys.readouterr().err.endswith(
        "groundsym extend: location symbol 'hand' has the name of a type of domain "
        "'kitchen'; rename the symbol\n"
    )


def test_extend_command_reports_a_bad_symbols_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    symbols = tmp_path / "symbols.json"
    symbols.write_text('{"clusters": []}')
    out = tmp_path / "x.pddl"
    code = main(
        ["extend", str(ROOT / "domains/kitchen.pddl"), "--symbols", str(symbols), "-o", str(out)]
    )
    assert code == 2
    assert not out.exists()
    assert capsys.readouterr().err == (
        f'groundsym extend: {symbols}: expected a JSON object with a "symbols" list '
        "(the symbols.json format)\n"
    )


def test_check_command_says_what_the_planner_gets(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    assert main(["check", "domains/kitchen.pddl", "tests/data/pddl/hands-problem.pddl"]) == 0
    out = capsys.readouterr().out
    assert out.endswith("planner: ready (renamed open -> open-p, hand -> hand-t)\n")
    recursive = [
        "tests/data/pddl/recursive-domain.pddl",
        "tests/data/pddl/recursive-problem.pddl",
    ]
    assert main(["check", *recursive, "--at", "robot-at"]) == 2
    assert capsys.readouterr().err.endswith(
        "spatial predicate 'robot-at' takes 1 argument(s): expected (robot-at ITEM LOCATION); "
        "name another spatial predicate\n"
        "        (robot-at ?p - place)\n"
        "         ^\n"
    )
    assert main(["check", *recursive]) == 0
    assert capsys.readouterr().out.endswith(
        "planner: ready; the unified-planning backend refuses it: derived predicate "
        "'reachable' is recursive (reachable -> reachable): unified-planning cannot plan with "
        "it and it cannot be inlined; plan with the direct backend, which gives it to Fast "
        "Downward as it is\n"
    )


def test_untyped_domains_tell_places_by_a_static_predicate() -> None:
    domain = load_domain(DATA / "untyped-domain.pddl")
    sig = spatial_signature(domain)
    assert (sig.location_type, sig.location_predicate) == ("object", "place")
    symbols = [Symbol("fridge", "in"), Symbol("counter", "on")]
    assert location_facts(sig, symbols) == (
        Atom("place", ("fridge",)),
        Atom("place", ("counter",)),
    )
    extended = extend_domain(domain, symbols, signature=sig)
    problem = parse_problem(
        "(define (problem q) (:domain untyped-kitchen) (:objects cup)"
        " (:init (thing cup) (handempty) (holding cup)) (:goal (at cup counter)))",
        domain=extended,
    )
    assert [c.name for c in extended.constants] == ["fridge", "counter"]
    assert problem.goal == Atom("at", ("cup", "counter"))
