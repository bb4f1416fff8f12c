"""The executive's world memory: where each object probably is, which doors are open, the hand.

Each object carries a *belief*: a distribution over the location symbols it may be at.
Perception sets it (an object seen inside a symbol's region is at that symbol; seen again
near where it was, the two positions are averaged, :func:`fused`); search lowers it (an
object not seen where it was believed lowers that belief, but only when the place was
really in view: a closed door proves nothing, and neither does a spot mostly hidden
behind something nearer the camera, :meth:`WorldMemory.in_sight`); the prior that refills
it comes from the spatial memory (where objects of the class were put down before) and
the knowledge base (where text says they are). Bottom-up the world memory becomes the PDDL
state (:meth:`WorldMemory.facts`, :meth:`WorldMemory.to_world_state`).

An object seen where no symbol's region is (a shelf or drawer nobody named yet) is at
:data:`ELSEWHERE`, a location of the problem that stands for "its last seen position":
the pickup skill goes there by that position, so the plan can still fetch it. No goal is
ever at it and nothing is put down there. Seen missing from that position, the object's
belief falls back to the prior over the symbols.

Doors and drawers are believed open or closed, one belief per articulation of the map
(:attr:`WorldMemory.door_open`); a container symbol tied to an articulation is open
exactly when its articulation is believed open. The belief starts *closed* (the map
holds no state, and a closed door is the safe assumption: a plan opens it, and opening
an open one costs a motion, not a failure). It changes only from what the robot senses:
a door in view (:attr:`groundsym.world.Perception.articulations`), its own open or
close (success, or "already open"), and a pick or put-down refused as ``closed`` at a
stand (:meth:`WorldMemory.refused_closed`). A door out of view keeps its believed state.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import UnknownNameError
from groundsym.gaussian import frozen_array
from groundsym.observation import Observation
from groundsym.pddl.plan import Fact
from groundsym.region import NEAR, Symbol, Symbols, locate_near
from groundsym.world import Articulation, Perception

from .signature import KitchenSignature

if TYPE_CHECKING:
    from groundsym.knowledge import KnowledgeBase
    from groundsym.memory import SpatialMemory
    from groundsym.ontology import Ontology

#: How much a belief keeps of its mass at a place searched in vain (the rest moves elsewhere).
MISS_FACTOR = 0.01
#: Places holding at least this much of a belief are searched when they come into view.
SEARCHED_ABOVE = 0.05
#: Below this probability a place no longer counts for an object.
NEGLIGIBLE = 1e-6
#: The share of a prior spread evenly over every place (no place is ever ruled out).
PRIOR_FLOOR = 0.05
#: An object that left the hand unseen is believed back where it came from with this share.
FROM_SHARE = 0.6
#: The location of an object seen at a spot no symbol's region holds (see the module doc).
ELSEWHERE = "elsewhere"
#: An object's last known position was in view when at least this share of the points
#: sampled over its shape model there was (:meth:`WorldMemory.in_sight`). Perception
#: detects an object with 15 % of it in view; a spot less than half in view may hold an
#: object that perception missed behind a nearer one.
IN_SIGHT_SHARE = 0.5
#: A sighting this many standard deviations from an object's last known position is the
#: same resting object, seen again (:func:`fused`); farther, it moved.
FUSE_GATE = 3.0
#: The smallest spread (m) a position fused from several sightings keeps.
FUSED_FLOOR = 0.005
#: The name of the robot's hand in the kitchen domain.
DEFAULT_HANDS = ("hand",)


#: A prior over places for a class: class label -> {symbol: weight}.
Prior = Callable[[str], Mapping[str, float]]


@dataclass(frozen=True, slots=True, eq=False)
class ObjectBelief:
    """One object: instance name, class, belief over symbols (sums to 1), last known position.

    ``confirmed`` says the most probable place comes from seeing or placing the object
    there (not from a prior): only a confirmed place counts towards a goal. ``spot``
    says it was seen at ``position``, where no symbol's region is: its place is then
    :data:`ELSEWHERE`, and ``belief`` is where it would be otherwise. ``spread`` is the
    standard deviation (m) of ``position`` in the floor plane, from the observation's
    covariance (its largest axis; 0 when not known).
    """

    name: str
    cls: str
    belief: Mapping[str, float]
    position: NDArray[np.float64] | None = None
    seen_at: float | None = None
    confirmed: bool = False
    spot: bool = False
    spread: float = 0.0

    def __post_init__(self) -> None:
        if not self.name or not self.cls:
            raise ValueError(f"an object needs a name and a class, got {self.name!r}, {self.cls!r}")
        raw = {k: float(v) for k, v in self.belief.items()}
        if any(not math.isfinite(v) or v < 0 for v in raw.values()):
            raise ValueError(f"belief of {self.name} must be non-negative numbers, got {raw}")
        belief = {k: v for k, v in raw.items() if v > NEGLIGIBLE}
        total = sum(belief.values())
        if total > 0:
            belief = {k: v / total for k, v in sorted(belief.items())}
        object.__setattr__(self, "belief", MappingProxyType(belief))
        if self.position is not None:
            object.__setattr__(self, "position", frozen_array(self.position, (3,), "position"))
        if self.spot and self.position is None:
            raise ValueError(f"{self.name} is at a spot of its own but has no position")
        if not (math.isfinite(self.spread) and self.spread >= 0):
            raise ValueError(
                f"spread of {self.name} must be a number of metres ≥ 0, got {self.spread}"
            )

    @property
    def place(self) -> str | None:
        """Return the most probable symbol (ties: alphabetical), or None when nothing is known.

        An object seen at a spot no symbol's region holds is at :data:`ELSEWHERE`.
        """
        if self.spot:
            return ELSEWHERE
        if not self.belief:
            return None
        return max(sorted(self.belief), key=lambda k: self.belief[k])

    def to_json(self) -> dict[str, Any]:
        """Return the belief as a JSON object."""
        return {
            "name": self.name,
            "class": self.cls,
            "belief": {k: round(v, 6) for k, v in self.belief.items()},
            "position": None if self.position is None else self.position.tolist(),
            "confirmed": self.confirmed,
            "spot": self.spot,
            "spread": round(self.spread, 6),
        }


@dataclass(frozen=True, slots=True)
class BeliefChange:
    """What perception or search changed: an object's place before and after, and why."""

    object: str
    before: str | None
    after: str | None
    why: str  # "seen", "not-seen", "acted", "held", "released"

    def to_json(self) -> dict[str, Any]:
        """Return the change as a JSON object."""
        return {"object": self.object, "before": self.before, "after": self.after, "why": self.why}


