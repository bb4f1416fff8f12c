"""Planning with Fast Downward, straight to its components or through unified-planning.

Two backends run the same searches and check every plan:

``"direct"`` (the default)
    Fast Downward's own translator, imported once in a process that imports nothing
    else, pipes its SAS+ task to the search binary, with the search configurations of
    ``fast-downward`` (``lama-first``) and ``fast-downward-opt`` (A* with LM-cut). A
    :class:`Planner` keeps that process warm between calls, which is what replanning
    wants; a one-shot call starts it while the task is prepared. Translating and
    searching from scratch on every call keeps it sound: nothing of an earlier task is
    reused but the imported code. A translator that runs out of time is killed and
    restarted on the next call, so the time limit holds for translation as well as for
    search.

``"unified-planning"``
    ``OneshotPlanner(name="fast-downward")``, or ``fast-downward-opt`` with a
    plan-length metric when the problem has none, so that optimality is reported. Each
    call writes the task, starts Fast Downward's driver, which starts the translator and
    then the search.

Every plan is checked before it is returned. For STRIPS and ADL tasks (the kitchen's
fragment) the check runs on groundsym's planner-side trees with unified-planning's
``SequentialPlanValidator`` semantics (:class:`_TreeValidator`; a test holds its
verdicts to unified-planning's on many valid and invalid plans); ``validator=
"unified-planning"`` and every task outside that fragment use unified-planning's
``PlanValidator`` on unified-planning's task, built straight from groundsym's trees
(the domain's part once per domain), or read by unified-planning's PDDL reader where
the trees are not covered. Outcomes are distinct: ``solved``, ``unsolvable``,
``timeout`` and ``error``, each with a message; :meth:`PlanResult.raise_for_status`
raises :class:`~groundsym.errors.UnsolvableError`, :class:`~groundsym.errors.PlannerTimeoutError`
or :class:`~groundsym.errors.PlanningError` for the last three. Steps come back in the
original names of the domain and problem (through the PDDL layer's name map).
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import re
import select
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, Literal

from groundsym.errors import InputError, PlannerTimeoutError, PlanningError, UnsolvableError
from groundsym.pddl import (
    OBJECT,
    And,
    Atom,
    Domain,
    Exists,
    Forall,
    Formula,
    Imply,
    Increase,
    NameMap,
    Not,
    Number,
    Or,
    Problem,
    When,
    parse_domain,
    parse_problem,
)
from groundsym.pddl.plan import PlanStep, read_plan

Status = Literal["solved", "unsolvable", "timeout", "error"]
Backend = Literal["unified-planning", "direct"]
Validator = Literal["groundsym", "unified-planning"]

#: The backends a :class:`Planner` can use.
BACKENDS: Final = ("unified-planning", "direct")
#: The plan validators a :class:`Planner` can use.
VALIDATORS: Final = ("groundsym", "unified-planning")

#: Fast Downward's lama-first alias: the search ``fast-downward`` runs by default.
SATISFICING_SEARCH: Final = (
    "let(hlm,eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false),cost_type=one),let(hff,eval_modify_costs(ff(),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
#: The search of ``fast-downward-opt``: A* with the LM-cut heuristic (optimal).
OPTIMAL_SEARCH: Final = "astar(lmcut())"

# Fast Downward's exit codes (driver/returncodes.py of Fast Downward).
_FD_SOLVED = frozenset({0, 1, 2, 3})
_FD_UNSOLVABLE = frozenset({10, 11})
_FD_INCOMPLETE = frozenset({12, 13})
_FD_OUT_OF_TIME = frozenset({21, 23, 24})
_FD_OUT_OF_MEMORY = frozenset({20, 22})
_FD_UNSUPPORTED = 34


@dataclass(frozen=True, slots=True)
class PlanResult:
    """What the planner did: status, steps (original names), message, wall time (s), optimality.

    ``cost`` is the plan's cost (its length for unit-cost tasks) or None when unknown
    (the plan file then has no cost line);
    ``unit_cost`` says whether every action costs 1; ``engine`` names the planner used.
    """

    status: Status
    steps: tuple[PlanStep, ...] = ()
    message: str = ""
    seconds: float = 0.0
    optimal: bool = False
    cost: float | None = None
    unit_cost: bool = True
    engine: str = ""
    warnings: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.status not in ("solved", "unsolvable", "timeout", "error"):
            raise ValueError(
                f"status must be solved, unsolvable, timeout or error, got {self.status!r}"
            )
        if self.status != "solved" and self.steps:
            raise ValueError(f"a {self.status} result has no steps")
        object.__setattr__(self, "steps", tuple(self.steps))
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def solved(self) -> bool:
        """Return True when a valid plan was found."""
        return self.status == "solved"

    def raise_for_status(self) -> PlanResult:
        """Return self when solved; raise UnsolvableError, PlannerTimeoutError or PlanningError."""
        if self.status == "solved":
            return self
        if self.status == "unsolvable":
            raise UnsolvableError(self.message)
        if self.status == "timeout":
            raise PlannerTimeoutError(self.message)
        raise PlanningError(self.message)

    def to_text(self) -> str:
        """Return the plan in the standard plan-file format: one ``(action arg ...)`` a line."""
        if self.status != "solved":
            raise PlanningError(f"no plan to write: {self.message}")
        lines = [str(step) for step in self.steps]
        if self.cost is not None:  # no cost line rather than a wrong one
            shown = int(self.cost) if float(self.cost).is_integer() else self.cost
            lines.append(f"; cost = {shown} ({'unit' if self.unit_cost else 'general'} cost)")
        return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# The PDDL layer's task: planner-side text plus the map back to the original names.


Renamer = Callable[[PlanStep], PlanStep]


def _planner_task(
    domain: Domain, problem: Problem
) -> tuple[str, str, Renamer, tuple[str, ...], tuple[Domain, Problem] | None]:
    """Return the planner's texts, a step renamer, the warnings and the planner-side trees."""
    from groundsym.pddl import for_planner

    task = for_planner(domain, problem)
    names = task.names
    warnings = tuple(str(w) for w in task.warnings)

    def rename(step: PlanStep) -> PlanStep:
        return PlanStep(*names.step(step.action, step.args))

    trees = None if task.domain is None or task.problem is None else (task.domain, task.problem)
    return task.domain_text, task.problem_text, rename, warnings, trees


