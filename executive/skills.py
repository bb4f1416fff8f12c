"""Which PDDL action is which skill, and the skills that act in a World.

A :class:`SkillMap` says, for each action of a domain, which skill runs it and which
of the action's parameters is the item, the location and the hand. The map for
``domains/kitchen.pddl`` ships as :data:`KITCHEN_SKILLS`; a user writes one for another
domain (in code, or as a TOML table: ``[actions.putdown_to_region] skill = "place"
item = 1 location = 2``, parameters counted from 0).

The skills ground a plan step in the world: ``pick`` goes to where the item is believed
to be, looks, and picks it; ``place`` samples candidate positions from the location
symbol's region, lets the world's placement check move each onto the support below and
refuse those that collide, float or cannot be reached (a bounded number of attempts),
and puts the item down at the first accepted one; ``open``/``close`` operate the door
tied to a container symbol. The world memory follows every action.
"""

from __future__ import annotations

import enum
import tomllib
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import InputError, UnknownNameError
from groundsym.observation import Observation
from groundsym.world import FailureReason, Outcome, Perception, World

from .world_memory import ELSEWHERE, SymbolLike, WorldMemory


class SkillMapError(InputError):
    """A skill map names an unknown skill or a parameter the action does not have."""


class SkillKind(enum.Enum):
    """The skills the executive has."""

    PICK = "pick"
    PLACE = "place"
    OPEN = "open"
    CLOSE = "close"
    NOTHING = "nothing"  # a purely symbolic action (bookkeeping): no motion


@dataclass(frozen=True, slots=True)
class Skill:
    """One action's skill and the indices (0-based) of its item, location and hand parameters."""

    kind: SkillKind
    item: int | None = None
    location: int | None = None
    hand: int | None = None

    def __post_init__(self) -> None:
        for role in ("item", "location", "hand"):
            value = getattr(self, role)
            if value is not None and (not isinstance(value, int) or value < 0):
                raise SkillMapError(f"{role} must be a parameter index ≥ 0, got {value!r}")
        if self.kind in (SkillKind.PICK, SkillKind.PLACE) and (
            self.item is None or self.location is None
        ):
            raise SkillMapError(f"a {self.kind.value} skill needs an item and a location parameter")
        if self.kind in (SkillKind.OPEN, SkillKind.CLOSE) and self.location is None:
            raise SkillMapError(f"an {self.kind.value} skill needs a location parameter")

    def arg(self, role: str, args: tuple[str, ...]) -> str | None:
        """Return the argument playing role ("item", "location", "hand") in args, or None."""
        index = getattr(self, role)
        if index is None:
            return None
        if index >= len(args):
            raise SkillMapError(
                f"the {role} is parameter {index} but the step has only {len(args)} arguments"
            )
        return args[index]


@dataclass(frozen=True, slots=True)
class SkillMap:
    """Action name -> skill, for one domain."""

    skills: Mapping[str, Skill]

    def __post_init__(self) -> None:
        object.__setattr__(self, "skills", MappingProxyType(dict(self.skills)))

    def get(self, action: str) -> Skill:
        """Return the skill of an action; raise UnknownNameError with the known actions."""
        try:
            return self.skills[action]
        except KeyError:
            raise UnknownNameError("action", action, self.skills) from None

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any]) -> SkillMap:
        """Return the skill map of a {action: {skill, item, location, hand}} table."""
        skills = {}
        kinds = {k.value: k for k in SkillKind}
        for action, entry in table.items():
            if not isinstance(entry, Mapping) or "skill" not in entry:
                raise SkillMapError(f"action {action!r} needs a table with a 'skill' key")
            kind = kinds.get(str(entry["skill"]))
            if kind is None:
                raise SkillMapError(
                    f"action {action!r}: unknown skill {entry['skill']!r} "
                    f"(known: {', '.join(sorted(kinds))})"
                )
            extra = sorted(set(entry) - {"skill", "item", "location", "hand"})
            if extra:
                raise SkillMapError(f"action {action!r}: unknown key {extra[0]!r}")
            skills[str(action).lower()] = Skill(
                kind, entry.get("item"), entry.get("location"), entry.get("hand")
            )
        return cls(skills)

    @classmethod
    def load(cls, path: str | Path) -> SkillMap:
        """Return the skill map of a TOML file with an [actions] table."""
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise SkillMapError(f"{path}: cannot read the skill map: {exc}") from None
        return cls.from_mapping(data.get("actions", {}))


