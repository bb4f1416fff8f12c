"""Subcommands of the pddl stage: ``groundsym check`` and ``groundsym extend``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from groundsym.errors import InputError
from groundsym.files import write_text_atomic

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    p = subparsers.add_parser(
        "check",
        help="parse and check a PDDL domain (and problem); print its spatial signature",
        description=(
            "Parse a PDDL domain and, if given, a problem; check names, arities and types; "
            "print the spatial predicate, location type, putdown actions and how containers "
            "are told from surfaces. A domain without one is valid PDDL that groundsym can "
            "plan with but not extend (exit 0, unless --at names a predicate it lacks). "
            "Warnings go to stderr."
        ),
    )
    p.add_argument("domain", metavar="DOMAIN", help="the domain file (.pddl)")
    p.add_argument("problem", metavar="PROBLEM", nargs="?", help="a problem file (.pddl)")
    p.add_argument(
        "--at",
        default=None,
        metavar="PRED",
        help="the spatial predicate (default: at, when the domain has one)",
    )
    p.set_defaults(handler=check_command)

    p = subparsers.add_parser(
        "extend",
        help="add learned location symbols to a domain as typed constants",
        description=(
            "Write DOMAIN extended with the symbols of symbols.json as constants: 'in' "
            "symbols as containers, 'on' symbols as surfaces, where the domain has them."
        ),
    )
    p.add_argument("domain", metavar="DOMAIN", help="the domain file (.pddl)")
    p.add_argument("--symbols", required=True, metavar="JSON", help="symbols.json")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the domain to write")
    p.add_argument("--at", default="at", metavar="PRED", help="the spatial predicate (default: at)")
    p.set_defaults(handler=extend_command)


#: What check says of a domain without an (at ITEM LOCATION) predicate.
NO_SPATIAL_PREDICATE = (
    "valid PDDL; no spatial predicate: groundsym can plan with it but not extend it"
)


def _print_warnings(warnings: Any) -> None:
    for w in warnings:
        print(w, file=sys.stderr)


def check_command(args: argparse.Namespace) -> int:
    """Check a domain (and problem) and print what was found; return 0."""
    from groundsym.pddl import SignatureError, load_domain, load_problem, spatial_signature

    domain = load_domain(args.domain)
    _print_warnings(domain.warnings)
    print(
        f"domain {domain.name}: {len(domain.type_names()) - 1} types, "
        f"{len(domain.constants)} constants, {len(domain.predicates)} predicates, "
        f"{len(domain.actions)} actions"
    )
    try:
        print(spatial_signature(domain, args.at or "at").describe())
    except SignatureError:
        if args.at is not None:
            raise
        print(NO_SPATIAL_PREDICATE)
    if args.problem is not None:
        problem = load_problem(args.problem, domain)
        _print_warnings(problem.warnings)
        print(
            f"problem {problem.name}: {len(problem.objects)} objects, "
            f"{len(problem.init)} init facts, goal " + ("none" if problem.goal is None else "given")
        )
        print(_planner_line(domain, problem))
    return 0


def _planner_line(domain: Any, problem: Any) -> str:
    """Say whether the planner can take the task, and under which names.

    The default (direct) backend gives Fast Downward derived predicates as they are; the
    unified-planning backend needs them inlined, which recursive ones cannot be.
    """
    from groundsym.pddl import UnsupportedFeatureError, for_planner

    try:
        task = for_planner(domain, problem, inline_derived=False)
    except UnsupportedFeatureError as exc:
        return f"planner: refused: {exc.message}"
    unified = ""
    if domain.derived:
        try:
            for_planner(domain, problem)
        except UnsupportedFeatureError as exc:
            unified = f"; the unified-planning backend refuses it: {exc.message}"
    already = {*domain.warnings, *problem.warnings}
    _print_warnings(w for w in task.warnings if w not in already and "is called" not in w.message)
    renamed = [
        f"{original} -> {planner}"
        for table in (
            task.names.actions,
            task.names.predicates,
            task.names.types,
            task.names.objects,
        )
        for planner, original in table.items()
    ]
    return "planner: ready" + (f" (renamed {', '.join(renamed)})" if renamed else "") + unified


def extend_command(args: argparse.Namespace) -> int:
    """Write the domain extended with the symbols of symbols.json; return 0."""
    from groundsym.pddl import extend_domain, load_domain, spatial_signature, write_domain
    from groundsym.symbols import SymbolTable

    domain = load_domain(args.domain)
    symbols = SymbolTable.load(args.symbols)
    _print_warnings(domain.warnings)
    signature = spatial_signature(domain, args.at)
    extended = extend_domain(domain, symbols, signature=signature)
    out = Path(args.output)
    if not out.parent.is_dir():
        raise InputError(f"{out}: directory {out.parent} does not exist: create it first")
    write_text_atomic(out, write_domain(extended))
    added = len(extended.constants) - len(domain.constants)
    print(f"wrote {out}: {added} location constants added to domain {domain.name}")
    return 0
