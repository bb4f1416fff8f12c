"""A contract suite for worlds: :func:`check_world` probes a World through the protocol alone.

In the spirit of Gymnasium's environment checker: a new World (the PyBullet kitchen, a
scripted world, a robot) is run through a short scripted probe that only a World of the
protocol (:data:`groundsym.world.WORLD_METHODS`, reached through
:class:`groundsym.world.WorldOnly`) can pass. The probe checks

* the types of every answer (stands, articulations, perceptions, outcomes, checks, sizes),
  a clock that never goes back and durations that are never negative;
* the failure reasons the executive relies on (an unknown stand, an empty hand, a pick at a
  point where nothing is, a full hand, an unknown articulation, a door from the wrong stand);
* a pick of one perceived object at its perceived mean and its put-down at the same pose
  (success is not required; a success must report the object grasped and put down);
* that no message nor obstacle names an object the robot has not perceived;
* with a twin (the same world built from the same seed), that the same probe gives the
  same answers.

Every problem found is collected, and :class:`WorldContractError` lists them all, one a
line; a world that passes gets a :class:`WorldCheckReport` of what was probed. The probe
moves to every stand once, looks once at each, and picks and puts back at most a few
objects: a few seconds on the PyBullet kitchen.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from groundsym.errors import WorldError
from groundsym.observation import Observation
from groundsym.world import (
    Articulation,
    ArticulationSeen,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
    View,
    World,
    WorldOnly,
)

#: How far (m) from a stand the probe asks for a pick where nothing is (below the floor too).
FAR = 50.0
#: Decimals (mm) to which means and positions are compared between a world and its twin.
DECIMALS = 3
#: How many perceived objects the probe tries to pick before it gives up.
PICK_TRIES = 3
#: How many characters of a world's answer a problem quotes.
QUOTE = 160
#: How many characters before the first difference a determinism problem quotes.
DIFFERENCE_CONTEXT = 40


class WorldContractError(WorldError):
    """A world breaks the World contract: ``problems`` lists every problem found, one a line."""

    def __init__(self, problems: Sequence[str], seed_note: str = "") -> None:
        self.problems = tuple(problems)
        self.seed_note = seed_note
        what = f"the world ({seed_note})" if seed_note else "the world"
        count = f"{len(self.problems)} problem{'' if len(self.problems) == 1 else 's'}"
        lines = "".join(f"\n  - {p}" for p in self.problems)
        super().__init__(f"{what} breaks the World contract ({count}):{lines}")


@dataclass(frozen=True, slots=True)
class WorldCheckReport:
    """What :func:`check_world` probed on a world that passed."""

    stands: tuple[str, ...]  # the stands moved to and looked from, in order
    perceived: tuple[str, ...]  # the objects perceived, in the order first seen
    labels: tuple[str, ...]  # the classes whose model size was checked
    picked: str | None  # the object grasped (None: no pick succeeded)
    put_back: bool  # whether the grasped object was put down again
    calls: int  # protocol calls made on the world
    skipped: tuple[str, ...] = field(default=())  # checks that could not be made, and why
    twin: bool = False  # whether a twin was probed for determinism


def check_world(
    world: World,
    *,
    twin: World | None = None,
    names: Iterable[str] = (),
    seed_note: str = "",
) -> WorldCheckReport:
    """Return a report of the probe of world, or raise WorldContractError listing every problem.

    ``names`` are the world's instance names (known to the caller, e.g. from the ground
    truth): none may appear in a message before the robot perceived it. ``twin`` is a
    second world built the same way from the same seed: the same probe must give the same
    answers; both must start in the same state (freshly built: a world probed once is
    not its twin's equal any more). ``seed_note`` says how the world was built (it heads
    the error). The probe leaves the world at a stand, the picked object put back if it
    could be.
    """
    names = tuple(names)
    probe = _Probe(world, names)
    problems = list(probe.problems)
    if probe.world is not None:
        probe.run()
        problems = list(probe.problems)
        if twin is not None:
            other = _Probe(twin, names)
            if other.world is None:
                problems.extend(f"twin: {p}" for p in other.problems)
            else:
                other.run()
                difference = _first_difference(probe.trace, other.trace)
                if difference is not None:
                    problems.append(difference)
    if problems:
        raise WorldContractError(problems, seed_note)
    return WorldCheckReport(
        stands=tuple(probe.visited),
        perceived=tuple(probe.perceived),
        labels=tuple(probe.sized),
        picked=probe.picked,
        put_back=probe.put_back,
        calls=probe.calls,
        skipped=tuple(probe.skipped),
        twin=twin is not None,
    )


# -- rendering --------------------------------------------------------------------------------


def _line(text: object) -> str:
    """Return text on one line, shortened to QUOTE characters."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= QUOTE else flat[: QUOTE - 3] + "..."