# ---------------------------------------------------------------------------------------
# unified-planning helpers (imported lazily: importing the executive stays light).


def _quiet_environment() -> Any:
    """Return unified-planning's environment with its credits banner switched off."""
    from unified_planning.shortcuts import get_environment

    environment = get_environment()
    environment.credits_stream = None
    return environment


class _Reader:
    """unified-planning's PDDL reader, keeping the last domain it parsed.

    Parsing the domain is most of the reader's time; for replanning the domain does not
    change, so its parse tree is kept (the reader's own parse step, reused as it is).
    """

    def __init__(self) -> None:
        from unified_planning.io import PDDLReader

        _quiet_environment()
        self._reader = PDDLReader()
        self._domain_text: str | None = None
        self._domain_tree: Any = None

    def read(self, domain_text: str, problem_text: str) -> Any:
        """Return unified-planning's problem for the two texts."""
        reader = self._reader
        parse_problem = getattr(reader, "_parse_problem", None)
        grammar = getattr(reader, "_pp_domain", None), getattr(reader, "_pp_problem", None)
        if parse_problem is None or None in grammar:  # another version of the reader
            return reader.parse_problem_string(domain_text, problem_text)
        from unified_planning.io.pddl_reader import parse_string

        domain_str = domain_text.replace("\t", " ").lower()
        if domain_str != self._domain_text:
            self._domain_tree = parse_string(grammar[0], domain_str, parse_all=True)
            self._domain_text = domain_str
        problem_str = problem_text.replace("\t", " ").lower()
        problem_tree = parse_string(grammar[1], problem_str, parse_all=True)
        return parse_problem(self._domain_tree, domain_str, problem_tree, problem_str)


@functools.cache
def _frozen_problem_class() -> Any:
    """Return a unified-planning Problem class whose ``kind`` is computed once.

    unified-planning recomputes a problem's kind (a walk over every expression) each time
    it is asked, about a dozen times per solve and validation. The problems built here are
    not changed once planning starts, so the first answer is kept.
    """
    import unified_planning.model as up_model

    class FrozenKindProblem(up_model.Problem):
        _kept_kind: Any = None

        @property
        def kind(self) -> Any:
            if self._kept_kind is None:
                self._kept_kind = super().kind
            return self._kept_kind.clone()  # callers may change the kind they are given

    return FrozenKindProblem


class _UnsupportedError(Exception):
    """The tree uses something the direct compiler leaves to unified-planning's reader."""