#: The skills of domains/kitchen.pddl.
KITCHEN_SKILLS = SkillMap(
    {
        "pickup": Skill(SkillKind.PICK, item=0, location=1, hand=2),
        "putdown": Skill(SkillKind.PLACE, item=0, location=1, hand=2),
        "open": Skill(SkillKind.OPEN, location=0, hand=1),
        "close": Skill(SkillKind.CLOSE, location=0, hand=1),
    }
)


@dataclass(frozen=True, slots=True, eq=False)
class Candidate:
    """A sampled putdown position, where the placement check put it, and whether it passed."""

    sample: NDArray[np.float64]
    rest: NDArray[np.float64] | None
    accepted: bool
    why: str
    detail: str = ""

    def to_json(self) -> dict[str, Any]:
        """Return the candidate as a JSON object."""
        return {
            "sample": [round(float(v), 4) for v in self.sample],
            "rest": None if self.rest is None else [round(float(v), 4) for v in self.rest],
            "accepted": self.accepted,
            "why": self.why,
            "detail": self.detail,
        }


@dataclass(frozen=True, slots=True, eq=False)
class SkillResult:
    """What a skill did: the world's outcome, the robot's own observations, what it saw."""

    outcome: Outcome
    observations: tuple[Observation, ...] = ()
    perceptions: tuple[Perception, ...] = ()
    candidates: tuple[Candidate, ...] = ()
    stand: str | None = None

    @property
    def success(self) -> bool:
        """Return True when the skill succeeded."""
        return self.outcome.success


@dataclass(slots=True)
class SkillContext:
    """What skills act with: the world, the world memory, a random generator, the bounds."""

    world: World
    memory: WorldMemory
    rng: np.random.Generator
    place_attempts: int = 60
    lift: float = 0.05  # candidates are raised this much (m) before looking for the support
    spread: float = 2.0  # half the candidates come from the region's Gaussian widened so
    choose_among: int = 4  # accepted putdown poses to choose the best reachable one from
    clearance: float = 0.12  # m kept between a putdown and the objects the robot knows of
    reach_around: float = 0.45  # m: radius of the last round of putdown candidates
    grid_step: float = 0.03  # m between the grid points swept when no draw was accepted
    grid_points: int = 600  # at most this many grid points (0: no sweep)
    height_tolerance: float = 0.08  # m: a rest outside the region stays this near its height
    stands_tried: int = 2  # on an unreachable target, try this many stands nearest to it
    perceived: Callable[[Perception], None] | None = field(default=None)


def stands_near(world: World, point: NDArray[np.float64]) -> list[str]:
    """Return the world's stand names, nearest (in the floor plane) to point first."""
    stands = list(world.stands())
    stands.sort(key=lambda s: (float(np.linalg.norm(s.position[:2] - point[:2])), s.name))
    return [s.name for s in stands]


def _go(ctx: SkillContext, stand: str) -> Outcome:
    if ctx.world.current_stand() == stand:
        return Outcome.ok()
    return ctx.world.move_to(stand)


def searched_from_here(world: World, memory: WorldMemory) -> Callable[[str], bool]:
    """Return a test: is a symbol's place served by the stand the robot is at?"""
    here = world.current_stand()

    def test(symbol: str) -> bool:
        mean = np.asarray(memory.symbols.get(symbol).mean, dtype=np.float64)
        return here is not None and stands_near(world, mean)[0] == here

    return test


