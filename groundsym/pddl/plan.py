"""Plans and goals as values: the one plan step, plan files, ground facts and goal literals.

A :class:`PlanStep` is one ground action in the domain's own names; :func:`read_plan`
reads the standard plan-file format (``(action arg ...)`` a line, ``;`` comments). A
ground fact is a tuple of names, ``("at", "milk-1", "fridge")``; a :class:`Goal` is a
fact and whether it must hold or must not.
"""

from __future__ import annotations

from groundsym.errors import PlanningError
from groundsym.records import record

#: A ground fact: the predicate's name, then its arguments.
Fact = tuple[str, ...]


def fact_text(fact: Fact, positive: bool = True) -> str:
    """Return a fact in PDDL: ``(at milk-1 fridge)`` or ``(not (open fridge))``."""
    text = "(" + " ".join(fact) + ")"
    return text if positive else f"(not {text})"


@record
class Goal:
    """A goal literal: a ground fact that must hold (``positive``) or must not hold."""

    fact: Fact
    positive: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.fact, tuple) or not self.fact:
            raise ValueError(f"a goal needs a non-empty fact, got {self.fact!r}")
        if not all(isinstance(name, str) and name for name in self.fact):
            raise ValueError(f"a goal's fact is a tuple of names, got {self.fact!r}")
        if not isinstance(self.positive, bool):
            raise ValueError(f"a goal's positive is True or False, got {self.positive!r}")

    def __str__(self) -> str:
        return fact_text(self.fact, self.positive)

    def holds(self, state: frozenset[Fact]) -> bool:
        """Return True when the goal holds in a state (a set of true ground facts)."""
        return (self.fact in state) == self.positive


@record
class PlanStep:
    """One ground action of a plan: the action's name and its arguments."""

    action: str
    args: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.action, str) or not self.action:
            raise ValueError(f"a plan step needs an action name, got {self.action!r}")
        object.__setattr__(self, "args", tuple(self.args))

    def __str__(self) -> str:
        return "(" + " ".join((self.action, *self.args)) + ")"


def read_plan(text: str) -> tuple[PlanStep, ...]:
    """Return the steps of a plan file's text (``(action arg ...)`` lines; ``;`` comments)."""
    steps = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise PlanningError(
                f"plan line {number}: expected '(action arg ...)', got {raw.strip()!r}"
            )
        words = line[1:-1].split()
        if not words:
            raise PlanningError(f"plan line {number}: an empty step '()'")
        steps.append(PlanStep(words[0].lower(), tuple(word.lower() for word in words[1:])))
    return tuple(steps)
