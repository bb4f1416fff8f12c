"""The household's verdict on an episode, from the ground truth; the grounding check.

The executive judges its goals by its belief. The household judges by where things
really are, against goals it fixes from the ground truth when a task starts
(:func:`household_goals`), whatever goals the executive chose:

``set-table``
    one object of each item (default: cup, plate, knife, milk, cereal) in the true table;
``stow-away``
    every object truly in the table when the task starts at one of its household homes
    (the scene's ``[homes]`` but the table: the places the household itself puts the
    class away in, :meth:`sim.scene.Scene.stow_homes`), and every door and drawer closed.
    An object at a home other than its heaviest is at home; the verdict lists it
    (``other_home``), so a stricter count can be made.

:func:`judge_household` gives one of three outcomes:

``success``
    every goal holds;
``placed elsewhere``
    every goal holds but for stowed objects that rest in another place, each one the
    executive re-homed because its own home had no room (it said so in its log);
``failure``
    anything else, with its cause (the first unmet goal, and the executive's message).

:func:`judge` judges the executive's own goals by the truth — a symbol stands for the
place its confirmed name names — and :func:`grounding_check` reports the symbols whose
region lies in another true place than their name (:func:`symbol_place`, the
region-volume rule).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Final, Protocol

import numpy as np
from numpy.typing import ArrayLike

from groundsym.pddl.plan import Goal
from groundsym.region import Box, Symbol, Symbols

from .problems import SET_TABLE_ITEMS


class Truth(Protocol):
    """What the judge reads of a world's ground truth (the simulator's ``GroundTruth``)."""

    @property
    def objects(self) -> Mapping[str, Any]:
        """Each object's truth (with its class ``label``), by instance name."""
        ...

    @property
    def places(self) -> Mapping[str, Box]:
        """Each true place's volume."""
        ...

    @property
    def open(self) -> Mapping[str, bool]:
        """Each articulation's true state: open or not."""
        ...

    @property
    def held(self) -> str | None:
        """The object in the robot's hand, if any."""
        ...

    def place_of(self, name: str) -> str | None:
        """Return the true place an object is in, or None."""
        ...

    def place_at(self, point: ArrayLike) -> str | None:
        """Return the true place whose volume holds point, or None."""
        ...


@dataclass(frozen=True, slots=True)
class Verdict:
    """Whether the ground truth agrees that an episode reached its goals, and where not."""

    success: bool
    failures: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the verdict as a JSON object."""
        return {"success": self.success, "failures": list(self.failures)}


def true_place(truth: Truth, point: ArrayLike, slack: float = 0.15) -> str | None:
    """Return the true place whose volume holds point, else the one nearest it within slack m.

    A region's mean can fall in a gap between two volumes (between a drawer and the
    counter top above it); the nearest volume is then the place the symbol stands for.
    """
    place = truth.place_at(point)
    if place is not None:
        return str(place)
    q = np.asarray(point, dtype=np.float64)
    best, best_distance = None, slack
    for name, box in truth.places.items():
        gap = np.maximum(np.maximum(box.lo - q, q - box.hi), 0.0)
        distance = float(np.linalg.norm(gap))
        if distance <= best_distance:
            best, best_distance = str(name), distance
    return best


def symbol_place(truth: Truth, symbol: Symbol) -> str | None:
    """Return the true place a location symbol stands for.

    It is the place whose volume holds the symbol's region mean (:func:`true_place`)
    when the region lies in one place. A region over two places — a counter's that also
    took in the drawer below it — can have its mean inside the smaller one; the place
    then is the one holding most of the region's weight (its components' means, each
    located by :func:`true_place`). Ties go to the mean's place.
    """
    at_mean = true_place(truth, symbol.mean)
    weights = getattr(symbol, "weights", None)
    means = getattr(symbol, "means", None)
    if weights is None or means is None:
        return at_mean
    share: dict[str, float] = {}
    for weight, mean in zip(np.asarray(weights), np.asarray(means).reshape(-1, 3), strict=True):
        place = true_place(truth, mean)
        if place is not None:
            share[place] = share.get(place, 0.0) + float(weight)
    if not share:
        return at_mean
    return max(sorted(share), key=lambda p: (share[p], p == at_mean))


def named_place(truth: Truth, symbols: Symbols, symbol: str) -> str | None:
    """Return the true place a symbol stands for: the place its name names, else its region's.

    The teacher confirms names that are the kitchen's place names; a symbol named
    otherwise (one a user added) stands for the place of its region (:func:`symbol_place`).
    """
    if symbol in truth.places:
        return symbol
    return symbol_place(truth, symbols.get(symbol))


def grounding_check(truth: Truth, symbols: Symbols) -> dict[str, str | None]:
    """Return {symbol: the true place of its region} for symbols whose region lies elsewhere.

    Empty when every symbol named after a true place has its region there
    (:func:`symbol_place`, the region-volume rule).
    """
    out: dict[str, str | None] = {}
    for name in symbols.names():
        if name in truth.places:
            place = symbol_place(truth, symbols.get(name))
            if place != name:
                out[name] = place
    return out


def judge(
    truth: Truth,
    symbols: Symbols,
    goals: Iterable[Goal],
    doors: Mapping[str, str] | None = None,
) -> Verdict:
    """Return the verdict of the ground truth on the executive's own goals.

    ``truth`` is the simulator's ground truth (``place_at``, ``place_of``, ``open``):
    a goal ``(at x y)`` holds when x rests inside the true volume of the place symbol y
    stands for (:func:`named_place`: the place of its name); ``(not (open c))`` when
    the door tied to c is closed (``doors``: symbol -> articulation). The executive's
    belief plays no part.
    """
    failures = []
    for goal in goals:
        fact, positive = goal.fact, goal.positive
        if fact[0] == "at" and len(fact) == 3 and positive:
            item, symbol = fact[1], fact[2]
            place = named_place(truth, symbols, symbol)
            if place is None:
                failures.append(f"no true place holds the region of {symbol}")
                continue
            found = truth.place_of(item)
            if found != place:
                failures.append(
                    f"{item} is {'held' if truth.held == item else f'in {found}'}, "
                    f"not in {place} ({symbol})"
                )
        elif fact[0] == "open" and len(fact) == 2 and not positive:
            door = (doors or {}).get(fact[1])
            if door is not None and truth.open.get(door, False):
                failures.append(f"{door} is open")
    return Verdict(not failures, tuple(failures))


#: The outcomes of an episode, by the household's judge.
SUCCESS: Final = "success"
PLACED_ELSEWHERE: Final = "placed elsewhere"
FAILURE: Final = "failure"
#: The items of the household's set-table: the set-table task's (cup, plate, knife, milk,
#: cereal).
TABLE_ITEMS: Final = SET_TABLE_ITEMS


@dataclass(frozen=True, slots=True)
class HouseholdGoals:
    """What the household wants of a task, fixed from the ground truth when it starts.

    ``items``: classes of which one object must be in ``table`` (set-table);
    ``homes``: object -> its class's homes, heaviest first, empty for a class with no home
    in this kitchen (it must only leave the table) (stow-away); ``closed``: articulations
    to be closed at the end.
    """

    task: str
    table: str
    items: tuple[str, ...] = ()
    homes: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    closed: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the goals as a JSON object (the ``household`` record of an episode log)."""
        return {
            "task": self.task,
            "table": self.table,
            "items": list(self.items),
            "homes": {name: list(homes) for name, homes in self.homes.items()},
            "closed": list(self.closed),
        }


