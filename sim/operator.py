"""Demonstrations by self-observation: a scripted operator commands the robot through chores.

As in the paper (Section III-A), a person commands the robot through everyday tasks and
the robot records everything it does and sees: every pick and put-down it performs
itself (``pickup``/``putdown`` observations with label, position and task) and every
object its head camera sees at each stand (``seen``). The positions therefore carry the
platform's constraints: only places the robot could reach and see appear in the data.

The operator is the person. It knows the kitchen (it reads the ground truth to tell
where things are, which places exist and which doors are open, and has the robot pick
an object by its name: :meth:`DemonstrationKitchen.pick_named`) and keeps things where
it likes them — its placement policy, the scene's ``[homes]`` (the household's homes,
which the judge of an episode also reads; the shipped kitchen's are :data:`HOMES`):

=================================  ========================================
class                              home (weight)
=================================  ========================================
milk, juice, beer, meat, dough     fridge
cereal, bread                      cupboard
coffee, wine                       shelf (2), cupboard (1)
cup                                shelf (2), table (1)
plate, bowl                        counter (2), shelf (1), table (1)
knife                              drawer
pot                                counter
=================================  ========================================

An episode is three tasks, each a list of commands "bring X to P":

``breakfast``
    three to five breakfast things (cereal, milk, juice, bread, coffee, cup, plate,
    bowl, knife — whatever the kitchen has) are brought to the table;
``tidying``
    everything not at one of its homes is put back at a home;
``shopping``
    one to three groceries that have a home in the fridge or cupboard are "bought":
    the operator asks for each to be put in its home again via the counter (the robot
    carries it to the counter, where the shopping is unpacked, then puts it away).

For each command the robot opens the target's door or drawer if it has one (doors need
an empty hand), goes to the object's stand, opens it there if needed, picks the object,
goes to the target's stand, puts the object at a free spot the operator picks in the
target place (the kitchen's truth-based placement check drops the candidate onto the
support below and says whether it is free and reachable), and closes the doors behind it. A failed
put-down is retried at another spot a few times, then the object goes back where it
came from (or, failing that, to any open place) and the command is dropped: the data
holds only what really happened. Like a person, the operator fetches what stands in
front first and prefers roomy spots (of a few random candidates, the one farthest from
other objects first). The robot looks at a place when it opens it or arrives at it in
a command, and again only after it changed something there.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import SettingsError
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.world import Articulation, Outcome, PlacementCheck, World
from sim.scene import default_homes
from sim.truth import GroundTruth

#: The shipped kitchen's homes (its scene's ``[homes]`` table; see the module doc): the
#: operator of a kitchen uses that kitchen's own homes (:attr:`Kitchen.homes`).
HOMES: Mapping[str, Mapping[str, float]] = default_homes()
#: Classes the operator has brought to the table for breakfast.
BREAKFAST = ("cereal", "milk", "juice", "bread", "coffee", "cup", "plate", "bowl", "knife")
#: The tasks of an episode, in order.
TASKS = ("breakfast", "tidying", "shopping")


class DemonstrationKitchen(World, Protocol):
    """A world the operator can demonstrate in: the World protocol plus what a person knows.

    The person teleoperating the demonstrations knows the kitchen: the ground truth,
    which object it means (it picks by instance name) and where there is room among
    the objects really there (the truth-based placement check).
    """

    @property
    def truth(self) -> GroundTruth:
        """Return the ground truth (for the operator, who knows the kitchen)."""
        ...

    def pick_named(self, name: str) -> Outcome:
        """Pick the named object where it is, from the current stand."""
        ...

    def check_placement(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether an object of class label can rest at position among the objects."""
        ...

    @property
    def homes(self) -> Mapping[str, Mapping[str, float]]:
        """Return where the household keeps each class: class -> {place: weight}."""
        ...


