"""PDDL: parse (lark, LALR), check, write, find the spatial signature, extend with symbols.

The public API::

    parse_domain(text, path=None) -> Domain        load_domain(path) -> Domain
    parse_problem(text, path=None) -> Problem      load_problem(path, domain=None) -> Problem
    parse_formula(text) -> Formula                 (a goal such as "(not (open fridge))")
    write_domain(Domain) -> str                    write_problem(Problem) -> str
    spatial_signature(domain, at="at") -> SpatialSignature
    extend_domain(domain, symbols) -> Domain       drop_constant_objects(problem, domain)
    for_planner(domain, problem) -> PlannerTask(domain_text, problem_text, names, warnings)

Each name is imported from its module on first use, so a command that only checks a
file (``groundsym check``) never loads the planner's compiler, the writer or the
extension.
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False
if TYPE_CHECKING:
    from .ast import (
        NOWHERE,
        OBJECT,
        Action,
        And,
        Atom,
        Derived,
        Diagnostic,
        Domain,
        Exists,
        Forall,
        Formula,
        Function,
        FunctionTerm,
        Imply,
        Increase,
        Metric,
        Not,
        Number,
        NumericInit,
        Operation,
        Or,
        PddlValueError,
        Position,
        Predicate,
        Problem,
        TypedName,
        When,
        effect_literals,
        is_variable,
        walk,
    )
    from .checks import check_domain, check_problem
    from .compile import NameMap, PlannerTask, UnsupportedFeatureError, for_planner, inline_derived
    from .extend import (
        ExtensionError,
        constant_type,
        drop_constant_objects,
        extend_domain,
        location_facts,
    )
    from .parser import (
        load_domain,
        load_problem,
        parse_domain,
        parse_formula,
        parse_problem,
        read_text,
    )
    from .signature import SignatureError, SpatialSignature, spatial_signature
    from .writer import write_domain, write_formula, write_problem

#: The module of each public name (relative to this package).
_MODULES: dict[str, str] = {
    **dict.fromkeys(
        (
            "NOWHERE",
            "OBJECT",
            "Action",
            "And",
            "Atom",
            "Derived",
            "Diagnostic",
            "Domain",
            "Exists",
            "Forall",
            "Formula",
            "Function",
            "FunctionTerm",
            "Imply",
            "Increase",
            "Metric",
            "Not",
            "Number",
            "NumericInit",
            "Operation",
            "Or",
            "PddlValueError",
            "Position",
            "Predicate",
            "Problem",
            "TypedName",
            "When",
            "effect_literals",
            "is_variable",
            "walk",
        ),
        ".ast",
    ),
    **dict.fromkeys(("check_domain", "check_problem"), ".checks"),
    **dict.fromkeys(
        ("NameMap", "PlannerTask", "UnsupportedFeatureError", "for_planner", "inline_derived"),
        ".compile",
    ),
    **dict.fromkeys(
        (
            "ExtensionError",
            "constant_type",
            "drop_constant_objects",
            "extend_domain",
            "location_facts",
        ),
        ".extend",
    ),
    **dict.fromkeys(
        (
            "load_domain",
            "load_problem",
            "parse_domain",
            "parse_formula",
            "parse_problem",
            "read_text",
        ),
        ".parser",
    ),
    **dict.fromkeys(("SignatureError", "SpatialSignature", "spatial_signature"), ".signature"),
    **dict.fromkeys(("write_domain", "write_formula", "write_problem"), ".writer"),
}

__all__ = [
    "NOWHERE",
    "OBJECT",
    "Action",
    "And",
    "Atom",
    "Derived",
    "Diagnostic",
    "Domain",
    "Exists",
    "ExtensionError",
    "Forall",
    "Formula",
    "Function",
    "FunctionTerm",
    "Imply",
    "Increase",
    "Metric",
    "NameMap",
    "Not",
    "Number",
    "NumericInit",
    "Operation",
    "Or",
    "PddlValueError",
    "PlannerTask",
    "Position",
    "Predicate",
    "Problem",
    "SignatureError",
    "SpatialSignature",
    "TypedName",
    "UnsupportedFeatureError",
    "When",
    "check_domain",
    "check_problem",
    "constant_type",
    "drop_constant_objects",
    "effect_literals",
    "extend_domain",
    "for_planner",
    "inline_derived",
    "is_variable",
    "load_domain",
    "load_problem",
    "location_facts",
    "parse_domain",
    "parse_formula",
    "parse_problem",
    "read_text",
    "spatial_signature",
    "walk",
    "write_domain",
    "write_formula",
    "write_problem",
]


def __getattr__(name: str) -> object:
    """Return a public name, importing its module on first use."""
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """Return the module's names, the lazily imported ones included."""
    return sorted({*globals(), *__all__})