class _Compiler:
    """Builds unified-planning's problem straight from groundsym's trees (no text parsing).

    The domain's types, fluents and actions are built once per domain and shared by the
    problems made for it (nothing here modifies them afterwards). What it does not cover
    (numeric fluents other than ``total-cost``, say) raises _UnsupportedError, and the caller
    reads the text with unified-planning's PDDL reader instead.
    """

    def __init__(self) -> None:
        self._domain: Domain | None = None
        self._parts: Any = None
        self._types: dict[str, Any] = {}

    def problem(self, domain: Domain, problem: Problem) -> Any:
        """Return unified-planning's problem for the planner-side trees."""
        import unified_planning.model as up_model

        if self._parts is None or domain != self._domain:
            self._parts = self._domain_parts(domain)
            self._domain = domain
        env, types, fluents, actions, constants, costs = self._parts
        self._types = types
        result = _frozen_problem_class()(problem.name, env)
        for fluent in fluents.values():
            result.add_fluent(fluent, default_initial_value=False)
        result.add_actions(actions.values())
        objects = dict(constants)
        result.add_objects(constants.values())
        for o in problem.objects:
            obj = up_model.Object(o.name, self._type(types, o.type), env)
            result.add_object(obj)
            objects[o.name] = obj
        em = env.expression_manager
        for element in problem.init:
            if not isinstance(element, Atom):
                if getattr(getattr(element, "target", None), "name", None) == "total-cost":
                    continue
                raise _UnsupportedError("numeric initial values")
            fluent = fluents[element.predicate]
            result.set_initial_value(fluent(*(objects[a] for a in element.args)), em.TRUE())
        if problem.goal is not None:
            result.add_goal(self._formula(problem.goal, env, fluents, objects, {}))
        if problem.metric is not None:
            target = problem.metric.expression
            if (
                problem.metric.direction != "minimize"
                or getattr(target, "name", "") != "total-cost"
            ):
                raise _UnsupportedError("metrics other than minimize total-cost")
            result.add_quality_metric(
                up_model.metrics.MinimizeActionCosts(
                    {actions[name]: em.Int(cost) for name, cost in costs.items()}, em.Int(0)
                )
            )
        return result

    def _type(self, types: dict[str, Any], name: str) -> Any:
        if name not in types:
            raise _UnsupportedError(f"type {name!r}")
        return types[name]

    def _domain_parts(self, domain: Domain) -> Any:
        import unified_planning.model as up_model

        env = _quiet_environment()
        tm = env.type_manager
        if domain.derived:
            raise _UnsupportedError("derived predicates")
        if any(f.name != "total-cost" for f in domain.functions):
            raise _UnsupportedError("numeric fluents")
        parents = domain.type_parents()
        declared = [t for t in domain.type_names() if t != OBJECT]
        needs_object = any(
            x.type == OBJECT
            for x in (
                *domain.constants,
                *(p for pred in domain.predicates for p in pred.parameters),
                *(p for a in domain.actions for p in a.parameters),
            )
        )
        types: dict[str, Any] = {}
        if needs_object:
            types[OBJECT] = tm.UserType(OBJECT, None)

        def declare(name: str, trail: tuple[str, ...] = ()) -> Any:
            if name in types:
                return types[name]
            if name in trail:
                raise _UnsupportedError("a cycle of types")
            own = [p for p in parents.get(name, ()) if p != name]
            if len(own) > 1:
                raise _UnsupportedError("a type with two parents")
            parent = own[0] if own else OBJECT
            father = (
                None if parent == OBJECT and not needs_object else declare(parent, (*trail, name))
            )
            types[name] = tm.UserType(name, father)
            return types[name]

        for name in declared:
            declare(name)
        self._types = types
        fluents = {}
        for pred in domain.predicates:
            signature = [
                up_model.Parameter(_var(p.name), self._type(types, p.type), env)
                for p in pred.parameters
            ]
            fluents[pred.name] = up_model.Fluent(pred.name, tm.BoolType(), signature, env)
        constants = {
            c.name: up_model.Object(c.name, self._type(types, c.type), env)
            for c in domain.constants
        }
        actions: dict[str, Any] = {}
        costs: dict[str, int] = {}
        for a in domain.actions:
            parameters = {_var(p.name): self._type(types, p.type) for p in a.parameters}
            action = up_model.InstantaneousAction(a.name, parameters, env)
            scope = {p.name: action.parameter(_var(p.name)) for p in a.parameters}
            if a.precondition is not None:
                action.add_precondition(
                    self._formula(a.precondition, env, fluents, constants, scope)
                )
            cost = self._effects(a.effect, action, env, fluents, constants, scope, (), None)
            if cost is not None:
                costs[a.name] = cost
            actions[a.name] = action
        return env, types, fluents, actions, constants, costs

    def _term(self, term: str, objects: dict[str, Any], scope: dict[str, Any]) -> Any:
        if term in scope:
            return scope[term]
        if term in objects:
            return objects[term]
        raise _UnsupportedError(f"term {term!r}")

    def _formula(
        self,
        f: Formula,
        env: Any,
        fluents: dict[str, Any],
        objects: dict[str, Any],
        scope: dict[str, Any],
    ) -> Any:
        import unified_planning.model as up_model

        em = env.expression_manager
        if isinstance(f, Atom):
            args = [self._term(a, objects, scope) for a in f.args]
            if f.predicate == "=":
                return em.Equals(*args)
            return fluents[f.predicate](*args)
        if isinstance(f, Not):
            return em.Not(self._formula(f.arg, env, fluents, objects, scope))
        if isinstance(f, And | Or):
            parts = [self._formula(p, env, fluents, objects, scope) for p in f.parts]
            return em.And(*parts) if isinstance(f, And) else em.Or(*parts)
        if isinstance(f, Imply):
            return em.Implies(
                self._formula(f.condition, env, fluents, objects, scope),
                self._formula(f.consequence, env, fluents, objects, scope),
            )
        if isinstance(f, Exists | Forall):
            inner = dict(scope)
            variables = []
            for v in f.variables:
                variable = up_model.Variable(_var(v.name), self._type(self._types, v.type), env)
                inner[v.name] = variable
                variables.append(variable)
            body = self._formula(f.body, env, fluents, objects, inner)
            return (
                em.Exists(body, *variables)
                if isinstance(f, Exists)
                else em.Forall(body, *variables)
            )
        raise _UnsupportedError(type(f).__name__)

    def _effects(
        self,
        f: Formula | None,
        action: Any,
        env: Any,
        fluents: dict[str, Any],
        objects: dict[str, Any],
        scope: dict[str, Any],
        forall: tuple[Any, ...],
        condition: Any,
    ) -> int | None:
        import unified_planning.model as up_model

        em = env.expression_manager
        if f is None:
            return None
        if isinstance(f, And):
            costs = [
                self._effects(p, action, env, fluents, objects, scope, forall, condition)
                for p in f.parts
            ]
            found = [c for c in costs if c is not None]
            if len(found) > 1:
                raise _UnsupportedError("two cost effects")
            return found[0] if found else None
        if isinstance(f, Atom | Not):
            positive = isinstance(f, Atom)
            atom = f if isinstance(f, Atom) else f.arg
            if not isinstance(atom, Atom) or atom.predicate == "=":
                raise _UnsupportedError("effect")
            target = fluents[atom.predicate](*(self._term(a, objects, scope) for a in atom.args))
            action.add_effect(
                target,
                em.TRUE() if positive else em.FALSE(),
                em.TRUE() if condition is None else condition,
                forall,
            )
            return None
        if isinstance(f, When):
            cond = self._formula(f.condition, env, fluents, objects, scope)
            if condition is not None:
                cond = em.And(condition, cond)
            if self._effects(f.effect, action, env, fluents, objects, scope, forall, cond):
                raise _UnsupportedError("a conditional cost")
            return None
        if isinstance(f, Forall):
            inner = dict(scope)
            variables = list(forall)
            for v in f.variables:
                variable = up_model.Variable(_var(v.name), self._type(self._types, v.type), env)
                inner[v.name] = variable
                variables.append(variable)
            if self._effects(
                f.body, action, env, fluents, objects, inner, tuple(variables), condition
            ):
                raise _UnsupportedError("a cost under forall")
            return None
        if isinstance(f, Increase):
            value = f.value
            if f.target.name != "total-cost" or forall or condition is not None:
                raise _UnsupportedError("numeric effects")
            if not isinstance(value, Number) or not float(value.value).is_integer():
                raise _UnsupportedError("a cost that is not a whole number")
            return int(float(value.value))
        raise _UnsupportedError(type(f).__name__)


def _var(name: str) -> str:
    """Return a PDDL variable's name as unified-planning spells parameters (no '?')."""
    return name.lstrip("?")


