"""Compilers from a checked domain and problem to the task the planner gets.

Each compiler is pure: it takes a domain and problem and returns new ones, with what it
takes to read a plan of the result back (:class:`NameMap`, the action copies of
:func:`compile_either`). :func:`for_planner` composes them.
"""

from .derived import inline_derived
from .either import EitherCompiled, compile_either
from .names import NameMap, Renaming, choose_names, rename
from .planner_task import PlannerTask, for_planner
from .repeats import drop_repeats
from .tidy import tidy
from .unsupported import UnsupportedFeatureError
from .widen import Widened, widen_predicates

__all__ = [
    "EitherCompiled",
    "NameMap",
    "PlannerTask",
    "Renaming",
    "UnsupportedFeatureError",
    "Widened",
    "choose_names",
    "compile_either",
    "drop_repeats",
    "for_planner",
    "inline_derived",
    "rename",
    "tidy",
    "widen_predicates",
]