def _look(ctx: SkillContext, target: NDArray[np.float64] | None) -> Perception:
    perception = ctx.world.perceive(target)
    ctx.memory.perceived(perception, searched_from_here(ctx.world, ctx.memory))
    if ctx.perceived is not None:
        ctx.perceived(perception)
    return perception


#: Failures after which the same action is tried from the next stand.
RETRY_ELSEWHERE = frozenset({FailureReason.UNREACHABLE, FailureReason.NOT_AT_STAND})
#: Failures of a base motion after which another stand may still do.
BASE_BLOCKED = frozenset({FailureReason.COLLISION, FailureReason.UNREACHABLE})


def _open_here(ctx: SkillContext) -> str | None:
    """Open a closed articulation operated from the current stand; return its name, or None."""
    here = ctx.world.current_stand()
    for art in ctx.world.articulations():
        if art.stand == here and not art.is_open and ctx.world.open(art.name).success:
            tied = [s for s, door in ctx.memory.doors.items() if door == art.name]
            for symbol in tied:
                ctx.memory.open[symbol] = True
            if not tied:
                ctx.memory.opened_extra.add(art.name)
            return art.name
    return None


def pick(ctx: SkillContext, item: str, location: str, hand: str | None) -> SkillResult:
    """Go where the item is believed to be, look, and pick it up.

    From :data:`~executive.world_memory.ELSEWHERE` (a spot no symbol stands for) the
    robot goes by the position the item was last seen at.
    """
    memory = ctx.memory
    belief = memory.objects.get(item)
    if location == ELSEWHERE:
        if belief is None or belief.position is None or belief.place != ELSEWHERE:
            return SkillResult(
                Outcome.fail(
                    FailureReason.NOT_FOUND,
                    f"{item} is not believed at a spot of its own any more "
                    f"(now believed at {memory.place_of(item) or 'an unknown place'})",
                )
            )
        target = np.asarray(belief.position, dtype=np.float64)
    else:
        symbol: SymbolLike = memory.symbols.get(location)
        target = np.asarray(symbol.mean, dtype=np.float64)
        if belief is not None and belief.position is not None and belief.place == location:
            target = np.asarray(belief.position)
    perceptions: list[Perception] = []
    extra: list[Observation] = []
    seen_any = False
    outcome = Outcome.fail(FailureReason.UNREACHABLE, f"no stand reaches {item}")
    stand = None
    for stand in stands_near(ctx.world, target)[: ctx.stands_tried]:
        moved = _go(ctx, stand)
        if not moved.success:
            outcome = moved
            if moved.reason in BASE_BLOCKED:
                continue  # this stand cannot be used: try the next one
            break
        perception = _look(ctx, target)
        perceptions.append(perception)
        seen = next((o for o in perception.observations if o.object == item), None)
        if (
            seen is None
            and location != ELSEWHERE
            and memory.place_of(item) != location
            and _open_here(ctx) is not None
        ):
            # Not in sight, but a drawer or door here was closed: look inside it first.
            memory.add_object(item, belief.cls if belief else None, at=location)
            perception = _look(ctx, target)
            perceptions.append(perception)
            seen = next((o for o in perception.observations if o.object == item), None)
        seen_any = seen_any or seen is not None
        if seen is None and memory.place_of(item) != location:
            # Looked where it should be and it is not there: the world memory moved it.
            outcome = Outcome.fail(
                FailureReason.NOT_FOUND,
                f"{item} is not at {location}: looked and did not see it "
                f"(now believed at {memory.place_of(item) or 'an unknown place'})",
            )
            break
        outcome = ctx.world.pick(item)
        if outcome.reason is FailureReason.CLOSED:
            # Behind a door or in a drawer the domain does not model (no symbol of its
            # own): open what closes this stand's furniture, look again, and try once more.
            opened = _open_here(ctx)
            if opened is not None:
                perceptions.append(_look(ctx, target))
                outcome = ctx.world.pick(item)
        if outcome.reason is FailureReason.COLLISION:
            # Something stands in the way of the hand: move the neighbour nearest the
            # robot aside on the same place, then try once more.
            cleared = _make_room(ctx, item, location, stand, outcome.obstacle)
            extra += cleared
            if cleared:
                outcome = ctx.world.pick(item)
        if outcome.success or outcome.reason not in RETRY_ELSEWHERE:
            break
    if outcome.success:
        memory.picked(item, hand)
    elif memory.place_of(item) == location and (
        outcome.reason is FailureReason.NOT_FOUND or not seen_any
    ):
        # Not seen there and not picked there: it is probably elsewhere.
        memory.missed(item, location)
    observations = tuple(extra) + tuple(outcome.observations)
    return SkillResult(outcome, observations, tuple(perceptions), (), stand)


