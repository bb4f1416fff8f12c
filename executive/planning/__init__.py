"""Planning with Fast Downward: the :class:`Planner`, its results, one-shot calls.

The public API::

    Planner(optimal=False, timeout=30.0, backend="direct", validate=True,
            validator="groundsym")                       .solve(domain, problem)
    plan(domain, problem, ...) -> PlanResult             plan_text(domain_text, problem_text, ...)
    PlanResult(status, steps, message, ...)              Status: solved, unsolvable, timeout, error
    BACKENDS, VALIDATORS                                 SATISFICING_SEARCH, OPTIMAL_SEARCH
    search_binary(), driver_script()                     (Fast Downward's parts)

The names are loaded on first use: the translator process
(``python -m executive.planning.translate_worker``) starts below this package and must
import nothing but Fast Downward's translator.
"""

TYPE_CHECKING = False
if TYPE_CHECKING:
    from .fast_downward import OPTIMAL_SEARCH, SATISFICING_SEARCH, driver_script, search_binary
    from .planner import (
        BACKENDS,
        VALIDATORS,
        Backend,
        Planner,
        PlanResult,
        Status,
        Validator,
        plan,
        plan_text,
    )

#: Where each public name lives.
_HOMES = {
    "BACKENDS": "planner",
    "VALIDATORS": "planner",
    "Backend": "planner",
    "Planner": "planner",
    "PlanResult": "planner",
    "Status": "planner",
    "Validator": "planner",
    "plan": "planner",
    "plan_text": "planner",
    "OPTIMAL_SEARCH": "fast_downward",
    "SATISFICING_SEARCH": "fast_downward",
    "driver_script": "fast_downward",
    "search_binary": "fast_downward",
}

__all__ = [
    "BACKENDS",
    "OPTIMAL_SEARCH",
    "SATISFICING_SEARCH",
    "VALIDATORS",
    "Backend",
    "PlanResult",
    "Planner",
    "Status",
    "Validator",
    "driver_script",
    "plan",
    "plan_text",
    "search_binary",
]


def __getattr__(name: str) -> object:
    """Return a public name, importing its module on first use."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """Return the module's names, the public ones included before they are loaded."""
    return sorted({*globals(), *__all__})