def fused(old: ObjectBelief | None, observation: Observation) -> tuple[NDArray[np.float64], float]:
    """Return the position (3,) and spread (m) of an object after seeing it once more.

    Decision: a sighting within ``FUSE_GATE`` standard deviations (the two spreads
    together, in the floor plane) of the last known position is taken as the same
    resting object seen again, and the two are averaged by their inverse variances
    (a plate mostly hidden behind a box is seen 10 cm off with a 10 cm spread: the
    robot's own put-down 5 mm from the truth keeps it where it is). Farther off, the
    object moved (a person, a slip): the sighting replaces the position. The spread
    never falls below ``FUSED_FLOOR``.
    """
    mean = np.asarray(observation.mean, dtype=np.float64)
    spread = spread_of(observation.cov)
    if old is None or old.position is None or old.spread <= 0 or spread <= 0:
        return mean, spread
    last = np.asarray(old.position, dtype=np.float64)
    gap = float(np.linalg.norm(mean[:2] - last[:2]))
    if gap > FUSE_GATE * math.hypot(old.spread, spread):
        return mean, spread
    w_old, w_new = old.spread**-2, spread**-2
    position = (w_old * last + w_new * mean) / (w_old + w_new)
    return position, max(FUSED_FLOOR, (w_old + w_new) ** -0.5)


