"""Plan monitoring: the state a plan expects against the state the robot believes.

The expected state comes from progressing the believed state through the plan's
actions (an :class:`ActionModel`: the domain's ground action model,
:class:`groundsym.pddl.semantics.GroundModel`, or unified-planning's simulator for a
task outside its fragment, :mod:`executive.execution.up_model`); the believed state
comes from the world memory, which perception keeps up to date (observations → ``at``
facts by region membership). A monitor returns evidence, not a bool: a
:class:`Discrepancy` naming the step and the facts that are missing and unexpected,
which the replanner and the episode log use. The look-ahead runs the rest of the plan
from the believed state, so a displaced object is noticed before the robot reaches
for it.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from groundsym.pddl.plan import Fact, Goal, PlanStep, fact_text

from ..signature import KitchenSignature


class DiscrepancyKind(enum.StrEnum):
    """Where a discrepancy was found: after a step, at a failure, ahead, before a step."""

    EFFECT = "effect"
    FAILURE = "failure"
    LOOK_AHEAD = "look-ahead"
    PRECONDITION = "precondition"
    GOAL = "goal"


def observable(names: KitchenSignature) -> frozenset[str]:
    """Return the predicates perception and proprioception can tell (compared after every step).

    They are the domain's ``at``, ``holding``, ``handempty`` and ``open`` (those it has);
    derived bookkeeping such as ``accessible`` follows from them.
    """
    return frozenset(
        name for name in (names.at, names.holding, names.handempty, names.open) if name is not None
    )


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
    kind: DiscrepancyKind
    missing: frozenset[Fact] = frozenset()
    unexpected: frozenset[Fact] = frozenset()
    action: str = ""
    message: str = ""

    def __post_init__(self) -> None:
        kinds = tuple(DiscrepancyKind)
        if self.kind not in kinds:
            raise ValueError(
                f"discrepancy kind must be one of {', '.join(kinds)}, got {self.kind!r}"
            )
        object.__setattr__(self, "kind", DiscrepancyKind(self.kind))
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


def compare(
    step: int,
    action: str,
    expected: frozenset[Fact],
    believed: frozenset[Fact],
    *,
    observable: Iterable[str],
    kind: DiscrepancyKind = DiscrepancyKind.EFFECT,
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
    if not missing and not unexpected and kind is DiscrepancyKind.EFFECT:
        return None
    return Discrepancy(step, kind, missing, unexpected, action, message)


def effect_check(
    step: int,
    action: str,
    before: frozenset[Fact],
    expected: frozenset[Fact],
    believed: frozenset[Fact],
    *,
    observable: Iterable[str],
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
        step, DiscrepancyKind.EFFECT, missing, unexpected, action, "the step's effect did not show"
    )


def goals_unmet(state: frozenset[Fact], goals: Iterable[Goal]) -> tuple[Goal, ...]:
    """Return the goal literals the state does not satisfy."""
    return tuple(goal for goal in goals if not goal.holds(state))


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
                DiscrepancyKind.LOOK_AHEAD,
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
            DiscrepancyKind.GOAL,
            frozenset(goal.fact for goal in unmet if goal.positive),
            frozenset(goal.fact for goal in unmet if not goal.positive),
            "",
            "the plan would end without reaching the goal",
        )
    return None