def _validate(problem: Any, up_plan: Any) -> str | None:
    """Return None when up_plan is valid for problem, else the validator's reason."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.shortcuts import PlanValidator

    with PlanValidator(problem_kind=problem.kind, plan_kind=up_plan.kind) as validator:
        result = validator.validate(problem, up_plan)
    if result.status == ValidationResultStatus.VALID:
        return None
    reason = getattr(result, "reason", None)
    detail = getattr(result, "inapplicable_action", None)
    text = str(getattr(reason, "name", None) or reason or "invalid")
    if detail is not None:
        text += f" at {detail}"
    return text


def _steps_of(up_plan: Any) -> tuple[PlanStep, ...]:
    """Return the steps of a unified-planning sequential plan (planner-side names)."""
    steps = []
    for instance in up_plan.actions:
        args = []
        for parameter in instance.actual_parameters:
            args.append(parameter.object().name if parameter.is_object_exp() else str(parameter))
        steps.append(PlanStep(instance.action.name, tuple(args)))
    return tuple(steps)


def _up_plan(problem: Any, steps: tuple[PlanStep, ...]) -> Any:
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


def _has_action_costs(problem: Any) -> bool:
    from unified_planning.model.metrics import MinimizeActionCosts

    return any(isinstance(metric, MinimizeActionCosts) for metric in problem.quality_metrics)


def _cost_of(problem: Any, up_plan: Any) -> float | None:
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


# ---------------------------------------------------------------------------------------
# Plan validation on groundsym's trees.


class _TreeValidator:
    """Checks sequential plans against the planner-side trees of a STRIPS/ADL task.

    It follows the semantics of unified-planning's ``SequentialPlanValidator`` for this
    fragment: the initial state is the problem's true atoms (every other atom false);
    a step needs its action's precondition to hold in the state before it; its effects
    (``when`` conditions and ``forall`` ranges evaluated in that state too) delete, then
    add (an atom both deleted and added stays true); after the last step the goal must
    hold. Quantifiers range over the objects and constants of the variable's type and its
    subtypes; ``=`` compares objects. ``total-cost`` increases change no state. Tasks
    outside this fragment (derived predicates, numeric fluents, ``either`` types) are not
    taken: :meth:`supports` says False and the planner validates with unified-planning.
    Built once per domain; a test compares its verdicts with unified-planning's on many
    valid and invalid plans.
    """

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self._actions = {a.name: a for a in domain.actions}
        self._supertypes: dict[str, frozenset[str]] = {
            t: frozenset(domain.supertypes(t)) for t in domain.type_names()
        }
        self.supported = self._check_domain(domain)

    def _check_domain(self, domain: Domain) -> bool:
        if domain.derived:
            return False
        names = [*domain.constants, *(p for a in domain.actions for p in a.parameters)]
        names += [p for pred in domain.predicates for p in pred.parameters]
        if any(n.is_either for n in names):
            return False
        for action in domain.actions:
            if not (_plain_formula(action.precondition) and _plain_effect(action.effect)):
                return False
        return True

    def supports(self, problem: Problem) -> bool:
        """Return True when the domain and problem are in the fragment this validator takes.

        Numeric initial values are allowed: in this fragment a function can only be read
        by a ``total-cost`` increase, which changes no state.
        """
        return (
            self.supported
            and not any(o.is_either for o in problem.objects)
            and _plain_formula(problem.goal)
        )

    def validate(self, problem: Problem, steps: tuple[PlanStep, ...]) -> str | None:
        """Return None when the steps are a valid plan for problem, else the reason."""
        failure = self.failure(problem, steps)
        return None if failure is None else failure[1]

    def failure(self, problem: Problem, steps: tuple[PlanStep, ...]) -> tuple[int, str] | None:
        """Return None for a valid plan, else (the failing step's number, the reason).

        The number is len(steps) + 1 when every step applies but the goal is false.
        """
        types: dict[str, str] = {c.name: c.type for c in self.domain.constants}
        types.update((o.name, o.type) for o in problem.objects)
        check = _Evaluation(self, types)
        state = {(a.predicate, a.args) for a in problem.init if isinstance(a, Atom)}
        for number, step in enumerate(steps, start=1):
            action = self._actions.get(step.action)
            if action is None:
                return number, f"step {number} {step} names an unknown action"
            if len(step.args) != len(action.parameters):
                return number, (
                    f"step {number} {step} has {len(step.args)} arguments; "
                    f"{action.name} takes {len(action.parameters)}"
                )
            binding: dict[str, str] = {}
            for parameter, arg in zip(action.parameters, step.args, strict=True):
                if arg not in types:
                    return number, f"step {number} {step} names an unknown object {arg!r}"
                if parameter.type not in self._supertypes.get(types[arg], ()):
                    return number, f"step {number} {step}: {arg} is not of type {parameter.type}"
                binding[parameter.name] = arg
            if action.precondition is not None and not check.holds(
                action.precondition, state, binding
            ):
                return number, f"step {number} {step} is not applicable (its precondition is false)"
            adds: set[tuple[str, tuple[str, ...]]] = set()
            deletes: set[tuple[str, tuple[str, ...]]] = set()
            check.effects(action.effect, state, binding, adds, deletes)
            state = (state - deletes) | adds
        if problem.goal is not None and not check.holds(problem.goal, state, {}):
            return len(steps) + 1, "the goal is false after the last step"
        return None


def _plain_formula(f: Formula | None) -> bool:
    """Return True when f uses only atoms, =, not, and, or, imply, exists and forall."""
    if f is None or isinstance(f, Atom):
        return True
    if isinstance(f, Not):
        return _plain_formula(f.arg)
    if isinstance(f, And | Or):
        return all(_plain_formula(p) for p in f.parts)
    if isinstance(f, Imply):
        return _plain_formula(f.condition) and _plain_formula(f.consequence)
    if isinstance(f, Exists | Forall):
        return not any(v.is_either for v in f.variables) and _plain_formula(f.body)
    return False


def _plain_effect(f: Formula | None) -> bool:
    """Return True when f is made of literals, when, forall and total-cost increases."""
    if f is None:
        return True
    if isinstance(f, Atom):
        return f.predicate != "="
    if isinstance(f, Not):
        return isinstance(f.arg, Atom) and f.arg.predicate != "="
    if isinstance(f, And):
        return all(_plain_effect(p) for p in f.parts)
    if isinstance(f, When):
        return _plain_formula(f.condition) and _plain_effect(f.effect)
    if isinstance(f, Forall):
        return not any(v.is_either for v in f.variables) and _plain_effect(f.body)
    if isinstance(f, Increase):
        return f.target.name == "total-cost"
    return False


class _Evaluation:
    """Formulas and effects of one problem evaluated over sets of true ground atoms."""

    def __init__(self, validator: _TreeValidator, types: dict[str, str]) -> None:
        self._validator = validator
        self._types = types
        self._members: dict[str, tuple[str, ...]] = {}

    def members(self, type_name: str) -> tuple[str, ...]:
        """Return the objects of type_name or one of its subtypes."""
        found = self._members.get(type_name)
        if found is None:
            supertypes = self._validator._supertypes
            found = tuple(
                name
                for name, own in self._types.items()
                if type_name in supertypes.get(own, (own, OBJECT))
            )
            self._members[type_name] = found
        return found

    def _bindings(
        self, variables: tuple[Any, ...], binding: dict[str, str]
    ) -> list[dict[str, str]]:
        out = [binding]
        for v in variables:
            out = [{**b, v.name: o} for b in out for o in self.members(v.type)]
        return out

    def holds(self, f: Formula, state: set[Any], binding: dict[str, str]) -> bool:
        """Return the truth of f in state under binding (variable -> object)."""
        if isinstance(f, Atom):
            args = tuple(binding.get(a, a) for a in f.args)
            if f.predicate == "=":
                return args[0] == args[1]
            return (f.predicate, args) in state
        if isinstance(f, Not):
            return not self.holds(f.arg, state, binding)
        if isinstance(f, And):
            return all(self.holds(p, state, binding) for p in f.parts)
        if isinstance(f, Or):
            return any(self.holds(p, state, binding) for p in f.parts)
        if isinstance(f, Imply):
            return not self.holds(f.condition, state, binding) or self.holds(
                f.consequence, state, binding
            )
        if isinstance(f, Exists):
            return any(self.holds(f.body, state, b) for b in self._bindings(f.variables, binding))
        if isinstance(f, Forall):
            return all(self.holds(f.body, state, b) for b in self._bindings(f.variables, binding))
        raise PlanningError(f"cannot evaluate {type(f).__name__} in a plan check")

    def effects(
        self,
        f: Formula | None,
        state: set[Any],
        binding: dict[str, str],
        adds: set[Any],
        deletes: set[Any],
    ) -> None:
        """Collect the atoms f adds and deletes in state (conditions read in state)."""
        if f is None or isinstance(f, Increase):
            return
        if isinstance(f, Atom):
            adds.add((f.predicate, tuple(binding.get(a, a) for a in f.args)))
        elif isinstance(f, Not):
            atom = f.arg
            assert isinstance(atom, Atom)
            deletes.add((atom.predicate, tuple(binding.get(a, a) for a in atom.args)))
        elif isinstance(f, And):
            for part in f.parts:
                self.effects(part, state, binding, adds, deletes)
        elif isinstance(f, When):
            if self.holds(f.condition, state, binding):
                self.effects(f.effect, state, binding, adds, deletes)
        elif isinstance(f, Forall):
            for b in self._bindings(f.variables, binding):
                self.effects(f.body, state, b, adds, deletes)
        else:
            raise PlanningError(f"cannot apply {type(f).__name__} in a plan check")


# ---------------------------------------------------------------------------------------
# The warm translator: Fast Downward's translator in a process of its own.


#: The translator process's program: it imports only Fast Downward's translator (not
#: groundsym, numpy or unified-planning), so it starts in a few tens of milliseconds. It
#: serves one JSON request a line on stdin and answers on a copy of stdout; the translator's
#: own printing goes to a buffer and anything else written to stdout to /dev/null.
_TRANSLATOR_PROGRAM: Final = """
import contextlib, io, json, os, sys
channel = os.fdopen(os.dup(1), "w", encoding="utf-8")
os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
from fast_downward.translate import normalize, pddl_parser, options
from fast_downward.translate.main import pddl_to_sas
from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions
options.set_options(["domain.pddl", "problem.pddl"])
channel.write(json.dumps({"ready": True}) + "\\n")
channel.flush()
for line in sys.stdin:
    request = json.loads(line)
    log = io.StringIO()
    try:
        with contextlib.redirect_stdout(log):
            domain = lisp_parser.parse_nested_list(io.StringIO(request["domain"]))
            problem = lisp_parser.parse_nested_list(io.StringIO(request["problem"]))
            task = parsing_functions.parse_task(domain, problem)
            normalize.normalize(task)
            sas_task = pddl_to_sas(task)
        sas = io.StringIO()
        sas_task.output(sas)
        answer = {"ok": True, "sas": sas.getvalue()}
    except pddl_parser.ParseError as exc:
        answer = {"ok": False, "code": 31, "message": str(exc)}
    except (Exception, SystemExit) as exc:  # the translator exits on some bad input
        answer = {"ok": False, "code": 30, "message": str(exc) or type(exc).__name__}
    channel.write(json.dumps(answer) + "\\n")
    channel.flush()
"""


class _Translator:
    """A warm Fast Downward translator process: text in, SAS+ task out, within a deadline."""

    def __init__(self) -> None:
        self._process: subprocess.Popen[bytes] | None = None
        self._buffer = b""
        self._pending = False  # a task was sent and its answer not read yet

    def _start(self, deadline: float) -> subprocess.Popen[bytes]:
        process = subprocess.Popen(
            [sys.executable, "-c", _TRANSLATOR_PROGRAM],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        self._process, self._buffer = process, b""
        self._read_line(deadline)  # the ready line
        return process

    def _read_line(self, deadline: float) -> dict[str, Any]:
        process = self._process
        assert process is not None and process.stdout is not None
        descriptor = process.stdout.fileno()
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                self.close()
                raise TimeoutError
            ready, _, _ = select.select([descriptor], [], [], left)
            if not ready:
                continue
            chunk = os.read(descriptor, 1 << 20)
            if not chunk:
                self.close()
                raise PlanningError("Fast Downward's translator process ended unexpectedly")
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        answer: dict[str, Any] = json.loads(line)
        return answer

    def translate(self, domain_text: str, problem_text: str, deadline: float) -> dict[str, Any]:
        """Return the translator's answer ({"ok", "sas"|"code","message"}); TimeoutError if late."""
        self.send(domain_text, problem_text, deadline)
        return self.receive(deadline)

    def send(self, domain_text: str, problem_text: str, deadline: float) -> None:
        """Hand the translator a task (starting it if needed); the answer comes by receive()."""
        if self._pending:  # an earlier call was interrupted: its answer would come first
            self.close()
        process = self._process
        if process is None or process.poll() is not None:
            process = self._start(deadline)
        assert process.stdin is not None
        request = json.dumps({"domain": domain_text, "problem": problem_text}) + "\n"
        try:
            process.stdin.write(request.encode("utf-8"))
            process.stdin.flush()
        except BrokenPipeError:
            self.close()
            raise PlanningError("Fast Downward's translator process ended unexpectedly") from None
        self._pending = True

    def receive(self, deadline: float) -> dict[str, Any]:
        """Return the answer to the task last sent; TimeoutError (process stopped) if late."""
        try:
            answer = self._read_line(deadline)
        except BaseException:
            self.close()
            raise
        self._pending = False
        return answer

    def close(self) -> None:
        """Stop the translator process, if one runs."""
        process, self._process = self._process, None
        self._pending = False
        if process is None:
            return
        with contextlib.suppress(OSError):
            if process.stdin is not None:
                process.stdin.close()
        if process.poll() is None:
            process.kill()
        process.wait()
        if process.stdout is not None:
            process.stdout.close()


@functools.cache
def _package_folder() -> Path:
    """Return up-fast-downward's folder, found without importing it.

    Importing the package imports unified-planning's engines (and through them scipy),
    seconds on a loaded machine, for nothing but a path.
    """
    import importlib.util

    spec = importlib.util.find_spec("up_fast_downward")
    folders = None if spec is None else spec.submodule_search_locations
    if not folders:
        raise PlanningError("up-fast-downward is not installed; install it to plan")
    return Path(next(iter(folders)))


def search_binary() -> Path:
    """Return the path of Fast Downward's search binary shipped with up-fast-downward."""
    base = _package_folder() / "downward" / "builds" / "release" / "bin"
    binary = base / ("downward.exe" if os.name == "nt" else "downward")
    if not binary.exists():
        raise PlanningError(
            f"Fast Downward's search binary is missing (expected {binary}); "
            "reinstall up-fast-downward"
        )
    return binary


def driver_script() -> Path:
    """Return the path of Fast Downward's own driver script (fast-downward.py)."""
    return _package_folder() / "downward" / "fast-downward.py"


def _run_search(command: list[str], sas: str, folder: str, limit: float) -> tuple[int, str]:
    """Return (exit code, output) of the search binary on sas within limit seconds.

    The wall-clock limit is the pipe's timeout; the CPU limit (what Fast Downward's driver
    sets) is applied to the running child with prlimit, since a preexec_fn would make
    Python fork the whole planner process instead of spawning the binary.
    """
    process = subprocess.Popen(
        command,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        cwd=folder,
        start_new_session=True,
    )
    try:
        import resource

        seconds = max(1, math.ceil(limit))
        with contextlib.suppress(OSError, ValueError):
            resource.prlimit(process.pid, resource.RLIMIT_CPU, (seconds, seconds + 1))
    except (ImportError, AttributeError):  # no prlimit on this platform: wall clock only
        pass
    try:
        output, _ = process.communicate(sas.encode("utf-8"), timeout=limit)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise TimeoutError from None
    except BaseException:  # interrupted: the search runs in its own session, so stop it here
        process.kill()
        process.communicate()
        raise
    return process.returncode, output.decode("utf-8", "replace")


_COST_LINE = re.compile(r";\s*cost\s*=\s*([0-9.eE+-]+)\s*\((\w+) cost\)")


# ---------------------------------------------------------------------------------------
# The planner.


class Planner:
    """A reusable Fast Downward planner; keep one for replanning (see the module docstring).

    ``optimal`` asks for an optimal plan (A* with LM-cut; plan length unless the task
    has action costs); ``timeout`` (s) bounds each call, translation and search
    together; ``backend`` is ``"direct"`` (default) or ``"unified-planning"``;
    ``validate`` checks every plan (on by default), with ``validator`` ``"groundsym"``
    (default: unified-planning's semantics on the trees, where the task is STRIPS/ADL)
    or ``"unified-planning"`` (its PlanValidator on every plan).
    """

    def __init__(
        self,
        *,
        optimal: bool = False,
        timeout: float = 30.0,
        backend: Backend = "direct",
        validate: bool = True,
        validator: Validator = "groundsym",
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        if validator not in VALIDATORS:
            raise ValueError(f"validator must be one of {', '.join(VALIDATORS)}, got {validator!r}")
        if not isinstance(timeout, int | float) or not math.isfinite(timeout) or timeout <= 0:
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        self.optimal = optimal
        self.timeout = float(timeout)
        self.backend: Backend = backend
        self.validate = validate
        self.validator: Validator = validator
        self._tree_validator: _TreeValidator | None = None
        self._reader: _Reader | None = None
        self._compiler: _Compiler | None = None
        self._trees: tuple[Domain, Problem] | None = None
        self._translator: _Translator | None = None

    @property
    def engine(self) -> str:
        """Return the name of the engine this planner runs."""
        name = "fast-downward-opt" if self.optimal else "fast-downward"
        return name if self.backend == "unified-planning" else f"{name} (direct)"

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the warm translator process, if any."""
        if self._translator is not None:
            self._translator.close()
            self._translator = None

    def unified_planning_problem(self, domain: Domain, problem: Problem) -> tuple[Any, NameMap]:
        """Return (unified-planning's problem, name map) for a domain and problem.

        The problem speaks the planner-side names (``NameMap`` maps them back); it is the
        task this planner validates against, built from the trees with the domain's part
        kept between calls, so a simulator for monitoring costs no parsing.
        """
        from groundsym.pddl import for_planner

        task = for_planner(domain, problem)
        self._trees = (
            None if task.domain is None or task.problem is None else (task.domain, task.problem)
        )
        try:
            up_problem = self._read(task.domain_text, task.problem_text)
        except _ReadError as exc:
            raise PlanningError(_read_message(exc)) from None
        finally:
            self._trees = None
        return up_problem, task.names

    def warm_up(self) -> None:
        """Start what the backend keeps between calls (the translator process, the reader)."""
        self._reader = self._reader or _Reader()
        if self.backend == "direct":
            self._translator = self._translator or _Translator()
            if self._translator._process is None:
                self._translator._start(time.monotonic() + max(self.timeout, 10.0))

    def solve(
        self, domain: Domain, problem: Problem, *, timeout: float | None = None
    ) -> PlanResult:
        """Return the result of planning for a parsed domain and problem (original names)."""
        start = time.monotonic()
        limit = self._limit(timeout)
        domain_text, problem_text, rename, warnings, trees = _planner_task(domain, problem)
        result = self._run(domain_text, problem_text, start, limit, trees)
        return _replace(
            result,
            steps=tuple(rename(step) for step in result.steps),
            warnings=warnings + result.warnings,
        )

    def solve_text(
        self, domain_text: str, problem_text: str, *, timeout: float | None = None
    ) -> PlanResult:
        """Return the result of planning for PDDL texts that unified-planning can read."""
        return self._run(domain_text, problem_text, time.monotonic(), self._limit(timeout))

    def _limit(self, timeout: float | None) -> float:
        if timeout is None:
            return self.timeout
        if not isinstance(timeout, int | float) or not math.isfinite(timeout) or timeout <= 0:
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        return float(timeout)

    def _run(
        self,
        domain_text: str,
        problem_text: str,
        start: float,
        limit: float,
        trees: tuple[Domain, Problem] | None = None,
    ) -> PlanResult:
        self._trees = trees
        deadline = start + limit
        try:
            if self.backend == "direct":
                result = self._solve_direct(domain_text, problem_text, deadline, limit)
            else:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                result = self._solve_up(domain_text, problem_text, left, limit)
        except TimeoutError:
            result = PlanResult("timeout", message=_timeout_message(limit), engine=self.engine)
        return _replace(result, seconds=time.monotonic() - start)

    # -- unified-planning's OneshotPlanner ------------------------------------------------

    def _read(self, domain_text: str, problem_text: str) -> Any:
        trees = self._trees
        if trees is None:
            try:
                trees = (
                    parse_domain(domain_text, check=False),
                    parse_problem(problem_text, check=False),
                )
            except InputError:
                trees = None
        if trees is not None:
            self._compiler = self._compiler or _Compiler()
            try:
                return self._compiler.problem(*trees)
            except Exception:  # unified-planning's reader is the sound fallback
                pass
        self._reader = self._reader or _Reader()
        try:
            return self._reader.read(domain_text, problem_text)
        except Exception as exc:  # the reader raises many kinds of exception
            raise _ReadError(str(exc).strip() or type(exc).__name__) from exc

    def _checker(self, domain_text: str, problem_text: str) -> tuple[Any, Problem] | None:
        """Return (tree validator, planner-side problem) when groundsym's validator applies."""
        if self.validator != "groundsym":
            return None
        trees = self._trees
        if trees is None:
            try:
                trees = (
                    parse_domain(domain_text, check=False),
                    parse_problem(problem_text, check=False),
                )
            except InputError:
                return None
            self._trees = trees
        domain, problem = trees
        kept = self._tree_validator
        if kept is None or (kept.domain is not domain and kept.domain != domain):
            kept = self._tree_validator = _TreeValidator(domain)
        return (kept, problem) if kept.supports(problem) else None

    def _solve_up(
        self, domain_text: str, problem_text: str, left: float, limit: float
    ) -> PlanResult:
        from unified_planning.engines import PlanGenerationResultStatus as Up
        from unified_planning.shortcuts import MinimizeSequentialPlanLength, OneshotPlanner

        try:
            problem = self._read(domain_text, problem_text)
        except _ReadError as exc:
            return PlanResult("error", message=_read_message(exc), engine=self.engine)
        seconds = max(1, math.ceil(left))
        if self.optimal:
            if not problem.quality_metrics:
                problem.add_quality_metric(MinimizeSequentialPlanLength())
                if hasattr(problem, "_kept_kind"):
                    problem._kept_kind = None  # the metric changes the kind
            planner = OneshotPlanner(name="fast-downward-opt")
            # The optimal engine takes no parameters; its driver still honours the limit.
            planner._fd_search_time_limit = f"{seconds}s"
        else:
            planner = OneshotPlanner(
                name="fast-downward", params={"fast_downward_search_time_limit": f"{seconds}s"}
            )
        if hasattr(planner, "_plan_from_str"):
            planner._plan_from_str = _read_up_plan  # no PDDL grammar built for plan lines
        with planner, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            answer = planner.solve(problem, timeout=left)
        said = tuple(f"unified-planning: {w.message}" for w in caught)
        status = answer.status
        if status in (Up.SOLVED_SATISFICING, Up.SOLVED_OPTIMALLY):
            steps = _steps_of(answer.plan)
            if self.validate:
                checker = self._checker(domain_text, problem_text)
                if checker is not None:
                    reason = checker[0].validate(checker[1], steps)
                else:
                    reason = _validate(problem, answer.plan)
                if reason is not None:
                    message = _invalid_message(reason, checker is not None)
                    return PlanResult("error", message=message, engine=self.engine)
            return PlanResult(
                "solved",
                steps,
                message=f"found a plan of {len(steps)} steps",
                optimal=status == Up.SOLVED_OPTIMALLY,
                cost=_cost_of(problem, answer.plan),
                unit_cost=not _has_action_costs(problem),
                engine=self.engine,
                warnings=said,
            )
        if status == Up.UNSOLVABLE_PROVEN:
            return PlanResult("unsolvable", message=_UNSOLVABLE, engine=self.engine)
        if status == Up.UNSOLVABLE_INCOMPLETELY:
            return PlanResult("unsolvable", message=_INCOMPLETE, engine=self.engine)
        if status == Up.TIMEOUT:
            return PlanResult("timeout", message=_timeout_message(limit), engine=self.engine)
        log = "".join(str(m.message) for m in answer.log_messages or ())
        if status == Up.MEMOUT:
            return PlanResult("error", message=_MEMOUT, engine=self.engine)
        if status == Up.UNSUPPORTED_PROBLEM:
            return PlanResult("error", message=self._unsupported(log), engine=self.engine)
        return PlanResult("error", message=_crash_message(status.name, log), engine=self.engine)

    # -- the warm translator and the search binary ---------------------------------------

    def _solve_direct(
        self, domain_text: str, problem_text: str, deadline: float, limit: float
    ) -> PlanResult:
        self._translator = self._translator or _Translator()
        self._translator.send(domain_text, problem_text, deadline)
        # The validator gets ready while the translator works on the task: groundsym's
        # (on the trees), or unified-planning's task read for its PlanValidator.
        problem: Any = None
        read_error: _ReadError | None = None
        checker = self._checker(domain_text, problem_text) if self.validate else None
        if self.validate and checker is None:
            try:
                problem = self._read(domain_text, problem_text)
            except _ReadError as exc:
                read_error = exc
        answer = self._translator.receive(deadline)
        if not answer["ok"]:
            lines = str(answer.get("message", "")).splitlines()
            message = "; ".join(line.strip(" \t->") for line in lines if line.strip(" \t->"))
            return PlanResult(
                "error",
                message=f"Fast Downward's translator rejected the task: {message}",
                engine=self.engine,
            )
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        search = OPTIMAL_SEARCH if self.optimal else SATISFICING_SEARCH
        with tempfile.TemporaryDirectory(prefix="groundsym-plan-") as folder:
            plan_file = Path(folder) / "plan"
            command = [str(search_binary()), "--search", search, "--internal-plan-file", "plan"]
            code, log = _run_search(command, answer["sas"], folder, left)
            plan_text = plan_file.read_text(encoding="utf-8") if plan_file.exists() else None
        if code in _FD_SOLVED and plan_text is not None:
            steps = read_plan(plan_text)
            match = _COST_LINE.search(plan_text)
            cost = float(match.group(1)) if match else float(len(steps))
            unit = match.group(2) == "unit" if match else True
            if checker is not None:
                reason = checker[0].validate(checker[1], steps)
                if reason is not None:
                    message = _invalid_message(reason, True)
                    return PlanResult("error", message=message, engine=self.engine)
            elif self.validate:
                if read_error is not None:
                    return PlanResult(
                        "error", message=_read_message(read_error), engine=self.engine
                    )
                reason = _validate(problem, _up_plan(problem, steps))
                if reason is not None:
                    message = _invalid_message(reason, False)
                    return PlanResult("error", message=message, engine=self.engine)
            return PlanResult(
                "solved",
                steps,
                message=f"found a plan of {len(steps)} steps",
                optimal=self.optimal,
                cost=cost,
                unit_cost=unit,
                engine=self.engine,
            )
        if code in _FD_UNSOLVABLE:
            return PlanResult("unsolvable", message=_UNSOLVABLE, engine=self.engine)
        if code in _FD_INCOMPLETE:
            message = _UNSOLVABLE if self.optimal else _INCOMPLETE
            return PlanResult("unsolvable", message=message, engine=self.engine)
        if code in _FD_OUT_OF_TIME or code == -24:  # -24: killed by SIGXCPU
            return PlanResult("timeout", message=_timeout_message(limit), engine=self.engine)
        if code in _FD_OUT_OF_MEMORY:
            return PlanResult("error", message=_MEMOUT, engine=self.engine)
        if code == _FD_UNSUPPORTED:
            return PlanResult("error", message=self._unsupported(log), engine=self.engine)
        return PlanResult(
            "error", message=_crash_message(f"exit code {code}", log), engine=self.engine
        )

    def _unsupported(self, log: str) -> str:
        """Return the message for a task the chosen search cannot take."""
        said = [line.strip() for line in log.splitlines() if "not support" in line]
        reason = f" ({said[0].rstrip('!.')})" if said else ""
        if self.optimal:
            return (
                f"Fast Downward's optimal search (A* with LM-cut) cannot take this task{reason}; "
                "plan without --optimal"
            )
        return f"Fast Downward's search cannot take this task{reason}; simplify the domain"


class _ReadError(Exception):
    """unified-planning's reader could not read the planner-side task."""


_UNSOLVABLE = "the problem has no plan: Fast Downward proved the goal unreachable"
_INCOMPLETE = (
    "the problem has no plan: Fast Downward searched every reachable state it considers "
    "without reaching the goal (use --optimal for a complete search)"
)
_MEMOUT = "Fast Downward ran out of memory; simplify the problem or give it more memory"


def _timeout_message(limit: float) -> str:
    return f"no plan within the time limit of {limit:g} s; raise --timeout or simplify the problem"


def _read_message(exc: Exception) -> str:
    return f"unified-planning cannot read the task: {exc}"


def _invalid_message(reason: str, ours: bool) -> str:
    who = "groundsym's" if ours else "unified-planning's"
    return f"Fast Downward returned a plan that {who} validator rejects ({reason})"


def _crash_message(what: str, log: str) -> str:
    lines = [line for line in log.strip().splitlines() if line.strip()]
    tail = "; ".join(lines[-3:]) if lines else "no output"
    return f"Fast Downward failed ({what}): {tail}"


def _replace(result: PlanResult, **changes: Any) -> PlanResult:
    import dataclasses

    return dataclasses.replace(result, **changes)


def plan(
    domain: Domain,
    problem: Problem,
    *,
    optimal: bool = False,
    timeout: float = 30.0,
    backend: Backend = "direct",
) -> PlanResult:
    """Return the result of planning once for a parsed domain and problem (original names)."""
    with Planner(optimal=optimal, timeout=timeout, backend=backend) as planner:
        return planner.solve(domain, problem)


def plan_text(
    domain_text: str,
    problem_text: str,
    *,
    optimal: bool = False,
    timeout: float = 30.0,
    backend: Backend = "direct",
) -> PlanResult:
    """Return the result of planning once for PDDL texts unified-planning can read."""
    with Planner(optimal=optimal, timeout=timeout, backend=backend) as planner:
        return planner.solve_text(domain_text, problem_text)