def spread_of(cov: ArrayLike) -> float:
    """Return the standard deviation (m) of a (3, 3) covariance along its widest floor axis."""
    block = np.asarray(cov, dtype=np.float64)[:2, :2]
    return float(np.sqrt(max(float(np.linalg.eigvalsh(block).max()), 0.0)))


def class_of(name: str) -> str:
    """Return the class of an instance name: ``milk-1`` -> ``milk`` (else the name itself)."""
    head, sep, tail = name.rpartition("-")
    return head if sep and tail.isdigit() and head else name


@dataclass(slots=True)
class WorldMemory:
    """The executive's working memory of the world (mutable: it follows the episode).

    ``symbols`` are the location symbols; ``prior`` answers where a class is usually
    found; ``door_open`` holds what the robot believes of every articulation of the map
    (see the module docstring); ``doors`` maps each container symbol to the
    articulation that closes it (found by geometry) and ``open`` the believed state of
    each container symbol (a tied one follows its articulation). ``stands`` keeps each
    articulation's stand; ``sizes`` the shape models' sizes (class -> (3,) m) asked
    from the world once.
    """

    symbols: Symbols
    prior: Prior | None = None
    hands: tuple[str, ...] = DEFAULT_HANDS
    objects: dict[str, ObjectBelief] = field(default_factory=dict)
    doors: dict[str, str] = field(default_factory=dict)
    open: dict[str, bool] = field(default_factory=dict)
    door_open: dict[str, bool] = field(default_factory=dict)
    door_stands: dict[str, str] = field(default_factory=dict)  # articulation -> its stand
    door_handles: dict[str, NDArray[np.float64]] = field(default_factory=dict)  # closed handle
    sizes: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    no_size: set[str] = field(default_factory=set)  # classes the world has no model of
    held: dict[str, str | None] = field(default_factory=dict)
    opened_extra: set[str] = field(default_factory=set)  # opened by skills, outside the plan
    place_failures: dict[str, int] = field(default_factory=dict)  # putdowns without a pose
    #: item -> (symbol, rest): a pose a room check found, tried first by the next putdown
    reserved: dict[str, tuple[str, NDArray[np.float64]]] = field(default_factory=dict)
    #: object -> (place, item): set down on another place to clear the hand's way to item
    #: at place; the episode puts it back once item is gone from there
    set_aside: dict[str, tuple[str, str]] = field(default_factory=dict)
    #: place -> objects the world named in the arm's way of a put-down there (this task):
    #: later put-downs there keep their way clear of them (see ``executive.skills.putdown``)
    arm_in_the_way: dict[str, set[str]] = field(default_factory=dict)
    #: objects whose position comes from the long-term memory, not seen nor handled since
    #: the task began: a goal they seem to meet is looked at before it counts (see
    #: :meth:`confirmed_now`)
    remembered: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        for hand in self.hands:
            self.held.setdefault(hand, None)

    # -- what the robot knows ------------------------------------------------------------

    def symbol_names(self) -> tuple[str, ...]:
        """Return the names of the location symbols."""
        return tuple(self.symbols.names())

    def is_container(self, symbol: str) -> bool:
        """Return True when symbol is a container (function "in"); ELSEWHERE is not."""
        if symbol == ELSEWHERE:
            return False
        return str(self.symbols.get(symbol).function) == "in"

    def accessible(self, symbol: str) -> bool:
        """Return True for a surface, an open container, a container without a door, ELSEWHERE."""
        if not self.is_container(symbol):
            return True
        return symbol not in self.doors or self.open.get(symbol, False)

    def place_of(self, name: str) -> str | None:
        """Return the symbol the named object is believed at (None when held or unknown)."""
        if name in self.held.values():
            return None
        belief = self.objects.get(name)
        return None if belief is None else belief.place

    def confirmed(self, name: str) -> bool:
        """Return True when the object's believed place comes from seeing or placing it."""
        entry = self.objects.get(name)
        return entry is not None and entry.confirmed

    def confirmed_now(self, name: str) -> bool:
        """Return True when the object's place is confirmed by this task's own looks or hands.

        A place remembered from before the task (:attr:`remembered`) is not: the
        household may have moved the object since.
        """
        return self.confirmed(name) and name not in self.remembered

    def require(self, name: str) -> ObjectBelief:
        """Return the belief of the named object; raise UnknownNameError if it is not known."""
        try:
            return self.objects[name]
        except KeyError:
            raise UnknownNameError("object", name, self.objects) from None

    def prior_of(self, cls: str, exclude: Iterable[str] = ()) -> dict[str, float]:
        """Return the prior belief of a class over the symbols (sums to 1; no place at 0)."""
        names = [n for n in self.symbol_names() if n not in set(exclude)]
        raw: Mapping[str, float] = self.prior(cls) if self.prior is not None else {}
        weights = {n: max(float(raw.get(n, 0.0)), 0.0) for n in names}
        total = sum(weights.values())
        if total <= 0:
            return dict.fromkeys(names, 1.0 / len(names)) if names else {}
        # A floor keeps every place possible, so that search ends up trying them all.
        floor = PRIOR_FLOOR / len(names)
        return {n: (1 - PRIOR_FLOOR) * w / total + floor for n, w in weights.items()}

    # -- setting it up -------------------------------------------------------------------

    def add_object(
        self,
        name: str,
        cls: str | None = None,
        *,
        at: str | None = None,
        position: NDArray[np.float64] | Sequence[float] | None = None,
        time: float | None = None,
        confirmed: bool | None = None,
        spread: float = 0.0,
    ) -> ObjectBelief:
        """Add (or replace) an object, at a symbol, at a position, or else by the class prior.

        The place is confirmed when it comes from a position (unless ``confirmed`` says
        otherwise); a place given by name or drawn from the prior is not. A position no
        symbol locates puts the object at :data:`ELSEWHERE` (a spot of its own).
        """
        if confirmed is None:
            confirmed = position is not None
        cls = cls or class_of(name)
        pos = None if position is None else np.asarray(position, dtype=np.float64)
        spot = False
        if at is None and pos is not None:
            located = self.symbols.locate(pos)
            at = None if located == "unknown" else located
            spot = at is None
        if at is not None:
            self.symbols.get(at)  # raises UnknownNameError with a suggestion
            belief: Mapping[str, float] = {at: 1.0}
        else:
            belief = self.prior_of(cls)
            confirmed = confirmed and spot
        entry = ObjectBelief(
            name, cls, belief, pos, time, confirmed=confirmed, spot=spot, spread=spread
        )
        self.objects[name] = entry
        self.remembered.discard(name)
        return entry

    def tie_doors(self, articulations: Iterable[Articulation], *, reach: float = 1.5) -> None:
        """Tie each container symbol to the nearest articulation (within reach m) by map geometry.

        Every articulation gets a believed state: closed, unless one is already believed
        (see the module docstring); a tied symbol's ``open`` follows it.
        """
        arts = list(articulations)
        for art in arts:
            self.door_open.setdefault(art.name, False)
            self.door_stands[art.name] = art.stand
            self.door_handles[art.name] = art.position
        for symbol in self.symbol_names():
            if not self.is_container(symbol) or not arts:
                continue
            mean = np.asarray(self.symbols.get(symbol).mean, dtype=np.float64)
            best = min(arts, key=lambda a: float(np.linalg.norm(a.position - mean)))
            if float(np.linalg.norm(best.position - mean)) <= reach:
                self.doors[symbol] = best.name
                self.open[symbol] = self.door_open[best.name]

    def tied_to(self, articulation: str) -> list[str]:
        """Return the container symbols the articulation closes (sorted)."""
        return sorted(s for s, door in self.doors.items() if door == articulation)

    def believe_door(self, articulation: str, opened: bool) -> bool:
        """Believe the articulation open or closed (tied symbols follow); True on a change."""
        changed = self.door_open.get(articulation) != opened
        self.door_open[articulation] = opened
        for symbol in self.tied_to(articulation):
            self.open[symbol] = opened
        return changed

    def saw_doors(self, perception: Perception) -> dict[str, bool]:
        """Take the states of the doors in view; return those that changed {name: is_open}."""
        changed = {}
        for seen in perception.articulations:
            if self.believe_door(seen.name, seen.is_open):
                changed[seen.name] = seen.is_open
        return changed

    def refused_closed(self, stand: str | None, position: ArrayLike) -> str | None:
        """Believe closed the articulation a pick or put-down at position was refused by.

        Of the articulations operated from stand: the one tied to the symbol holding
        position, else the one whose handle is nearest it. Returns its name (None when
        the stand operates none).
        """
        here = [a for a, s in self.door_stands.items() if s == stand]
        if not here:
            return None
        point = np.asarray(position, dtype=np.float64)
        located = self.symbols.locate(point)
        door = self.doors.get(located)
        if door not in here:
            door = min(
                sorted(here), key=lambda a: float(np.linalg.norm(self.door_handles[a] - point))
            )
        self.believe_door(door, False)
        return door

    # -- updates from acting and perceiving ----------------------------------------------

    def picked(self, name: str, hand: str | None = None) -> BeliefChange:
        """Record that the hand took the named object."""
        hand = hand or self.hands[0]
        before = self.place_of(name)
        if name not in self.objects:
            self.add_object(name)
        self.held[hand] = name
        self.remembered.discard(name)
        return BeliefChange(name, before, None, "held")

    def released(
        self,
        name: str,
        position: NDArray[np.float64] | None,
        time: float | None,
        hand: str | None = None,
        spread: float = 0.0,
    ) -> BeliefChange:
        """Record that the named object left the hand and rests at position (None: not known).

        ``spread`` is the standard deviation (m) of position (see :func:`spread_of`).
        """
        for h, held in self.held.items():
            if held == name and (hand is None or hand == h):
                self.held[h] = None
        old = self.objects.get(name)
        cls = old.cls if old is not None else class_of(name)
        if position is None:
            # Unseen: most likely back where it was taken from, else where the class lives.
            prior = self.prior_of(cls)
            came_from = dict(old.belief) if old is not None else {}
            belief = (
                {
                    k: (1 - FROM_SHARE) * prior.get(k, 0.0) + FROM_SHARE * came_from.get(k, 0.0)
                    for k in set(prior) | set(came_from)
                }
                if came_from
                else prior
            )
            entry = ObjectBelief(name, cls, belief, None, time, confirmed=False)
            self.objects[name] = entry
        else:
            entry = self.add_object(name, cls, position=position, time=time, spread=spread)
        return BeliefChange(name, None, entry.place, "released")

    def saw(self, observation: Observation) -> BeliefChange | None:
        """Update an object's belief from an observation of it; return the change, if any."""
        name = observation.object
        if name in self.held.values() and observation.action == "seen":
            return None  # the robot sees what it holds; the hand says where it is
        old = self.objects.get(name)
        before = None if old is None else old.place
        cls = old.cls if old is not None else observation.label
        position, spread = fused(old, observation)
        entry = self.add_object(name, cls, position=position, time=observation.time, spread=spread)
        if before == entry.place and old is not None and old.belief.get(before or "", 0) > 0.999:
            return None
        return BeliefChange(name, before, entry.place, "seen")

    def missed(self, name: str, *places: str) -> BeliefChange:
        """Lower the belief that the named object is at places (searched in vain); renormalise."""
        old = self.require(name)
        if ELSEWHERE in places:
            # Not at the spot it was seen at: where it is, the prior over the symbols says.
            spot = old.spot
            places = tuple(p for p in places if p != ELSEWHERE)
            if spot:
                old = ObjectBelief(name, old.cls, old.belief, None, old.seen_at)
                self.objects[name] = old
                if not places:
                    return BeliefChange(name, ELSEWHERE, old.place, "not-seen")
        belief = dict(old.belief)
        for place in places:
            belief[place] = belief.get(place, 0.0) * MISS_FACTOR
        rest = sum(v for k, v in belief.items() if k not in places)
        if rest <= NEGLIGIBLE:
            # Nothing else was believed: refill from the prior, keeping the searched places low.
            prior = self.prior_of(old.cls, exclude=places)
            total = sum(prior.values()) or 1.0
            keep = {p: belief[p] for p in places}
            belief = {k: (1 - sum(keep.values())) * v / total for k, v in prior.items()}
            belief.update(keep)
        self.objects[name] = ObjectBelief(name, old.cls, belief, None, old.seen_at, confirmed=False)
        self.remembered.discard(name)
        return BeliefChange(name, old.place, self.objects[name].place, "not-seen")

    def place_in_view_possible(self, place: str) -> bool:
        """Return True unless the place is a container behind a closed door."""
        return not self._hidden(place)

    def spot_in_view(self, name: str, perception: Perception) -> bool:
        """Return True when the named object is at a spot of its own and that spot was in view."""
        entry = self.objects.get(name)
        return entry is not None and entry.spot and self.in_sight(entry, perception)

    def in_sight(self, entry: ObjectBelief, perception: Perception) -> bool:
        """Return True when the object's last known position was really in view.

        Decision: points are sampled over its class's shape model at that position (its
        orientation is not known, so a ring of four points at 0.35 of the smaller floor
        extent around the centre, and the centre, at the model's middle and 0.4 of its
        height above), and at least ``IN_SIGHT_SHARE`` of them must have been in view. A
        plate lying behind a cereal box shows its centre, not the rest: not seeing it there
        says nothing. Without a known size (``sizes``) the centre alone decides.
        """
        if entry.position is None:
            return False
        centre = np.asarray(entry.position, dtype=np.float64)
        size = self.sizes.get(entry.cls)
        if size is None:
            return perception.covers(centre)
        radius = 0.35 * float(min(size[0], size[1]))
        ring = [(0.0, 0.0)] + [
            (radius * math.cos(a), radius * math.sin(a))
            for a in (0, math.pi / 2, math.pi, 1.5 * math.pi)
        ]
        points = [
            centre + np.array([dx, dy, dz]) for dz in (0.0, 0.4 * float(size[2])) for dx, dy in ring
        ]
        covered = sum(1 for point in points if perception.covers(point))
        return covered >= IN_SIGHT_SHARE * len(points)

    def _hidden(self, place: str) -> bool:
        return self.is_container(place) and place in self.doors and not self.open.get(place, False)

    def place_in_view(self, place: str, perception: Perception) -> bool:
        """Return True when the place could be seen: a closed door hides a container's inside."""
        if self._hidden(place):
            return False
        mean = np.asarray(self.symbols.get(place).mean, dtype=np.float64)
        return perception.covers(mean)

    def perceived(
        self,
        perception: Perception,
        searched: Callable[[str], bool] | None = None,
    ) -> list[BeliefChange]:
        """Update beliefs from a perception: seen objects are where seen; search lowers the rest.

        An object not seen lowers its belief at a place only when that place (its region's
        mean, or the object's last known position there) was really in view, and, when
        ``searched`` is given, only for places it accepts (the executive accepts the
        places seen from their own stand: a glance across the room proves little). The
        doors in view are taken first (:meth:`saw_doors`), so a door seen open lets the
        robot judge what is behind it.
        """
        self.saw_doors(perception)
        changes: list[BeliefChange] = []
        seen: set[str] = set()
        for observation in perception.observations:
            seen.add(observation.object)
            change = self.saw(observation)
            if change is not None:
                changes.append(change)
        for name in list(self.objects):
            if name in seen:
                continue
            looked = self._looked_for(name, perception, searched)
            if looked:
                changes.append(self.missed(name, *looked))
        return changes

    def _looked_for(
        self, name: str, perception: Perception, searched: Callable[[str], bool] | None
    ) -> list[str]:
        """Return the places where the perception should have shown the named object."""
        entry = self.objects[name]
        place = entry.place
        if place is None or name in self.held.values():
            return []
        if place == ELSEWHERE:
            return [ELSEWHERE] if self.spot_in_view(name, perception) else []
        looked = []
        for candidate, p in entry.belief.items():
            if p < SEARCHED_ABOVE and candidate != place:
                continue
            if searched is not None and not searched(candidate):
                continue
            spot = entry.position if candidate == place else None
            if spot is None:
                if self.place_in_view(candidate, perception):
                    looked.append(candidate)
            elif not self._hidden(candidate) and self.in_sight(entry, perception):
                looked.append(candidate)
        return looked

    def unseen_in_view(
        self, perception: Perception, searched: Callable[[str], bool] | None = None
    ) -> list[str]:
        """Return the objects with a known position that was in view, that the look missed.

        These are what :meth:`perceived` would move; a detector misses things now and
        then, so the executive looks once more before it believes them gone.
        """
        seen = {o.object for o in perception.observations}
        return [
            name
            for name, entry in self.objects.items()
            if name not in seen
            and entry.position is not None
            and self._looked_for(name, perception, searched)
        ]

    # -- towards the planner -------------------------------------------------------------

    def facts(self, names: KitchenSignature) -> frozenset[Fact]:
        """Return the believed state as ground atoms of the domain's predicates (names)."""
        facts: set[Fact] = set()
        for name in self.objects:
            place = self.place_of(name)
            if place is not None:
                facts.add((names.at, name, place))
                if place == ELSEWHERE and names.accessible is not None:
                    facts.add((names.accessible, ELSEWHERE))  # it was seen there
        for hand, held in self.held.items():
            if held is not None:
                if names.holding is not None:
                    facts.add((names.holding, hand, held))
            elif names.handempty is not None:
                facts.add((names.handempty, hand))
        for symbol in self.symbol_names():
            if (
                names.open is not None
                and self.is_container(symbol)
                and self.open.get(symbol, False)
            ):
                facts.add((names.open, symbol))
            if names.accessible is not None and self.accessible(symbol):
                facts.add((names.accessible, symbol))
        return frozenset(facts)

    def to_json(self) -> dict[str, Any]:
        """Return the world memory as a JSON object (for the episode log)."""
        return {
            "objects": [self.objects[n].to_json() for n in sorted(self.objects)],
            "open": dict(sorted(self.open.items())),
            "doors": dict(sorted(self.door_open.items())),
            "holding": dict(self.held),
        }

    def to_world_state(self) -> Any:
        """Return the believed state as a groundsym.snapshot.WorldState (the problem's input)."""
        from groundsym.snapshot import ObjectState, WorldState

        objects = []
        for name in sorted(self.objects):
            entry = self.objects[name]
            place = self.place_of(name)
            objects.append(
                ObjectState(
                    name=name,
                    cls=entry.cls,
                    at=place,
                    position=entry.position,
                )
            )
        open_ = {
            s: bool(self.open.get(s, False)) for s in self.symbol_names() if self.is_container(s)
        }
        return WorldState(objects=tuple(objects), open=open_, holding=dict(self.held))