def _in_unmodelled_compartment(ctx: SkillContext, rest: NDArray[np.float64]) -> str | None:
    """Return the open drawer or door (tied to no symbol) whose inside rest is in, or None.

    The robot opens such a compartment only to take something out of it (the domain
    has no symbol for it); nothing is put into it, or it would be lost to the plan.
    """
    tied = set(ctx.memory.doors.values())
    for art in ctx.world.articulations():
        if not art.is_open or art.name in tied:
            continue
        near = float(np.linalg.norm(rest[:2] - art.position[:2])) < 0.35
        if near and float(rest[2]) < float(art.position[2]) + 0.1:
            return art.name
    return None


def _off_path(
    start: NDArray[np.float64], end: NDArray[np.float64], point: NDArray[np.float64]
) -> float:
    """Return the distance (m) from point to the segment start-end, all (2,) in the floor plane."""
    along = end - start
    length = float(along @ along)
    t = 0.0 if length == 0 else float(np.clip((point - start) @ along / length, 0.0, 1.0))
    return float(np.linalg.norm(point - (start + t * along)))


def _make_room(
    ctx: SkillContext, item: str, location: str, stand: str, obstacle: str | None = None
) -> list[Observation]:
    """Move aside what may block the hand on its way to item; return the observations made.

    The object the world named as the obstacle is moved when it is on the same place;
    otherwise the candidates are the objects the robot knows on the way from its stand
    to the item (within ctx.clearance of that path, in the floor plane) or next to it,
    and the one nearest the stand is picked. It is put down elsewhere on the same place
    (away from the item). Nothing is done when there is no such object.
    """
    memory = ctx.memory
    belief = memory.objects.get(item)
    if belief is None or belief.position is None or location not in memory.symbol_names():
        return []
    base = next((s.position for s in ctx.world.stands() if s.name == stand), None)
    if base is None:
        return []
    goal = np.asarray(belief.position[:2], dtype=np.float64)
    near = [
        (float(np.linalg.norm(other.position[:2] - base[:2])), name)
        for name, other in memory.objects.items()
        if name != item
        and other.position is not None
        and other.confirmed
        and abs(float(other.position[2] - belief.position[2])) < 0.4
        and _off_path(base[:2], goal, np.asarray(other.position[:2])) < ctx.clearance
    ]
    named = memory.objects.get(obstacle or "")
    if (
        obstacle is not None
        and named is not None
        and named.position is not None
        and (memory.place_of(obstacle) == location and obstacle != item)
    ):
        blocker = obstacle
    elif near:
        blocker = min(near)[1]
    else:
        return []
    where = memory.objects[blocker].position
    taken = ctx.world.pick(blocker)
    if not taken.success:
        return []
    observations = list(taken.observations)
    memory.picked(blocker)
    cls = memory.objects[blocker].cls
    away = ((np.asarray(base[:2], dtype=np.float64), np.asarray(goal, dtype=np.float64)),)
    # Elsewhere on the same place, well clear of the item; failing that, on the
    # nearest other open place (set aside there, to be found by the plan again).
    here = np.asarray(memory.symbols.get(location).mean, dtype=np.float64)
    others = sorted(
        (n for n in memory.symbol_names() if n != location and memory.accessible(n)),
        key=lambda n: float(np.linalg.norm(memory.symbols.get(n).mean[:2] - here[:2])),
    )
    keep_clear = ctx.clearance
    ctx.clearance = 2 * keep_clear  # leave the item room, too
    try:
        for target in (location, *others[:2]):
            rest, _ = _sample_rest(
                ctx, target, cls, memory.symbols.get(target), blocker, keep_away=away
            )
            if rest is None:
                continue
            put = _place_from_nearest_stand(ctx, rest)
            observations += list(put.observations)
            if put.success:
                memory.released(
                    blocker, put.position if put.position is not None else rest, ctx.world.time()
                )
                return observations
            if ctx.world.holding() != blocker:
                memory.released(blocker, None, ctx.world.time())
                return observations
    finally:
        ctx.clearance = keep_clear
    if ctx.world.current_stand() != stand:
        _go(ctx, stand)
    # Could not put it elsewhere here: put it back where it was.
    if where is None:  # pragma: no cover - neighbours have known positions
        return observations
    back = ctx.world.place(np.asarray(where))
    observations += list(back.observations)
    memory.released(blocker, back.position if back.success else None, ctx.world.time())
    return observations if back.success else []