def household_goals(
    truth: Truth,
    homes: Callable[[str], Sequence[str]],
    task: str,
    items: Sequence[str] | None = None,
    table: str = "table",
) -> HouseholdGoals:
    """Return the household's goals of a task from the truth at its start.

    ``homes`` gives a class's household homes but the table, heaviest first (the scene's,
    :meth:`sim.scene.Scene.stow_homes`); ``items`` the set-table classes (default
    :data:`TABLE_ITEMS`). Raises ValueError for a task other than set-table and stow-away.
    """
    if task == "set-table":
        return HouseholdGoals(task, table, items=tuple(items or TABLE_ITEMS))
    if task == "stow-away":
        there = [n for n in sorted(truth.objects) if truth.place_of(n) == table]
        wanted = {n: tuple(homes(str(truth.objects[n].label))) for n in there}
        return HouseholdGoals(task, table, homes=wanted, closed=tuple(sorted(truth.open)))
    raise ValueError(f"the household judges set-table and stow-away, not {task!r}")


@dataclass(frozen=True, slots=True)
class HouseholdVerdict:
    """The household's verdict: outcome, the unmet goals, the objects placed elsewhere.

    ``other_home``: the stowed objects at home at one of their class's lighter homes (a
    coffee in the cupboard, whose heaviest home is the shelf); they do not change the
    outcome.
    """

    outcome: str
    failures: tuple[str, ...] = ()
    elsewhere: tuple[str, ...] = ()
    other_home: tuple[str, ...] = ()

    @property
    def success(self) -> bool:
        """Return True when every household goal holds."""
        return self.outcome == SUCCESS

    @property
    def cause(self) -> str:
        """Return why the episode is not a success ("" when it is)."""
        return "; ".join(self.failures + self.elsewhere)

    def to_json(self) -> dict[str, Any]:
        """Return the verdict as a JSON object."""
        return {
            "outcome": self.outcome,
            "success": self.success,
            "failures": list(self.failures),
            "elsewhere": list(self.elsewhere),
            "other_home": list(self.other_home),
        }


def judge_household(
    truth: Truth, goals: HouseholdGoals, rehomed: Mapping[str, str] | None = None
) -> HouseholdVerdict:
    """Return the household's verdict on the truth at a task's end.

    ``rehomed`` maps each object the executive re-homed (its home had no room) to the
    place it chose instead; such an object resting in another place (not the table, not
    the hand) is *placed elsewhere*, not a failure and not a success.
    """
    rehomed = rehomed or {}
    failures: list[str] = []
    elsewhere: list[str] = []
    other_home: list[str] = []
    for cls in goals.items:
        if not any(
            truth.objects[n].label == cls and truth.place_of(n) == goals.table
            for n in truth.objects
        ):
            failures.append(f"no {cls} is in the {goals.table}")
    for name, homes in goals.homes.items():
        found = None if truth.held == name else truth.place_of(name)
        where = "held" if truth.held == name else f"in {found}"
        if found is not None and found in homes:
            if found != homes[0]:
                other_home.append(f"{name} is in {found}, a home of its class (not {homes[0]})")
            continue
        if not homes and found not in (None, goals.table):
            continue
        wanted = f"its home {' or '.join(homes)}" if homes else f"off the {goals.table}"
        if name in rehomed and found not in (None, goals.table):
            elsewhere.append(f"{name} is {where} (re-homed), not at {wanted}")
        else:
            failures.append(f"{name} is {where}, not at {wanted}")
    for articulation in goals.closed:
        if truth.open.get(articulation, False):
            failures.append(f"{articulation} is open")
    if failures:
        return HouseholdVerdict(FAILURE, tuple(failures), tuple(elsewhere), tuple(other_home))
    if elsewhere:
        return HouseholdVerdict(PLACED_ELSEWHERE, (), tuple(elsewhere), tuple(other_home))
    return HouseholdVerdict(SUCCESS, other_home=tuple(other_home))