@dataclass(frozen=True, slots=True)
class OperatorSettings:
    """How the operator commands: items per task, spots tried per put-down, where shopping lands.

    ``attempts`` bounds the placement checks per put-down; candidates are drawn
    ``candidates`` at a time and tried roomiest first.
    """

    breakfast_items: tuple[int, int] = (3, 5)
    shopping_items: tuple[int, int] = (1, 3)
    attempts: int = 12
    candidates: int = 4
    unpack_place: str = "counter"
    look: bool = True
    #: class -> {place: weight}; None: the kitchen's own homes (its scene's ``[homes]``)
    homes: Mapping[str, Mapping[str, float]] | None = None

    def __post_init__(self) -> None:
        for what, (lo, hi) in (
            ("breakfast_items", self.breakfast_items),
            ("shopping_items", self.shopping_items),
        ):
            if not 0 <= lo <= hi:
                raise SettingsError(f"{what} must be a range lo ≤ hi of counts ≥ 0, got {lo}..{hi}")
        if self.attempts < 1 or self.candidates < 1:
            raise SettingsError(
                f"attempts and candidates must be at least 1, got {self.attempts} "
                f"and {self.candidates}"
            )


@dataclass(frozen=True, slots=True)
class Command:
    """One command of a task: bring the named object to a place."""

    task: str
    name: str
    place: str


@dataclass
class Recorder:
    """What the robot recorded: observations, commands done and failed, with their reasons."""

    observations: list[Observation] = field(default_factory=list)
    done: list[Command] = field(default_factory=list)
    failed: list[tuple[Command, str]] = field(default_factory=list)

    def keep(self, outcome: Outcome, task: str) -> None:
        """Record the outcome's own observations, tagged with the task."""
        for o in outcome.observations:
            self.observations.append(o if o.task == task else dataclasses.replace(o, task=task))


def choose_home(label: str, rng: np.random.Generator, homes: Mapping[str, Mapping[str, float]],
                places: Iterable[str]) -> str | None:  # fmt: skip
    """Return a home of the class drawn by the policy's weights among places, or None."""
    known = set(places)
    options = [(place, w) for place, w in homes.get(label, {}).items() if place in known]
    if not options:
        return None
    weights = np.array([w for _, w in options], dtype=np.float64)
    return options[int(rng.choice(len(options), p=weights / weights.sum()))][0]


def plan_tasks(
    truth: GroundTruth,
    rng: np.random.Generator,
    settings: OperatorSettings | None = None,
    homes: Mapping[str, Mapping[str, float]] | None = None,
) -> list[tuple[str, list[str]]]:
    """Return the episode's tasks with the objects each one concerns (commands come later).

    ``homes`` (default: the settings', else the shipped kitchen's) decides the groceries.
    """
    settings = settings or OperatorSettings()
    homes = homes if homes is not None else settings.homes or HOMES
    names = sorted(truth.objects)
    labels = {n: truth.objects[n].label for n in names}
    breakfast = [n for n in names if labels[n] in BREAKFAST and truth.place_of(n) != "table"]
    lo, hi = settings.breakfast_items
    count = min(len(breakfast), int(rng.integers(lo, hi + 1)))
    chosen = [str(n) for n in rng.choice(breakfast, size=count, replace=False)] if count else []
    groceries = [n for n in names if set(homes.get(labels[n], {})) & {"fridge", "cupboard"}]
    lo, hi = settings.shopping_items
    count = min(len(groceries), int(rng.integers(lo, hi + 1)))
    bought = [str(n) for n in rng.choice(groceries, size=count, replace=False)] if count else []
    return [("breakfast", chosen), ("tidying", []), ("shopping", bought)]


