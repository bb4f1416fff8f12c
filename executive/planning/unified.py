"""The unified-planning side of planning: its task, its OneshotPlanner, its validator, its plans.

unified-planning's task is built straight from groundsym's trees
(:class:`~executive.planning.unified_compiler.Compiler`) or, where the trees are not
covered, read from the planner-side texts by unified-planning's PDDL reader. Everything
here speaks the planner-side names. unified-planning is imported when first used, so that
importing the planner stays light.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import warnings
from collections.abc import Callable
from typing import Any

from groundsym.errors import InputError, PlanningError
from groundsym.pddl import Domain, Problem, parse_domain, parse_problem
from groundsym.pddl.plan import PlanStep, read_plan
from groundsym.records import record

from .unified_compiler import Compiler, quiet_environment


class ReadError(Exception):
    """unified-planning's reader could not read the planner-side task."""


class NoEngineError(Exception):
    """unified-planning has no engine (planner or validator) for the task's kind."""


class Tasks:
    """unified-planning's tasks for planner-side texts: built from the trees, else read.

    The compiler keeps the domain's part between calls; the reader (unified-planning's
    ``PDDLReader``) is made on first use.
    """

    def __init__(self) -> None:
        self._compiler: Compiler | None = None
        self._reader: Any = None

    def warm_up(self) -> None:
        """Make the PDDL reader now rather than on first use."""
        self._reader = self._reader or _new_reader()

    def read(
        self, domain_text: str, problem_text: str, trees: tuple[Domain, Problem] | None = None
    ) -> Any:
        """Return unified-planning's problem for the texts (trees: their parsed form, if known).

        Raises ReadError when neither the compiler nor the reader can make it.
        """
        if trees is None:
            try:
                trees = (
                    parse_domain(domain_text, check=False),
                    parse_problem(problem_text, check=False),
                )
            except InputError:
                trees = None
        if trees is not None:
            self._compiler = self._compiler or Compiler()
            try:
                return self._compiler.problem(*trees)
            except Exception:  # unified-planning's reader is the sound fallback
                pass
        return self.read_text(domain_text, problem_text)

    def read_text(self, domain_text: str, problem_text: str) -> Any:
        """Return unified-planning's problem as its PDDL reader reads the texts (or ReadError).

        The reader parses the domain on every call: it offers no public way to reuse a
        parsed domain.
        """
        self._reader = self._reader or _new_reader()
        try:
            return self._reader.parse_problem_string(domain_text, problem_text)
        except Exception as exc:  # the reader raises many kinds of exception
            raise ReadError(str(exc).strip() or type(exc).__name__) from exc


def _new_reader() -> Any:
    from unified_planning.io import PDDLReader

    quiet_environment()
    return PDDLReader()


@record
class OneshotAnswer:
    """What unified-planning's OneshotPlanner said: its status's name, plan, log and warnings."""

    status: str
    plan: Any = None
    log: str = ""
    warnings: tuple[str, ...] = ()


#: The OneshotPlanner statuses of a found plan.
SOLVED_STATUSES = ("SOLVED_SATISFICING", "SOLVED_OPTIMALLY")


def solve_oneshot(problem: Any, *, optimal: bool, left: float) -> OneshotAnswer:
    """Return the answer of ``fast-downward`` (or ``fast-downward-opt``) on problem in left s.

    An optimal search of a problem without a metric gets a plan-length metric, so that
    optimality is reported.
    """
    from unified_planning.exceptions import UPNoSuitableEngineAvailableException

    try:
        return _solve_oneshot(problem, optimal=optimal, left=left)
    except UPNoSuitableEngineAvailableException:
        raise NoEngineError(_no_engine_reason(problem)) from None


# Features of a task that unified-planning's engines often do not take, as users name them.
_FEATURES = {
    "UNDEFINED_INITIAL_NUMERIC": "numeric values the problem's :init leaves undefined",
    "UNDEFINED_INITIAL_SYMBOLIC": "values the problem's :init leaves undefined",
}


def _no_engine_reason(problem: Any) -> str:
    """Return why no engine takes problem, naming the features that usually are the cause."""
    features = set(getattr(problem.kind, "features", ()))
    named = [text for feature, text in _FEATURES.items() if feature in features]
    return "none of its engines takes all of the task's features" + (
        f" (here: {', '.join(named)})" if named else ""
    )


def _solve_oneshot(problem: Any, *, optimal: bool, left: float) -> OneshotAnswer:
    from unified_planning.shortcuts import MinimizeSequentialPlanLength, OneshotPlanner

    seconds = max(1, math.ceil(left))
    if optimal:
        if not problem.quality_metrics:
            problem.add_quality_metric(MinimizeSequentialPlanLength())
        planner = OneshotPlanner(name="fast-downward-opt")
        # The optimal engine takes no parameters and has no public way to set the driver's
        # search time limit, which it honours: the attribute its constructor sets is set.
        planner._fd_search_time_limit = f"{seconds}s"
    else:
        planner = OneshotPlanner(
            name="fast-downward", params={"fast_downward_search_time_limit": f"{seconds}s"}
        )
    if hasattr(planner, "_plan_from_str"):
        # No public hook replaces the engines' plan reading, which builds the PDDL reader's
        # grammar on every call; this reads the same plan lines without it.
        planner._plan_from_str = _read_up_plan
    with planner, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            answer = planner.solve(problem, timeout=left)
        except BaseException:  # a deadline, a signal, Ctrl-C: stop the driver it started
            _stop_driver(planner)
            raise
    said = tuple(f"unified-planning: {w.message}" for w in caught)
    log = "".join(str(m.message) for m in answer.log_messages or ())
    return OneshotAnswer(answer.status.name, answer.plan, log, said)