def _xyz(position: object) -> str:
    """Return a position as (x, y, z) in mm precision, or its repr when it is not (3,)."""
    try:
        array = np.asarray(position, dtype=np.float64)
    except (TypeError, ValueError):
        return _line(repr(position))
    if array.shape != (3,):
        return _line(repr(position))
    return "(" + ", ".join(f"{v:.{DECIMALS}f}" for v in array) + ")"


def _call_text(method: str, args: Sequence[object]) -> str:
    shown = ", ".join(repr(a) if isinstance(a, str) else _xyz(a) for a in args)
    return f"{method}({shown})"


def _kind(value: object) -> str:
    """Return what value is, for "expected …, got …": its type, and its items' types."""
    if isinstance(value, tuple | list):
        items = sorted({type(v).__name__ for v in value})
        inner = f" of {', '.join(items)}" if items else " (empty)"
        return f"a {type(value).__name__}{inner}"
    return type(value).__name__


def _observations_text(observations: Iterable[Observation]) -> str:
    return ", ".join(f"{o.action} {o.label} {o.object} {_xyz(o.mean)}" for o in observations)


def _summary(value: object) -> str:
    """Return the part of an answer the twin must give alike (rounded to DECIMALS)."""
    if isinstance(value, Outcome):
        head = "ok" if value.success else f"fail {getattr(value.reason, 'value', value.reason)}"
        text = f"{head} {value.message!r}"
        if isinstance(value.observations, tuple):
            observations = [o for o in value.observations if isinstance(o, Observation)]
            text += f" [{_observations_text(observations)}]"
        if value.position is not None:
            text += f" at {_xyz(value.position)}"
        if value.obstacle is not None:
            text += f" obstacle {value.obstacle!r}"
        return text
    if isinstance(value, Perception):
        observations = [o for o in _items(value.observations) if isinstance(o, Observation)]
        doors = [
            f"{a.name} {'open' if a.is_open else 'closed'}"
            for a in _items(value.articulations)
            if isinstance(a, ArticulationSeen)
        ]
        return f"seen [{_observations_text(observations)}] doors [{', '.join(doors)}]"
    if isinstance(value, PlacementCheck):
        where = "" if value.position is None else f" at {_xyz(value.position)}"
        return (
            f"supported={value.supported} free={value.free} reachable={value.reachable}"
            f"{where} {getattr(value.reason, 'value', value.reason)} {value.message!r}"
        )
    if isinstance(value, np.ndarray):
        return _xyz(value)
    if isinstance(value, tuple) and all(isinstance(v, StandPose | Articulation) for v in value):
        return ", ".join(v.name for v in value)
    return repr(value)


def _items(value: object) -> tuple[object, ...]:
    return tuple(value) if isinstance(value, tuple | list) else ()


def _mentions(message: str, name: str) -> bool:
    """Return True when message names name as a whole word (cup-1 is not in cup-10)."""
    return re.search(rf"(?<![a-z0-9_-]){re.escape(name)}(?![a-z0-9_-])", message) is not None


