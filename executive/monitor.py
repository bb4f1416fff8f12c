"""Plan monitoring: the state a plan expects against the state the robot believes.

The expected state comes from progressing the believed state through the plan's
actions (unified-planning's ``SequentialSimulator`` behind :class:`UPActionModel`);
the believed state comes from the world memory, which perception keeps up to date
(observations → ``at`` facts by region membership). A monitor returns evidence, not a
bool: a :class:`Discrepancy` naming the step and the facts that are missing and
unexpected, which the replanner and the episode log use. The look-ahead runs the rest
of the plan from the believed state, so a displaced object is noticed before the robot
reaches for it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from groundsym.pddl.plan import Fact, PlanStep, fact_text
from groundsym.region import Symbols
from groundsym.world import Perception

#: A goal literal: a fact and whether it must hold (True) or must not (False).
Goal = tuple[Fact, bool]

#: The predicates perception and proprioception can tell (compared after every step).
OBSERVABLE = frozenset({"at", "holding", "handempty", "open"})


@dataclass(frozen=True, slots=True)
class Discrepancy:
    """Evidence that the world is not what the plan expects.

    ``step`` is the index (0-based, in the plan) of the step after which (kind
    "effect", "failure") or before which ("look-ahead", "precondition") the mismatch
    was found; ``missing`` are facts the plan expects that the robot does not believe,
    ``unexpected`` facts it believes that the plan does not expect (negative
    preconditions that hold appear in ``unexpected``).
    """

    step: int
    kind: str
    missing: frozenset[Fact] = frozenset()
    unexpected: frozenset[Fact] = frozenset()
    action: str = ""
    message: str = ""

    def __post_init__(self) -> None:
        kinds = ("effect", "failure", "look-ahead", "precondition", "goal")
        if self.kind not in kinds:
            raise ValueError(
                f"discrepancy kind must be one of {', '.join(kinds)}, got {self.kind!r}"
            )
        if self.step < 0:
            raise ValueError(f"step must be ≥ 0, got {self.step}")

    def signature(self) -> tuple[Any, ...]:
        """Return what identifies a recurring discrepancy (for no-progress detection)."""
        return (self.kind, self.action, self.missing, self.unexpected)

    def describe(self) -> str:
        """Return a one-line account of the discrepancy."""
        parts = [f"step {self.step + 1} {self.action}".rstrip()]
        if self.missing:
            parts.append("missing " + ", ".join(fact_text(f) for f in sorted(self.missing)))
        if self.unexpected:
            parts.append("unexpected " + ", ".join(fact_text(f) for f in sorted(self.unexpected)))
        if self.message:
            parts.append(self.message)
        return f"{self.kind}: " + "; ".join(parts)

    def to_json(self) -> dict[str, Any]:
        """Return the discrepancy as a JSON object."""
        return {
            "step": self.step,
            "kind": self.kind,
            "action": self.action,
            "missing": [list(f) for f in sorted(self.missing)],
            "unexpected": [list(f) for f in sorted(self.unexpected)],
            "message": self.message,
        }


class ActionModel(Protocol):
    """A state progression over ground facts (what the plan expects)."""

    def unsatisfied(
        self, state: frozenset[Fact], step: PlanStep
    ) -> tuple[frozenset[Fact], frozenset[Fact]]:
        """Return (positive preconditions that fail, negative preconditions that fail)."""
        ...

    def apply(self, state: frozenset[Fact], step: PlanStep) -> frozenset[Fact]:
        """Return the state after the step (its preconditions are not checked)."""
        ...


def at_facts(perception: Perception, symbols: Symbols, *, at: str = "at") -> frozenset[Fact]:
    """Return the at-facts of a perception: each seen object at the symbol holding it."""
    facts = set()
    for observation in perception.observations:
        place = symbols.locate(np.asarray(observation.mean))
        if place != "unknown":
            facts.add((at, observation.object, place))
    return frozenset(facts)


def compare(
    step: int,
    action: str,
    expected: frozenset[Fact],
    believed: frozenset[Fact],
    *,
    observable: Iterable[str] = OBSERVABLE,
    kind: str = "effect",
    message: str = "",
) -> Discrepancy | None:
    """Return the discrepancy between the expected and believed states, or None when they agree.

    Only observable predicates are compared (derived bookkeeping such as
    ``accessible`` follows from them).
    """
    seen = frozenset(observable)
    exp = frozenset(f for f in expected if f[0] in seen)
    bel = frozenset(f for f in believed if f[0] in seen)
    missing, unexpected = exp - bel, bel - exp
    if not missing and not unexpected and kind == "effect":
        return None
    return Discrepancy(step, kind, missing, unexpected, action, message)


def effect_check(
    step: int,
    action: str,
    before: frozenset[Fact],
    expected: frozenset[Fact],
    believed: frozenset[Fact],
    *,
    observable: Iterable[str] = OBSERVABLE,
) -> Discrepancy | None:
    """Return the discrepancy when a step's effects do not show in the believed state.

    The step's effects are what the expected state changed from the state before it:
    an added fact the robot does not believe is missing; a deleted fact it still
    believes is unexpected. Changes elsewhere are left to the look-ahead.
    """
    seen = frozenset(observable)
    adds = frozenset(f for f in expected - before if f[0] in seen)
    deletes = frozenset(f for f in before - expected if f[0] in seen)
    missing, unexpected = adds - believed, deletes & believed
    # A fact that replaced an expected one (the cup on the counter, not the table).
    subjects = {f[1] for f in missing if f[0] == "at" and len(f) == 3}
    unexpected |= frozenset(
        f for f in believed - before if f[0] == "at" and len(f) == 3 and f[1] in subjects
    )
    if not missing and not unexpected:
        return None
    return Discrepancy(
        step, "effect", missing, unexpected, action, "the step's effect did not show"
    )


def goals_unmet(state: frozenset[Fact], goals: Iterable[Goal]) -> tuple[Goal, ...]:
    """Return the goal literals the state does not satisfy."""
    return tuple((f, positive) for f, positive in goals if (f in state) != positive)


def look_ahead(
    model: ActionModel,
    state: frozenset[Fact],
    steps: Sequence[PlanStep],
    start: int,
    goals: Iterable[Goal] = (),
) -> Discrepancy | None:
    """Return the first step of steps (numbered from start) the state makes inapplicable.

    Runs the rest of the plan from the believed state; if every step applies but the
    goals still fail at the end, the discrepancy (kind "goal") lists them.
    """
    current = state
    for offset, step in enumerate(steps):
        missing, unexpected = model.unsatisfied(current, step)
        if missing or unexpected:
            return Discrepancy(
                start + offset,
                "look-ahead",
                missing,
                unexpected,
                str(step),
                "the rest of the plan no longer applies",
            )
        current = model.apply(current, step)
    unmet = goals_unmet(current, goals)
    if unmet:
        return Discrepancy(
            start + len(steps) - 1 if steps else start,
            "goal",
            frozenset(f for f, positive in unmet if positive),
            frozenset(f for f, positive in unmet if not positive),
            "",
            "the plan would end without reaching the goal",
        )
    return None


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