def memory_prior(
    memory: SpatialMemory | None,
    symbols: Symbols,
    kb: OntologyKnowledge | None = None,
    *,
    memory_share: float = 0.7,
) -> Prior:
    """Return a prior over symbols per class: memory's support mass per region, mixed with the KB.

    For a class, each symbol gets the share of the class's support components (in the
    spatial memory) whose means its region contains; the knowledge base's P_L(loc | obj)
    over the symbols fills in the rest (``memory_share`` weighs the two).
    """
    names = tuple(symbols.names())

    def prior(cls: str) -> Mapping[str, float]:
        from_memory = dict.fromkeys(names, 0.0)
        try:
            mixture = memory.mixture(cls) if memory is not None else None
        except Exception:  # an unknown class has no mixture
            mixture = None
        if mixture is not None:
            weights = np.asarray(getattr(mixture, "weights", []), dtype=np.float64)
            means = np.asarray(getattr(mixture, "means", []), dtype=np.float64).reshape(-1, 3)
            for w, m in zip(weights, means, strict=False):
                place = symbols.locate(m)
                if place in from_memory:
                    from_memory[place] += float(w)
        from_kb = dict.fromkeys(names, 0.0)
        if kb is not None:
            try:
                answer = kb.p_restricted(cls, list(names))
            except Exception:  # a class the knowledge base does not know
                answer = {}
            for k, v in dict(answer).items():
                if k in from_kb:
                    from_kb[k] = float(v)
        total_m = sum(from_memory.values())
        total_k = sum(from_kb.values())
        share = memory_share if total_m > 0 else 0.0
        kb_share = (1 - memory_share) if total_k > 0 else 0.0
        if share + kb_share == 0:
            return dict.fromkeys(names, 1.0)
        return {
            n: (
                share * (from_memory[n] / total_m if total_m else 0.0)
                + kb_share * (from_kb[n] / total_k if total_k else 0.0)
            )
            / (share + kb_share)
            for n in names
        }

    return prior