def _fresh(base: str, taken: Iterable[str]) -> str:
    """Return base, or base-2, base-3, ... : a name not among taken."""
    used = set(taken)
    name, k = base, 1
    while name in used:
        k += 1
        name = f"{base}-{k}"
    return name


def _first_difference(ours: Sequence[str], theirs: Sequence[str]) -> str | None:
    """Return the problem of the first call where the twin answered otherwise, or None."""
    for k, (one, two) in enumerate(zip(ours, theirs, strict=False), start=1):
        if one == two:
            continue
        call_one, _, said_one = one.partition(" -> ")
        call_two, _, said_two = two.partition(" -> ")
        if call_one != call_two:
            return (
                f"determinism: the twin was asked otherwise at call {k}: "
                f"{_line(call_one)} | twin: {_line(call_two)}"
            )
        same = next(
            (i for i, (a, b) in enumerate(zip(said_one, said_two, strict=False)) if a != b),
            min(len(said_one), len(said_two)),
        )
        start = max(0, same - DIFFERENCE_CONTEXT)
        lead = "..." if start else ""
        return (
            f"determinism: the twin answers otherwise at call {k}, {_line(call_one)}: "
            f"{lead}{_line(said_one[start:])} | twin: {lead}{_line(said_two[start:])}"
        )
    if len(ours) != len(theirs):
        return (
            f"determinism: the same probe made {len(ours)} calls on the world "
            f"and {len(theirs)} on the twin"
        )
    return None


# -- the probe --------------------------------------------------------------------------------


class _Raised:
    """What a call that raised returns (the problem is already recorded)."""


_RAISED = _Raised()


