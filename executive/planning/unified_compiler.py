"""unified-planning's problem built straight from groundsym's planner-side trees.

The domain's types, fluents and actions are built once per domain and shared by the
problems made for it (nothing here modifies them afterwards); the result is the problem
unified-planning's PDDL reader makes of the same task (a test holds the two equal). What
the compiler does not cover (numeric fluents other than ``total-cost``, say) raises
:class:`UnsupportedError`, and the caller reads the text with the reader instead.
unified-planning is imported when a problem is first built.
"""

from __future__ import annotations

import functools
from typing import Any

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
    Not,
    Number,
    Or,
    Problem,
    When,
)


@functools.cache
def _frozen_problem_class() -> Any:
    """Return a unified-planning Problem class whose ``kind`` is computed once.

    unified-planning recomputes a problem's kind (a walk over every expression) each time
    it is asked, about a dozen times per solve and validation. The problems built here are
    not changed once planning starts but for a plan-length metric added for an optimal
    search, which computes the kind afresh.
    """
    import unified_planning.model as up_model

    class FrozenKindProblem(up_model.Problem):
        _kept_kind: Any = None

        @property
        def kind(self) -> Any:
            if self._kept_kind is None:
                self._kept_kind = super().kind
            return self._kept_kind.clone()  # callers may change the kind they are given

        def add_quality_metric(self, metric: Any) -> None:
            super().add_quality_metric(metric)
            self._kept_kind = None  # the metric changes the kind

    return FrozenKindProblem


class UnsupportedError(Exception):
    """The tree uses something the direct compiler leaves to unified-planning's reader."""


class Compiler:
    """Builds unified-planning's problem straight from groundsym's trees (no text parsing)."""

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
                raise UnsupportedError("numeric initial values")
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
                raise UnsupportedError("metrics other than minimize total-cost")
            result.add_quality_metric(
                up_model.metrics.MinimizeActionCosts(
                    {actions[name]: em.Int(cost) for name, cost in costs.items()}, em.Int(0)
                )
            )
        return result

    def _type(self, types: dict[str, Any], name: str) -> Any:
        if name not in types:
            raise UnsupportedError(f"type {name!r}")
        return types[name]

    def _domain_parts(self, domain: Domain) -> Any:
        import unified_planning.model as up_model

        env = quiet_environment()
        tm = env.type_manager
        if domain.derived:
            raise UnsupportedError("derived predicates")
        if any(f.name != "total-cost" for f in domain.functions):
            raise UnsupportedError("numeric fluents")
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
                raise UnsupportedError("a cycle of types")
            own = [p for p in parents.get(name, ()) if p != name]
            if len(own) > 1:
                raise UnsupportedError("a type with two parents")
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
        raise UnsupportedError(f"term {term!r}")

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
        raise UnsupportedError(type(f).__name__)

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
                raise UnsupportedError("two cost effects")
            return found[0] if found else None
        if isinstance(f, Atom | Not):
            positive = isinstance(f, Atom)
            atom = f if isinstance(f, Atom) else f.arg
            if not isinstance(atom, Atom) or atom.predicate == "=":
                raise UnsupportedError("effect")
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
                raise UnsupportedError("a conditional cost")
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
                raise UnsupportedError("a cost under forall")
            return None
        if isinstance(f, Increase):
            value = f.value
            if f.target.name != "total-cost" or forall or condition is not None:
                raise UnsupportedError("numeric effects")
            if not isinstance(value, Number) or not float(value.value).is_integer():
                raise UnsupportedError("a cost that is not a whole number")
            return int(float(value.value))
        raise UnsupportedError(type(f).__name__)


def _var(name: str) -> str:
    """Return a PDDL variable's name as unified-planning spells parameters (no '?')."""
    return name.lstrip("?")


def quiet_environment() -> Any:
    """Return unified-planning's environment with its credits banner switched off."""
    from unified_planning.shortcuts import get_environment

    environment = get_environment()
    environment.credits_stream = None
    return environment