class NearestSymbols:
    """A symbol table whose ``locate`` also takes the nearest symbol for a position no
    region contains, when it is within ``near`` m of that symbol's region mean in the floor
    plane (a region often covers only part of its place: the lower board of a fridge).

    Everything else is the wrapped table's; problem generation, snapshots and the world
    memory all locate through it, so they agree.
    """

    def __init__(self, table: Symbols, near: float = NEAR) -> None:
        self.table = table
        self.near = near

    def names(self) -> tuple[str, ...]:
        """Return the symbols' names."""
        return tuple(self.table.names())

    def get(self, name: str) -> Symbol:
        """Return the symbol called name."""
        return self.table.get(name)

    def function(self, name: str) -> str:
        """Return "in" (container) or "on" (surface)."""
        return str(self.table.get(name).function)

    def __iter__(self) -> Iterator[Symbol]:
        return iter(self.table.get(n) for n in self.names())

    def locate(self, position: ArrayLike) -> str:
        """Return the symbol whose region holds position, else the nearest one, else "unknown"."""
        return locate_near(self.table, position, self.near)


class OntologyKnowledge:
    """A knowledge base whose ``p_restricted`` answers unknown objects through the ontology.

    Problem generation asks ``p_restricted`` for a class's home; a plate, which the
    paper's Table I lacks, is then answered by its parent class (tableware: cups, ...).
    """

    def __init__(self, kb: KnowledgeBase, ontology: Ontology | None = None) -> None:
        self.kb = kb
        if ontology is None:
            from groundsym.ontology import Ontology

            ontology = Ontology.default()
        self.ontology = ontology

    def __getattr__(self, name: str) -> Any:
        return getattr(self.kb, name)

    def p_restricted(self, obj: str, locations: Sequence[str] | None = None) -> dict[str, float]:
        """Return P_L(loc | obj) over locations, through the ontology for unknown objects."""
        return dict(self.kb.answer(obj, locations, self.ontology).probabilities)
