"""The plan's expected states by unified-planning: :func:`up_model` and :class:`UPActionModel`.

The monitor's :class:`~executive.execution.monitor.ActionModel` progresses a believed state
through a plan's steps; here unified-planning's ``SequentialSimulator`` does it, on the
same task (``groundsym.pddl.for_planner``) the planner got.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from groundsym.pddl.plan import Fact, PlanStep

from .monitor import ActionModel


def up_model(domain: Any, problem: Any) -> ActionModel:
    """Return the state progression of a groundsym domain and problem (via for_planner)."""
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import get_environment

    from groundsym.pddl import for_planner

    get_environment().credits_stream = None
    task = for_planner(domain, problem)
    up_problem = PDDLReader().parse_problem_string(task.domain_text, task.problem_text)
    names = task.names

    def back(kind: str, name: str) -> str:
        method = getattr(names, kind, None)
        if method is None:
            return name
        return str(method(name))

    actions = {back("action", a.name): a.name for a in up_problem.actions}
    predicates = {back("predicate", f.name): f.name for f in up_problem.fluents}
    objects = {back("object", o.name): o.name for o in up_problem.all_objects}
    return UPActionModel(up_problem, actions=actions, predicates=predicates, objects=objects)


class UPActionModel:
    """A state progression by unified-planning's SequentialSimulator.

    ``problem`` is a unified-planning problem; ``actions``, ``predicates`` and ``objects``
    map original names to the planner's where they differ (unified-planning refuses an
    action and a predicate of the same name, say).
    """

    def __init__(
        self,
        problem: Any,
        *,
        actions: Mapping[str, str] | None = None,
        predicates: Mapping[str, str] | None = None,
        objects: Mapping[str, str] | None = None,
    ) -> None:
        from unified_planning.model import UPState
        from unified_planning.shortcuts import TRUE, SequentialSimulator

        self._problem = problem
        self._actions = dict(actions or {})
        self._objects = dict(objects or {})
        self._actions_back = {v: k for k, v in self._actions.items()}
        self._predicates_back = {v: k for k, v in (predicates or {}).items()}
        self._objects_back = {v: k for k, v in self._objects.items()}
        self._state_cls = UPState
        self._true = TRUE()
        self._simulator = SequentialSimulator(problem=problem)
        self._fluents = list(problem.initial_values)
        self._fact_of = {exp: self._fact(exp) for exp in self._fluents}
        self._exp_of = {fact: exp for exp, fact in self._fact_of.items()}

    def _fact(self, exp: Any) -> Fact:
        name = exp.fluent().name
        head = self._predicates_back.get(name, name)
        args = tuple(self._objects_back.get(a.object().name, a.object().name) for a in exp.args)
        return (head, *args)

    def _state(self, state: frozenset[Fact]) -> Any:
        from unified_planning.shortcuts import FALSE

        false = FALSE()
        values = {
            exp: (self._true if fact in state else false) for fact, exp in self._exp_of.items()
        }
        return self._state_cls(values, self._problem)

    def _instance(self, step: PlanStep) -> tuple[Any, tuple[Any, ...]]:
        from groundsym.errors import UnknownNameError

        try:
            action = self._problem.action(self._actions.get(step.action, step.action))
        except Exception:
            known = [self._actions_back.get(a.name, a.name) for a in self._problem.actions]
            raise UnknownNameError("action", step.action, known) from None
        names = [self._objects.get(a, a) for a in step.args]
        unknown = [
            a for a, n in zip(step.args, names, strict=True) if not self._problem.has_object(n)
        ]
        if unknown:
            known = [self._objects_back.get(o.name, o.name) for o in self._problem.all_objects]
            raise UnknownNameError("object", unknown[0], known)
        objects = tuple(self._problem.object(n) for n in names)
        return action, objects

    def unsatisfied(
        self, state: frozenset[Fact], step: PlanStep
    ) -> tuple[frozenset[Fact], frozenset[Fact]]:
        """Return (positive preconditions that fail, negative preconditions that fail)."""
        action, objects = self._instance(step)
        up_state = self._state(state)
        if self._simulator.is_applicable(up_state, action, objects):
            return frozenset(), frozenset()
        conditions, _ = self._simulator.get_unsatisfied_conditions(up_state, action, objects)
        missing: set[Fact] = set()
        unexpected: set[Fact] = set()
        for condition in conditions:
            for positive, exp in _literals(condition):
                fact = self._fact_of.get(exp)
                if fact is None:
                    continue
                holds = fact in state
                if positive and not holds:
                    missing.add(fact)
                elif not positive and holds:
                    unexpected.add(fact)
        return frozenset(missing), frozenset(unexpected)

    def apply(self, state: frozenset[Fact], step: PlanStep) -> frozenset[Fact]:
        """Return the state after the step (its preconditions are not checked)."""
        action, objects = self._instance(step)
        up_state = self._state(state)
        after = self._simulator.apply_unsafe(up_state, action, objects)
        return frozenset(
            fact for exp, fact in self._fact_of.items() if after.get_value(exp).is_true()
        )


def _literals(condition: Any) -> list[tuple[bool, Any]]:
    """Return the (positive, fluent expression) literals inside a condition (and/not of fluents)."""
    if condition.is_fluent_exp():
        return [(True, condition)]
    if condition.is_not():
        inner = condition.arg(0)
        if inner.is_fluent_exp():
            return [(False, inner)]
        return []
    if condition.is_and():
        out: list[tuple[bool, Any]] = []
        for arg in condition.args:
            out.extend(_literals(arg))
        return out
    return []