class Operator:
    """The scripted person who commands the robot (see the module docstring)."""

    def __init__(
        self,
        kitchen: DemonstrationKitchen,
        rng: np.random.Generator,
        settings: OperatorSettings | None = None,
    ) -> None:
        self.kitchen = kitchen
        self.rng = rng
        self.settings = settings or OperatorSettings()
        self.homes = self.settings.homes if self.settings.homes is not None else kitchen.homes
        self.record = Recorder()
        self.looked: set[str] = set()  # places looked at in this command, unchanged since

    # -- the tasks -------------------------------------------------------------------------

    def episode(self) -> Recorder:
        """Run one episode (breakfast, tidying, shopping) and return the recorder."""
        for task, names in plan_tasks(self.kitchen.truth, self.rng, self.settings, self.homes):
            for command in self.commands(task, names):
                self.carry_out(command)
        return self.record

    def commands(self, task: str, names: Sequence[str]) -> list[Command]:
        """Return the commands of a task over the named objects (tidying: all out of place)."""
        truth = self.kitchen.truth
        places = truth.places
        if task == "breakfast":
            return [Command(task, n, "table") for n in self.front_first(names) if "table" in places]
        if task == "tidying":
            out = []
            for n in sorted(truth.objects):
                label = truth.objects[n].label
                if truth.place_of(n) in self.homes.get(label, {}):
                    continue
                home = choose_home(label, self.rng, self.homes, places)
                if home is not None:
                    out.append(Command(task, n, home))
            return out
        out = []
        for n in self.front_first(names):
            home = choose_home(truth.objects[n].label, self.rng, self.homes, places)
            if home is None:
                continue
            if self.settings.unpack_place in places:
                out.append(Command(task, n, self.settings.unpack_place))
            out.append(Command(task, n, home))
        return out

    def front_first(self, names: Sequence[str]) -> list[str]:
        """Return the names ordered so that objects nearer their stand come first.

        A person fetches what stands in front first, so the arm can reach what is behind.
        """
        truth = self.kitchen.truth
        stands = {s.name: s.position for s in self.kitchen.stands()}

        def distance(name: str) -> float:
            place = truth.place_of(name)
            stand = None if place is None else self.stand_of(place)
            if stand is None or stand not in stands:
                return float("inf")
            return float(np.linalg.norm(truth.position(name)[:2] - stands[stand][:2]))

        return sorted(names, key=distance)

    # -- one command ---------------------------------------------------------------------

    def carry_out(self, command: Command) -> bool:
        """Have the robot bring the object to the place; return True when it got there.

        Doors and drawers need an empty hand, so the target is opened first, then the
        object is fetched (its place is left open while the hand is full) and put down;
        the target is closed behind it and the source on the way back.
        """
        self.looked.clear()  # the world may have changed since the last command
        truth = self.kitchen.truth
        if command.name not in truth.objects:
            self.record.failed.append((command, "no such object"))
            return False
        source = truth.place_of(command.name)
        if source == command.place:
            self.record.done.append(command)
            return True
        if source is None:
            self.record.failed.append((command, "the object is in no place"))
            return False
        label = truth.objects[command.name].label
        if self.closure(command.place) is not None and not self.visit(command.place, command.task):
            self.record.failed.append((command, f"cannot open {command.place}"))
            return False
        if not self.visit(source, command.task):
            self.record.failed.append((command, f"cannot get to {source}"))
            return False
        picked = self.kitchen.pick_named(command.name)
        self.looked.discard(source)
        self.record.keep(picked, command.task)
        if not picked.success:
            self.leave(source, command.task)
            self.leave(command.place, command.task)
            self.record.failed.append((command, f"pick: {picked.message}"))
            return False
        done = self.visit(command.place, command.task) and self.put(label, command)
        if not done and self.kitchen.holding() is not None:
            self.set_down(label, command, source)
        self.leave(command.place, command.task)
        self.leave(source, command.task)
        if done:
            self.record.done.append(command)
        else:
            self.record.failed.append((command, f"cannot put it in {command.place}"))
        return done

    def put(self, label: str, command: Command) -> bool:
        """Put the held object at a free, reachable spot of the place; return True on success.

        Like a person, the operator prefers roomy spots: of a handful of random candidates
        it tries the ones farthest from the other objects first.
        """
        box = self.kitchen.truth.places[command.place]
        tried = 0
        while tried < self.settings.attempts:
            for candidate in self.roomy(box, command.name):
                if tried >= self.settings.attempts:
                    break
                tried += 1
                check = self.kitchen.check_placement(label, candidate)
                if not check.ok or check.position is None:
                    continue
                placed = self.kitchen.place(check.position)
                self.looked.discard(command.place)
                self.record.keep(placed, command.task)
                if placed.success:
                    return True
                if self.kitchen.holding() is None:  # it slipped or fell: nothing to place
                    return False
        return False

    def set_down(self, label: str, command: Command, source: str) -> bool:
        """Put the held object back where it came from, else anywhere open; True when put."""
        places = [source] + [
            p for p in self.kitchen.truth.places if p not in (source, command.place)
        ]
        for place in places:
            if self.kitchen.holding() is None:
                return True
            if self.visit(place, command.task) and self.put(
                label, Command(command.task, command.name, place)
            ):
                return True
        return self.kitchen.holding() is None

    def roomy(self, box: Box, name: str) -> list[NDArray[np.float64]]:
        """Return candidate spots in the place's volume, farthest from other objects first."""
        candidates = [self.sample(box) for _ in range(self.settings.candidates)]
        truth = self.kitchen.truth
        others = [o.position[:2] for n, o in truth.objects.items() if n != name]
        if not others:
            return candidates
        points = np.array(others)

        def clearance(c: NDArray[np.float64]) -> float:
            return float(np.min(np.linalg.norm(points - c[:2], axis=1)))

        return sorted(candidates, key=clearance, reverse=True)

    def sample(self, box: Box) -> NDArray[np.float64]:
        """Return a candidate position inside the place's volume, away from its sides."""
        margin = np.minimum(0.06, (box.hi - box.lo) / 4)
        margin[2] = 0.0
        return self.rng.uniform(box.lo + margin, box.hi - margin)

    # -- stands, doors, looking --------------------------------------------------------------

    def stand_of(self, place: str) -> str | None:
        """Return the stand to work at a place from: its own, its articulation's, or None."""
        stands = {s.name for s in self.kitchen.stands()}
        if place in stands:
            return place
        for a in self.kitchen.articulations():
            if a.name == place:
                return a.stand
        return None

    def closure(self, place: str) -> Articulation | None:
        """Return the door or drawer that closes the place, or None."""
        stand = self.stand_of(place)
        for a in self.kitchen.articulations():
            if a.name == place or (a.kind == "door" and a.stand == stand):
                return a
        return None

    def visit(self, place: str, task: str) -> bool:
        """Go to the place's stand, open it if closed (hand empty), look; return True when ready."""
        stand = self.stand_of(place)
        if stand is None:
            return False
        if self.kitchen.current_stand() != stand:
            moved = self.kitchen.move_to(stand)
            self.record.keep(moved, task)
            if not moved.success:
                return False
        closure = self.closure(place)
        if closure is not None and not self.kitchen.truth.open.get(closure.name, False):
            if self.kitchen.holding() is not None:
                return False
            opened = self.kitchen.open(closure.name)
            self.record.keep(opened, task)
            if not opened.success:
                return False
            self.looked.discard(place)
        # Look at a place when it opens or has changed, not again and again.
        if place not in self.looked:
            self.look(place, task)
            self.looked.add(place)
        return True

    def leave(self, place: str, task: str) -> None:
        """Close the place's door or drawer if it is open (the operator likes it shut)."""
        closure = self.closure(place)
        if (
            closure is None
            or not self.kitchen.truth.open.get(closure.name, False)
            or self.kitchen.holding() is not None
        ):
            return
        stand = self.stand_of(place)
        if (
            stand is not None
            and self.kitchen.current_stand() != stand
            and not self.kitchen.move_to(stand).success
        ):
            return
        self.record.keep(self.kitchen.close(closure.name), task)

    def look(self, place: str, task: str) -> None:
        """Record what the head camera sees of the place, tagged with the task.

        At a place's own stand the robot looks the way the world looks at what stands in
        front of it (a cabinet's boards, say); at a place within another (a drawer), it
        looks at that place's centre.
        """
        if not self.settings.look:
            return
        if place == self.kitchen.current_stand():
            seen = self.kitchen.perceive()
        else:
            seen = self.kitchen.perceive(self.kitchen.truth.places[place].centre)
        for o in seen.observations:
            self.record.observations.append(dataclasses.replace(o, task=task))


def explore(
    kitchen: DemonstrationKitchen,
    episodes: int,
    rng: np.random.Generator,
    settings: OperatorSettings | None = None,
    progress: Callable[[int, Recorder], None] | None = None,
) -> list[Observation]:
    """Return every observation the robot records over episodes demonstrated by the operator.

    progress, if given, is called after each episode with its number (from 1) and the
    recorder so far.
    """
    if episodes < 0:
        raise ValueError(f"episodes must be a count ≥ 0, got {episodes}")
    operator = Operator(kitchen, rng, settings)
    for number in range(1, episodes + 1):
        operator.episode()
        if progress is not None:
            progress(number, operator.record)
    return list(operator.record.observations)