def _place_from_nearest_stand(ctx: SkillContext, rest: NDArray[np.float64]) -> Outcome:
    """Put the held object at rest from the stand nearest it (going there first)."""
    stand = stands_near(ctx.world, rest)[0]
    moved = _go(ctx, stand)
    if not moved.success:
        return moved
    return ctx.world.place(rest)


def _sample_rest(
    ctx: SkillContext,
    name: str,
    label: str,
    symbol: SymbolLike,
    name_of_item: str = "",
    keep_away: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]] = (),
) -> tuple[NDArray[np.float64] | None, list[Candidate]]:
    """Return an accepted resting position in the symbol's region (or None) and every candidate.

    Every candidate within ``ctx.clearance`` (floor plane) of a segment of
    ``keep_away`` (the hand's way from a stand to an item) is refused, in every round.
    """
    candidates: list[Candidate] = []

    # Raised above the region before looking for the support below: more where the
    # region is tall (a few low putdowns pull its height under the surface), but never
    # by a whole shelf's height.
    cov = getattr(symbol, "cov", None)
    spread_z = 0.0 if cov is None else float(np.sqrt(np.asarray(cov)[2, 2]))
    lift = ctx.lift + min(2.0 * spread_z, 0.15)

    def accept(sample: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Return where the sample comes to rest when it is accepted, else None."""
        raised = np.asarray(sample, dtype=np.float64) + np.array([0.0, 0.0, lift])
        check = ctx.world.check_placement(label, raised)
        rest = check.position
        if not check.ok or rest is None:
            why = check.reason.value if check.reason is not None else "refused"
            if not check.supported:
                why = "not-supported"
            elif not check.free:
                why = "occupied"
            elif not check.reachable:
                why = "unreachable"
            candidates.append(Candidate(raised, rest, False, why, check.message))
            return None
        for start, end in keep_away:
            if _off_path(start[:2], end[:2], np.asarray(rest[:2])) < ctx.clearance:
                candidates.append(Candidate(raised, rest, False, "crowded", "keeps clear"))
                return None
        compartment = _in_unmodelled_compartment(ctx, rest)
        if compartment is not None:
            candidates.append(
                Candidate(raised, rest, False, "compartment", f"inside {compartment}")
            )
            return None
        # Room for the hand is asked for in the first half of the attempts only: on a
        # crowded place any free spot is better than none.
        crowded = (
            _crowding(ctx, name_of_item, rest)
            if len(candidates) < ctx.place_attempts // 2
            else None
        )
        if crowded is not None:
            candidates.append(Candidate(raised, rest, False, "crowded", f"too close to {crowded}"))
            return None
        # Accepted inside the region, or where perception will say the object is at this
        # symbol (a spot of its place no other region holds) at the region's own height:
        # never on another board, or down in an open drawer below it.
        inside = symbol.contains(rest)
        if not inside and (
            ctx.memory.symbols.locate(rest) != name
            or abs(float(rest[2]) - float(symbol.mean[2])) > ctx.height_tolerance
        ):
            candidates.append(Candidate(raised, rest, False, "rests outside the region"))
            return None
        candidates.append(Candidate(raised, rest, True, "ok"))
        return np.asarray(rest, dtype=np.float64)

    accepted: list[NDArray[np.float64]] = []
    kept = ctx.memory.reserved.pop(name_of_item, None)
    if kept is not None and kept[0] == name:
        rest = accept(np.asarray(kept[1]) - [0.0, 0.0, lift])
        if rest is not None:
            return rest, candidates  # the pose a room check found is still free
    rounds = _rounds(ctx.place_attempts)
    mean = np.asarray(symbol.mean, dtype=np.float64)
    angle = ctx.rng.uniform(0.0, 2 * np.pi, rounds[3])
    radius = ctx.reach_around * np.sqrt(ctx.rng.uniform(0.0, 1.0, rounds[3]))
    around = np.column_stack(
        [
            mean[0] + radius * np.cos(angle),
            mean[1] + radius * np.sin(angle),
            np.full_like(angle, mean[2]),
        ]
    )
    draws = np.concatenate(
        [
            region_draws(symbol, ctx.rng, n, spread)
            for n, spread in zip(
                rounds[:3], (ctx.spread, 2 * ctx.spread, 3 * ctx.spread), strict=True
            )
        ]
        + [around]
    )
    for draw in draws:
        rest = accept(draw)
        if rest is not None:
            accepted.append(rest)
            if len(accepted) >= ctx.choose_among:
                break
    if not accepted and ctx.grid_points > 0:
        # A crowded place leaves narrow gaps that random draws seldom hit: sweep a grid
        # over the region, most typical spots first, until one is accepted.
        for draw in region_grid(symbol, ctx.grid_step, ctx.grid_points):
            rest = accept(draw)
            if rest is not None:
                accepted.append(rest)
                break
    if not accepted:
        return None, candidates
    # Of the accepted poses: the most typical of the region (where things were put
    # before, by Mahalanobis distance), and the nearest its stand (room to reach it again).
    stands = [s.position for s in ctx.world.stands()]
    measure = getattr(symbol, "mahalanobis", None)

    def score(rest: NDArray[np.float64]) -> float:
        typical = float(measure(rest)) if callable(measure) else 0.0
        near = min(float(np.linalg.norm(rest[:2] - s[:2])) for s in stands) if stands else 0.0
        return typical + 2.0 * near

    return min(accepted, key=score), candidates


def room_for(ctx: SkillContext, item: str, label: str, location: str) -> NDArray[np.float64] | None:
    """Return a resting position the world accepts for item in location's region, or None.

    A dry run of the putdown's sampling (the world is only asked, nothing moves): is
    there room for it there now?
    """
    if location not in ctx.memory.symbol_names():
        return None
    rest, _ = _sample_rest(ctx, location, label, ctx.memory.symbols.get(location), item)
    return rest


def _crowding(ctx: SkillContext, item: str, rest: NDArray[np.float64]) -> str | None:
    """Return an object whose known position is within ctx.clearance of rest, or None.

    The world's own check leaves a centimetre between objects; the hand needs more to
    pick either of them up later.
    """
    for other, belief in ctx.memory.objects.items():
        if other == item or belief.position is None or not belief.confirmed:
            continue
        if float(np.linalg.norm(belief.position[:2] - rest[:2])) < ctx.clearance and (
            abs(float(belief.position[2] - rest[2])) < 0.25
        ):
            return other
    return None


def _rounds(attempts: int) -> tuple[int, int, int, int]:
    """Return how many of the attempts go to each of four ever wider rounds of draws.

    Three rounds draw from the region (its Gaussian widened 1×, 2×, 3× the spread); the
    last draws uniformly on a disc around the region's mean, at its height: the rest of
    the place's surface, which putdowns made at one end of it never covered.
    """
    first = attempts // 2
    second = attempts // 6
    third = attempts // 6
    return first, second, third, attempts - first - second - third


def region_grid(
    symbol: SymbolLike, step: float = 0.03, limit: int = 600, extent: float = 2.5
) -> NDArray[np.float64]:
    """Return candidate positions (n, 3) on a grid over a symbol's region, most typical first.

    The grid covers the region's mean ± ``extent`` standard deviations in the floor
    plane, ``step`` m apart (wider when that would give more than ``limit`` points), at
    each height where things were put down before (the heights of the region's
    components, 5 cm apart or more). Points are ordered by their Mahalanobis distance
    in the floor plane (the heights of one spot one after another).
    """
    mean = np.asarray(symbol.mean, dtype=np.float64)
    cov = getattr(symbol, "cov", None)
    if cov is None:
        return np.empty((0, 3))
    plane = np.asarray(cov, dtype=np.float64)[:2, :2]
    sx, sy = (float(np.sqrt(max(plane[i, i], 1e-8))) for i in (0, 1))
    means = np.asarray(getattr(symbol, "means", mean[None, :]), dtype=np.float64).reshape(-1, 3)
    heights: list[float] = []
    for z in sorted(means[:, 2]):
        if not heights or z - heights[-1] >= 0.05:
            heights.append(float(z))
    per_height = max(1, limit // len(heights))
    area = (2 * extent * sx) * (2 * extent * sy)
    step = max(step, float(np.sqrt(area / per_height)))
    xs = np.arange(mean[0] - extent * sx, mean[0] + extent * sx + 1e-9, step)
    ys = np.arange(mean[1] - extent * sy, mean[1] + extent * sy + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys)
    flat = np.column_stack([gx.ravel(), gy.ravel()])
    offset = flat - mean[:2]
    distance = np.einsum("ni,ij,nj->n", offset, np.linalg.inv(plane), offset)
    points = np.concatenate([np.column_stack([flat, np.full(len(flat), z)]) for z in heights])
    order = np.argsort(np.tile(distance, len(heights)), kind="stable")
    return np.asarray(points[order][:limit])


def region_draws(
    symbol: SymbolLike, rng: np.random.Generator, n: int, spread: float
) -> NDArray[np.float64]:
    """Return n candidate positions (n, 3) from a symbol's region, alternating two draws.

    Even draws come from the region's components (where things were put before), odd
    draws from the region's merged Gaussian widened ``spread`` times in the floor plane
    (the region as a whole: room beside earlier putdowns, which a few centimetre-wide
    components lack), at the height of a component draw: a region spanning several
    boards is tall, and its widened height would lie between boards, above the place
    or under the floor.
    """
    from_components = np.asarray(symbol.sample(rng, n), dtype=np.float64).reshape(n, 3)
    cov = getattr(symbol, "cov", None)
    if cov is None or spread <= 0:
        return from_components
    wide = rng.multivariate_normal(
        np.asarray(symbol.mean, dtype=np.float64), spread**2 * np.asarray(cov), size=n
    )
    out = from_components.copy()
    out[1::2, :2] = wide[1::2, :2]
    return out


def place(ctx: SkillContext, item: str, location: str, hand: str | None) -> SkillResult:
    """Sample a free, supported, reachable pose in the location's region and put the item there."""
    memory = ctx.memory
    if ctx.world.holding() != item:
        held = ctx.world.holding()
        return SkillResult(
            Outcome.fail(
                FailureReason.HAND_EMPTY if held is None else FailureReason.HAND_FULL,
                f"cannot put down {item}: the hand holds {held or 'nothing'}",
            )
        )
    if location not in memory.symbol_names():
        return SkillResult(
            Outcome.fail(
                FailureReason.NOT_SUPPORTED,
                f"cannot put {item} down at {location}: it stands for no region to sample "
                "a pose from",
            )
        )
    symbol: SymbolLike = memory.symbols.get(location)
    label = memory.objects[item].cls if item in memory.objects else item
    # Each putdown of this item that found no pose earns the next one more attempts.
    tries = memory.place_failures.get(item, 0)
    base_attempts = ctx.place_attempts
    ctx.place_attempts = base_attempts * (1 + min(tries, 3))
    try:
        rest, candidates = _sample_rest(ctx, location, label, symbol, item)
    finally:
        ctx.place_attempts = base_attempts
    if rest is None:
        memory.place_failures[item] = tries + 1
        reasons = Counter(c.why for c in candidates)
        common = ", ".join(f"{why} ×{n}" for why, n in reasons.most_common(3)) or "no candidates"
        reason = {
            "occupied": FailureReason.OCCUPIED,
            "not-supported": FailureReason.NOT_SUPPORTED,
            "unreachable": FailureReason.UNREACHABLE,
            "collision": FailureReason.COLLISION,
        }.get(reasons.most_common(1)[0][0] if reasons else "", FailureReason.UNKNOWN)
        return SkillResult(
            Outcome.fail(
                reason,
                f"no pose for {item} in the region of {location} was accepted after "
                f"{len(candidates)} attempts ({common})",
            ),
            candidates=tuple(candidates),
        )
    outcome = Outcome.fail(FailureReason.UNREACHABLE, f"no stand reaches {location}")
    stand = None
    for stand in stands_near(ctx.world, rest)[: ctx.stands_tried]:
        moved = _go(ctx, stand)
        if not moved.success:
            outcome = moved
            if moved.reason in BASE_BLOCKED:
                continue  # this stand cannot be used: try the next one
            break
        outcome = ctx.world.place(rest)
        if outcome.success or outcome.reason not in RETRY_ELSEWHERE:
            break
    if outcome.success:
        memory.released(
            item, outcome.position if outcome.position is not None else rest, ctx.world.time(), hand
        )
    elif ctx.world.holding() != item:
        # It left the hand (slipped): where it is now, only looking can tell.
        memory.released(item, None, ctx.world.time(), hand)
    return SkillResult(outcome, outcome.observations, (), tuple(candidates), stand)


def articulate(ctx: SkillContext, location: str, opening: bool) -> SkillResult:
    """Open or close the door tied to a container symbol (nothing to do without a door)."""
    memory = ctx.memory
    door = memory.doors.get(location)
    verb = "open" if opening else "close"
    if door is None:
        memory.open[location] = opening
        return SkillResult(Outcome.ok(f"{location} has no door to {verb}"))
    art = next((a for a in ctx.world.articulations() if a.name == door), None)
    if art is None:
        return SkillResult(Outcome.fail(FailureReason.UNKNOWN, f"the world has no {door!r}"))
    moved = _go(ctx, art.stand)
    if not moved.success:
        return SkillResult(moved, stand=art.stand)
    outcome = ctx.world.open(door) if opening else ctx.world.close(door)
    if outcome.success:
        memory.open[location] = opening
    return SkillResult(outcome, outcome.observations, (), (), art.stand)


def run_skill(ctx: SkillContext, skill: Skill, args: tuple[str, ...]) -> SkillResult:
    """Return the result of running one plan step's skill in the world."""
    item = skill.arg("item", args)
    location = skill.arg("location", args)
    hand = skill.arg("hand", args)
    if skill.kind in (SkillKind.PICK, SkillKind.PLACE):
        if item is None or location is None:
            raise SkillMapError(f"a {skill.kind.value} step needs an item and a location")
        act = pick if skill.kind is SkillKind.PICK else place
        return act(ctx, item, location, hand)
    if skill.kind in (SkillKind.OPEN, SkillKind.CLOSE):
        if location is None:
            raise SkillMapError(f"an {skill.kind.value} step needs a location")
        return articulate(ctx, location, skill.kind is SkillKind.OPEN)
    return SkillResult(Outcome.ok("symbolic step"))