class _Probe:
    """One run of the contract probe on one world: its problems and its trace."""

    def __init__(self, world: World, names: Sequence[str]) -> None:
        self.names = frozenset(names)
        self.problems: list[str] = []
        self.trace: list[str] = []  # one line per traced call: the call and its answer
        self.calls = 0
        self.skipped: list[str] = []
        self.known: set[str] = set()  # objects perceived or grasped so far
        self.said: set[str] = set()  # the names the robot itself uses (labels, map names)
        self.visited: list[str] = []
        self.seen: list[tuple[str, Observation]] = []  # (stand, observation), in order
        self.label_of: dict[str, str] = {}  # object perceived -> its class
        self.perceived: list[str] = []
        self.sized: list[str] = []
        self.picked: str | None = None
        self.put_back = False
        self.last_time: float | None = None
        self.at: str | None = None
        self.stands: dict[str, StandPose] = {}
        self.articulations: dict[str, Articulation] = {}
        self.world: WorldOnly | None
        try:
            self.world = WorldOnly(world)
        except TypeError as exc:
            self.world = None
            self.problems.append(str(exc))

    # -- recording ---------------------------------------------------------------------------

    def problem(self, text: str) -> None:
        """Record a problem on one line (once: a broken clock is not reported at every call)."""
        line = " ".join(text.split())
        if line not in self.problems:
            self.problems.append(line)

    def call(self, method: str, *args: object, traced: bool = True) -> object:
        """Return the world's answer to method(*args), or _RAISED (recorded as a problem)."""
        assert self.world is not None
        text = _call_text(method, args)
        self.calls += 1
        try:
            value = getattr(self.world, method)(*args)
        except Exception as exc:  # a contract check reports any exception as a problem
            self.problem(f"{text} raised {type(exc).__name__}: {_line(exc)}")
            if traced:
                self.trace.append(f"{text} -> raised {type(exc).__name__}")
            return _RAISED
        if traced:
            self.trace.append(f"{text} -> {_summary(value)}")
        return value

    def clock(self, after: str) -> None:
        """Check that time() is a finite number that did not go back since the last reading."""
        value = self.call("time", traced=False)
        if value is _RAISED:
            return
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
            self.problem(f"time() must return a finite float (s), got {_kind(value)}")
            return
        now = float(value)
        if not math.isfinite(now):
            self.problem(f"time() must return a finite float (s), got {now}")
            return
        if self.last_time is not None and now < self.last_time:
            self.problem(
                f"time() went back from {self.last_time:.3f} s to {now:.3f} s after {after}"
            )
        self.last_time = now

    def hand(self) -> str | None:
        """Return holding(), checked to be None or a str (a str is then known)."""
        value = self.call("holding")
        if value is None or value is _RAISED:
            return None
        if not isinstance(value, str):
            self.problem(f"holding() must return None or a str, got {_kind(value)}")
            return None
        self.known.add(value)
        return value

    def leaks(self, text: str, message: object, obstacle: object) -> None:
        """Record each object a message or obstacle names that the robot has not perceived."""
        if isinstance(message, str):
            for name in sorted(self.names - self.known - self.said):
                if _mentions(message, name):
                    self.problem(
                        f"{text}: the message names {name!r}, which the robot has not "
                        f"perceived: {_line(message)!r}"
                    )
        if obstacle is None:
            return
        if not isinstance(obstacle, str):
            self.problem(f"{text}: Outcome.obstacle must be None or a str, got {_kind(obstacle)}")
        elif obstacle not in self.known:
            self.problem(
                f"{text}: the obstacle {obstacle!r} is an object the robot has not perceived"
            )

    # -- answers -----------------------------------------------------------------------------

    def act(self, method: str, *args: object) -> Outcome | None:
        """Return the checked Outcome of an action, or None when it is not one."""
        text = _call_text(method, args)
        value = self.call(method, *args)
        self.clock(after=text)
        if value is _RAISED:
            return None
        if not isinstance(value, Outcome):
            self.problem(f"{text} must return an Outcome, got {_kind(value)}")
            return None
        if not isinstance(value.success, bool | np.bool_):
            self.problem(f"{text}: Outcome.success must be a bool, got {_kind(value.success)}")
        if not value.success and not isinstance(value.reason, FailureReason):
            self.problem(
                f"{text} failed without a FailureReason (reason {value.reason!r}): "
                f"{_line(value.message)!r}"
            )
        if value.success and value.reason is not None:
            self.problem(f"{text} succeeded with a failure reason {value.reason!r}")
        if not isinstance(value.message, str):
            self.problem(f"{text}: Outcome.message must be a str, got {_kind(value.message)}")
        duration = value.duration
        if (
            isinstance(duration, bool)
            or not isinstance(duration, int | float | np.floating)
            or not math.isfinite(float(duration))
            or duration < 0
        ):
            self.problem(
                f"{text}: Outcome.duration must be a finite number of seconds >= 0, "
                f"got {duration!r}"
            )
        if not isinstance(value.observations, tuple) or not all(
            isinstance(o, Observation) for o in value.observations
        ):
            self.problem(
                f"{text}: Outcome.observations must be a tuple of Observation, "
                f"got {_kind(value.observations)}"
            )
        else:
            self.known.update(o.object for o in value.observations)
        if not value.success:
            self.leaks(text, value.message, value.obstacle)
        elif value.obstacle is not None:
            self.leaks(text, "", value.obstacle)
        return value

    def expect(
        self, outcome: Outcome | None, reasons: tuple[FailureReason, ...] | None, why: str
    ) -> None:
        """Record a problem unless outcome failed (with one of reasons, when given)."""
        if outcome is None:
            return
        text = self.trace[-1].split(" -> ", 1)[0]
        wanted = "fail" if not reasons else "fail with " + " or ".join(r.value for r in reasons)
        if outcome.success:
            self.problem(f"{text} ({why}) must {wanted}, but it succeeded")
        elif reasons and outcome.reason not in reasons:
            got = getattr(outcome.reason, "value", outcome.reason)
            self.problem(f"{text} ({why}) must {wanted}, got {got}: {_line(outcome.message)!r}")

    def observation(self, text: str, outcome: Outcome, action: str) -> Observation | None:
        """Return the outcome's observation of that action, or None (a problem)."""
        found = [o for o in _items(outcome.observations) if isinstance(o, Observation)]
        mine = [o for o in found if o.action == action]
        if not mine:
            self.problem(f"{text} succeeded without a {action!r} observation of the object")
            return None
        return mine[0]

    # -- the map -----------------------------------------------------------------------------

    def read_map(self) -> None:
        """Check stands(), articulations(), current_stand(), holding() and time()."""
        value = self.call("stands")
        stands = [s for s in _items(value) if isinstance(s, StandPose)]
        if value is not _RAISED and (
            not isinstance(value, tuple) or not value or len(stands) != len(value)
        ):
            self.problem(f"stands() must return a non-empty tuple of StandPose, got {_kind(value)}")
        for stand in stands:
            if stand.name in self.stands:
                self.problem(f"stands() names {stand.name!r} twice")
            self.stands[stand.name] = stand
        value = self.call("articulations")
        articulations = [a for a in _items(value) if isinstance(a, Articulation)]
        if value is not _RAISED and (
            not isinstance(value, tuple) or len(articulations) != len(value)
        ):
            self.problem(f"articulations() must return a tuple of Articulation, got {_kind(value)}")
        for articulation in articulations:
            if articulation.name in self.articulations:
                self.problem(f"articulations() names {articulation.name!r} twice")
            if articulation.stand not in self.stands:
                self.problem(
                    f"articulation {articulation.name!r} is operated from {articulation.stand!r}, "
                    f"which is not a stand (known: {', '.join(sorted(self.stands))})"
                )
            self.articulations[articulation.name] = articulation
        self.said.update(self.stands)
        self.said.update(self.articulations)
        self.at = self.current()
        self.hand()
        self.clock(after="the first readings")

    def current(self) -> str | None:
        """Return current_stand(), checked to be None or a known stand."""
        value = self.call("current_stand")
        if value is None or value is _RAISED:
            return None
        if not isinstance(value, str) or value not in self.stands:
            self.problem(
                f"current_stand() must return None or a stand of stands() "
                f"(known: {', '.join(sorted(self.stands))}), got {value!r}"
            )
            return None
        return value

    # -- the probe ---------------------------------------------------------------------------

    def run(self) -> None:
        """Probe the world: the map, every stand, the failure reasons, one pick and put-down."""
        self.read_map()
        if not self.stands:
            self.skipped.append("everything past the map: the world has no stands")
            return
        unknown = _fresh("no-such-stand", self.stands)
        self.expect(self.act("move_to", unknown), (FailureReason.NOT_FOUND,), "an unknown stand")
        empty_hand = wrong_stand = False
        for stand in self.stands.values():
            if not self.move(stand.name):
                continue
            self.visited.append(stand.name)
            self.seen.extend((stand.name, o) for o in self.look(stand.name))
            if self.hand() is not None:
                continue
            if not empty_hand:
                empty_hand = True
                ahead = stand.position + np.array(
                    [0.5 * math.cos(stand.yaw), 0.5 * math.sin(stand.yaw), 0.8]
                )
                self.expect(
                    self.act("place", ahead), (FailureReason.HAND_EMPTY,), "with an empty hand"
                )
            if not wrong_stand:
                elsewhere = [a for a in self.articulations.values() if a.stand != stand.name]
                if elsewhere:
                    wrong_stand = True
                    door = elsewhere[0]
                    why = f"from {stand.name!r}, not its stand {door.stand!r}"
                    for method in ("open", "close"):
                        self.expect(self.act(method, door.name), (FailureReason.NOT_AT_STAND,), why)
        if not empty_hand:
            self.skipped.append("place with an empty hand: the hand was never empty at a stand")
        if not wrong_stand:
            self.skipped.append("open and close from a wrong stand: no such pair was reached")
        if self.visited:
            unknown = _fresh("no-such-articulation", self.articulations)
            self.expect(self.act("open", unknown), None, "an unknown articulation")
        self.pick_and_put_back(self.seen)
        self.check_sizes()
        self.check_map(self.seen)
        self.hand()

    def move(self, stand: str) -> bool:
        """Move to stand; return whether it succeeded (current_stand() must then say so)."""
        outcome = self.act("move_to", stand)
        if outcome is None or not outcome.success:
            return False
        self.at = self.current()
        if self.at != stand:
            self.problem(f"move_to({stand!r}) succeeded but current_stand() is {self.at!r}")
        return True

    def look(self, where: str) -> list[Observation]:
        """Perceive at a stand; return the valid observations (each checked)."""
        value = self.call("perceive")
        self.clock(after=f"perceive() at {where!r}")
        if value is _RAISED:
            return []
        text = f"perceive() at {where!r}"
        if not isinstance(value, Perception):
            self.problem(f"{text} must return a Perception, got {_kind(value)}")
            return []
        found: list[Observation] = []
        observations = value.observations
        if not isinstance(observations, tuple) or not all(
            isinstance(o, Observation) for o in observations
        ):
            self.problem(
                f"{text}: Perception.observations must be a tuple of Observation, "
                f"got {_kind(observations)}"
            )
        for o in _items(observations):
            if not isinstance(o, Observation):
                continue
            if o.action != "seen":
                self.problem(
                    f"{text}: the observation of {o.object!r} is labelled {o.action!r}, "
                    "expected 'seen'"
                )
                continue
            found.append(o)
        if not isinstance(value.views, tuple) or not all(isinstance(v, View) for v in value.views):
            self.problem(
                f"{text}: Perception.views must be a tuple of View, got {_kind(value.views)}"
            )
        articulations = value.articulations
        if not isinstance(articulations, tuple) or not all(
            isinstance(a, ArticulationSeen) for a in articulations
        ):
            self.problem(
                f"{text}: Perception.articulations must be a tuple of ArticulationSeen, "
                f"got {_kind(articulations)}"
            )
        for a in _items(articulations):
            if not isinstance(a, ArticulationSeen):
                continue
            if a.name not in self.articulations:
                self.problem(
                    f"{text}: articulation {a.name!r} seen is not one of articulations() "
                    f"(known: {', '.join(sorted(self.articulations))})"
                )
            if not isinstance(a.is_open, bool | np.bool_):
                self.problem(
                    f"{text}: ArticulationSeen.is_open of {a.name!r} must be a bool, "
                    f"got {_kind(a.is_open)}"
                )
        for o in found:
            if o.object not in self.known:
                self.perceived.append(o.object)
            self.known.add(o.object)
            self.label_of.setdefault(o.object, o.label)
        return found

    def pick_and_put_back(self, seen: Sequence[tuple[str, Observation]]) -> None:
        """Pick a far point, then a perceived object at its mean, a second one, and put it back."""
        if not seen:
            self.skipped.append("pick and place: nothing was perceived")
            return
        if self.hand() is not None:
            self.skipped.append("pick and place: the hand was never empty")
            return
        stand, first = seen[0]
        if self.at != stand and not self.move(stand):
            self.skipped.append(f"pick and place: the robot could not return to {stand!r}")
            return
        far = self.stands[stand].position + np.array([FAR, 0.0, 0.0])
        far[2] = -1.0
        self.said.add(first.label)
        self.expect(
            self.act("pick", first.label, far),
            (FailureReason.NOT_FOUND, FailureReason.UNREACHABLE),
            f"{FAR:.0f} m away, below the floor",
        )
        for stand, target in seen[:PICK_TRIES]:
            if self.at != stand and not self.move(stand):
                continue
            self.said.add(target.label)
            text = _call_text("pick", (target.label, target.mean))
            outcome = self.act("pick", target.label, target.mean)
            if outcome is None or not outcome.success:
                continue
            self.grasped(text, outcome)
            self.hand_full(stand, target)
            self.put_down(target)
            return
        tried = min(len(seen), PICK_TRIES)
        self.skipped.append(
            f"pick while holding, and the put-down: no pick of {tried} perceived object"
            f"{'' if tried == 1 else 's'} succeeded"
        )

    def grasped(self, text: str, outcome: Outcome) -> None:
        """Check a successful pick: its pickup observation names the object holding() names."""
        pickup = self.observation(text, outcome, "pickup")
        holding = self.hand()
        self.picked = holding if pickup is None else pickup.object
        if pickup is not None and holding != pickup.object:
            self.problem(f"{text} picked up {pickup.object!r} but holding() is then {holding!r}")

    def hand_full(self, stand: str, target: Observation) -> None:
        """Pick another perceived object at its mean while holding: HAND_FULL."""
        others = [o for s, o in self.seen if s == stand and o.object != target.object]
        other = others[0] if others else target
        self.said.add(other.label)
        self.expect(
            self.act("pick", other.label, other.mean),
            (FailureReason.HAND_FULL,),
            f"while holding {self.picked}",
        )

    def put_down(self, target: Observation) -> None:
        """Put the grasped object back at its perceived mean (once more 1 cm higher)."""
        for lift in (0.0, 0.01):
            position = np.asarray(target.mean) + np.array([0.0, 0.0, lift])
            text = _call_text("place", (position,))
            outcome = self.act("place", position)
            if outcome is None or not outcome.success:
                if self.hand() is None:
                    return  # it left the hand (slipped): nothing more to put back
                continue
            self.put_back = True
            putdown = self.observation(text, outcome, "putdown")
            if putdown is not None and putdown.object != self.picked:
                self.problem(
                    f"{text}: the putdown observation names {putdown.object!r}, "
                    f"but the robot picked {self.picked!r}"
                )
            holding = self.hand()
            if holding is not None:
                self.problem(f"{text} succeeded but holding() is then {holding!r}")
            return

    def check_sizes(self) -> None:
        """Check model_size() of every class perceived: a finite positive (3,) array."""
        for label in sorted({self.label_of[o] for o in self.perceived}):
            self.sized.append(label)
            value = self.call("model_size", label)
            if value is _RAISED:
                continue
            if (
                not isinstance(value, np.ndarray)
                or value.shape != (3,)
                or not np.all(np.isfinite(value))
                or not np.all(value > 0)
            ):
                shown = _xyz(value) if isinstance(value, np.ndarray) else _kind(value)
                self.problem(
                    f"model_size({label!r}) must return a finite positive (3,) array (m), "
                    f"got {shown}"
                )

    def check_map(self, seen: Sequence[tuple[str, Observation]]) -> None:
        """Check check_on_map() at a perceived object's mean and at a point 50 m away."""
        if not seen:
            self.skipped.append("check_on_map: nothing was perceived (no class to ask about)")
            return
        stand, first = seen[0]
        far = self.stands[stand].position + np.array([FAR, 0.0, 0.0])
        for position, why in ((first.mean, ""), (far, f" ({FAR:.0f} m away)")):
            text = _call_text("check_on_map", (first.label, position))
            value = self.call("check_on_map", first.label, position)
            if value is _RAISED:
                continue
            if not isinstance(value, PlacementCheck):
                self.problem(f"{text} must return a PlacementCheck, got {_kind(value)}")
                continue
            if value.reason is not None and not isinstance(value.reason, FailureReason):
                self.problem(
                    f"{text}: PlacementCheck.reason must be None or a FailureReason, "
                    f"got {value.reason!r}"
                )
            self.leaks(text, value.message, None)
            if why and value.ok:
                self.problem(f"{text}{why} says an object can rest there")