def _stop_driver(engine: Any) -> None:
    """Kill the Fast Downward driver an interrupted engine left running, with its children.

    unified-planning starts the driver in a session of its own (so its process group
    holds the translator and search it starts) and forgets it only once it has ended.
    """
    process = getattr(engine, "_process", None)
    if process is None or process.poll() is not None:
        return
    with contextlib.suppress(OSError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait()


def validate_plan(problem: Any, up_plan: Any) -> str | None:
    """Return None when up_plan is valid for problem, else the validator's reason."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.exceptions import UPNoSuitableEngineAvailableException
    from unified_planning.shortcuts import PlanValidator

    try:
        with PlanValidator(problem_kind=problem.kind, plan_kind=up_plan.kind) as validator:
            result = validator.validate(problem, up_plan)
    except UPNoSuitableEngineAvailableException:
        raise NoEngineError(_no_engine_reason(problem)) from None
    if result.status == ValidationResultStatus.VALID:
        return None
    reason = getattr(result, "reason", None)
    detail = getattr(result, "inapplicable_action", None)
    text = str(getattr(reason, "name", None) or reason or "invalid")
    if detail is not None:
        text += f" at {detail}"
    return text


def steps_of(up_plan: Any) -> tuple[PlanStep, ...]:
    """Return the steps of a unified-planning sequential plan (planner-side names)."""
    steps = []
    for instance in up_plan.actions:
        args = []
        for parameter in instance.actual_parameters:
            args.append(parameter.object().name if parameter.is_object_exp() else str(parameter))
        steps.append(PlanStep(instance.action.name, tuple(args)))
    return tuple(steps)


def to_up_plan(problem: Any, steps: tuple[PlanStep, ...]) -> Any:
    """Return the unified-planning plan of steps (planner-side names) for problem."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    instances = []
    for step in steps:
        if not problem.has_action(step.action):
            raise PlanningError(f"the plan names an unknown action {step.action!r}")
        action = problem.action(step.action)
        for arg in step.args:
            if not problem.has_object(arg):
                raise PlanningError(f"the plan names an unknown object {arg!r} in {step}")
        objects = [problem.object(arg) for arg in step.args]
        instances.append(ActionInstance(action, objects))
    return SequentialPlan(instances)


def _read_up_plan(problem: Any, plan_text: str, get_item_named: Callable[[str], Any]) -> Any:
    """Return the sequential plan of a plan file's text, names resolved by get_item_named.

    What unified-planning's PDDL engines do with the plan file (``PDDLReader``'s
    ``parse_plan_string`` for sequential plans), without building the reader's grammar
    on every call: one ``(action arg ...)`` a line, ``;`` comments, names lower-cased.
    """
    import unified_planning.model as up_model
    from unified_planning.plans import ActionInstance, SequentialPlan

    em = problem.environment.expression_manager
    instances = []
    for step in read_plan(plan_text):
        action = get_item_named(step.action)
        objects = [get_item_named(arg) for arg in step.args]
        if not isinstance(action, up_model.Action) or not all(
            isinstance(o, up_model.Object) for o in objects
        ):
            raise PlanningError(f"the plan file names what the task does not have: {step}")
        instances.append(ActionInstance(action, tuple(em.ObjectExp(o) for o in objects)))
    return SequentialPlan(instances)


def has_action_costs(problem: Any) -> bool:
    """Return True when the problem's metric gives its actions costs."""
    from unified_planning.model.metrics import MinimizeActionCosts

    return any(isinstance(metric, MinimizeActionCosts) for metric in problem.quality_metrics)


def cost_of(problem: Any, up_plan: Any) -> float | None:
    """Return the plan's cost under the problem's action costs (None if it cannot be told).

    A cost may name static fluents (``(distance ?a ?b)``): the step's arguments are put in
    for the parameters and the static fluents take their initial values.
    """
    from unified_planning.model.metrics import MinimizeActionCosts
    from unified_planning.model.walkers import Simplifier

    metrics = [m for m in problem.quality_metrics if isinstance(m, MinimizeActionCosts)]
    if not metrics:
        return float(len(up_plan.actions))
    metric = metrics[0]
    environment = problem.environment
    simplifier = Simplifier(environment, problem)
    total = 0.0
    for instance in up_plan.actions:
        cost = metric.get_action_cost(instance.action)
        if cost is None:
            continue
        bound = dict(zip(instance.action.parameters, instance.actual_parameters, strict=True))
        value = simplifier.simplify(environment.substituter.substitute(cost, bound))
        if not (value.is_int_constant() or value.is_real_constant()):
            return None
        total += float(value.constant_value())
    return total
