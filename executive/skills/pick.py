"""The pickup skill: go where the item is believed to be, look, pick it at its believed pose.

The robot reaches only where it believes the item is: the world is asked to grasp an
object of the item's class at the freshest believed position (the mean just perceived,
when the look saw it); an item known only by a prior is not reached for blindly, but
looked for at the other parts of its place first (:func:`search_spots`: where things
were seen there, then the boards the map has above and below, :func:`map_levels`). A
grasp that finds nothing (or something else) there lowers the belief, and the robot
looks once more and tries again if it sees the item now. A container found closed at its
own stand is opened; a drawer or door the domain does not model is opened to look
inside when the item is not in sight; a neighbour that blocks the hand is moved aside
(:func:`make_room`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from groundsym.observation import Observation
from groundsym.region import Symbol
from groundsym.world import FailureReason, Outcome, Perception, World

from ..world_memory import ELSEWHERE, class_of, spread_of
from .context import (
    BASE_BLOCKED,
    RETRY_ELSEWHERE,
    SkillContext,
    SkillResult,
    go,
    look,
    off_path,
    open_door,
    open_here,
    stands_near,
)
from .putdown import REFUSED_THERE, place_from_nearest_stand, sample_rest

#: Failures of a grasp at a believed pose that say the belief there was wrong.
MISSED = frozenset({FailureReason.NOT_FOUND, FailureReason.GRASP_FAILED})
#: Further looks a pick takes at other parts of a place (another board, the top of a
#: shelf) when the item is believed there by a prior alone and the first look missed it.
SEARCH_LOOKS = 2
#: A part of the place counts as another spot to look at when it lies this far (m) from
#: every spot looked at already.
SEARCH_APART = 0.2
#: Heights (m) above and below a place's centre at which the map is asked for a board
#: to rest on (its support test looks 0.3 m down from each), highest first.
LEVEL_PROBES = (1.0, 0.75, 0.5, 0.25, 0.0, -0.25, -0.5, -0.75)
#: A board of the map counts as not looked at when its height differs by this much (m)
#: from every spot looked at and every part of the place where things were seen.
LEVEL_APART = 0.1
#: Further looks a pick takes at boards of the map where nothing of the place was seen
#: (the top of a shelf), after the parts of the place where things were.
SEARCH_LEVELS = 2


def search_spots(
    symbol: Symbol, looked: NDArray[np.float64], most: int
) -> list[NDArray[np.float64]]:
    """Return up to most spots of the symbol's region to look at, each far from those before.

    The spots are the region's component means (where things of that place were seen or
    put down), the one farthest from every spot looked at first; a symbol without
    components (a box) has none.
    """
    means = getattr(symbol, "means", None)
    if means is None:
        return []
    points = np.asarray(means, dtype=np.float64).reshape(-1, 3)
    looked_at = [np.asarray(looked, dtype=np.float64)]
    spots: list[NDArray[np.float64]] = []
    for _ in range(most):
        distance = np.min([np.linalg.norm(points - q, axis=1) for q in looked_at], axis=0)
        k = int(np.argmax(distance))
        if float(distance[k]) < SEARCH_APART:
            break
        spots.append(points[k])
        looked_at.append(points[k])
    return spots


def map_levels(world: World, label: str, centre: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Return where an object of class label would rest on each board above or below centre.

    The map is asked (:meth:`~groundsym.world.World.check_on_map`: the furniture alone)
    at :data:`LEVEL_PROBES` over the same floor position; each board the arm reaches
    counts once, highest first. A shelf's top, where nothing was ever demonstrated, is
    one of them.
    """
    levels: list[NDArray[np.float64]] = []
    for rise in LEVEL_PROBES:
        point = np.asarray(centre, dtype=np.float64) + np.array([0.0, 0.0, rise])
        check = world.check_on_map(label, point)
        if check.position is None or not (check.supported and check.reachable):
            continue
        rest = np.asarray(check.position, dtype=np.float64)
        if all(abs(float(rest[2] - level[2])) > LEVEL_APART for level in levels):
            levels.append(rest)
    return levels


def search_levels(
    symbol: Symbol,
    levels: list[NDArray[np.float64]],
    looked: list[NDArray[np.float64]],
    most: int,
) -> list[NDArray[np.float64]]:
    """Return up to most of the map's levels at another height than any spot seen or looked at."""
    means = getattr(symbol, "means", None)
    heights = [float(q[2]) for q in looked]
    if means is not None:
        heights += [float(m[2]) for m in np.asarray(means, dtype=np.float64).reshape(-1, 3)]
    spots: list[NDArray[np.float64]] = []
    for level in levels:
        if len(spots) == most:
            break
        if all(abs(float(level[2]) - h) > LEVEL_APART for h in heights):
            spots.append(level)
            heights.append(float(level[2]))
    return spots


def pick(ctx: SkillContext, item: str, location: str, hand: str | None) -> SkillResult:
    """Go where the item is believed to be, look, and pick it up at its believed pose.

    From :data:`~executive.world_memory.ELSEWHERE` (a spot no symbol stands for) the
    robot goes by the position the item was last seen at.
    """
    memory = ctx.memory
    belief = memory.objects.get(item)
    cls = belief.cls if belief is not None else class_of(item)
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
        symbol: Symbol = memory.symbols.get(location)
        target = np.asarray(symbol.mean, dtype=np.float64)
        if belief is not None and belief.position is not None and belief.place == location:
            target = np.asarray(belief.position)
    perceptions: list[Perception] = []
    extra: list[Observation] = []
    seen_any = False
    outcome = Outcome.fail(FailureReason.UNREACHABLE, f"no stand reaches {item}")
    stand = None
    for stand in stands_near(ctx.world, target)[: ctx.stands_tried]:
        moved = go(ctx, stand)
        if not moved.success:
            outcome = moved
            if moved.reason in BASE_BLOCKED:
                continue  # this stand cannot be used: try the next one
            break
        by_prior = (
            location != ELSEWHERE
            and memory.place_of(item) == location
            and believed_position(ctx, item, location) is None
        )
        perception = look(ctx, target)
        perceptions.append(perception)
        seen = _seen(perception, item)
        if seen is None and _open_container(ctx, location, stand):
            # Its container, believed open, was seen closed at its own stand: opened now.
            perception = look(ctx, target)
            perceptions.append(perception)
            seen = _seen(perception, item)
        elif (
            seen is None
            and location != ELSEWHERE
            and (
                memory.place_of(item) != location or believed_position(ctx, item, location) is None
            )
            and open_here(ctx) is not None
        ):
            # Not in sight (nor ever seen here), but a drawer or door here is believed
            # closed: search inside it before giving the place up.
            memory.add_object(item, cls, at=location)
            perception = look(ctx, target)
            perceptions.append(perception)
            seen = _seen(perception, item)
        if seen is None and by_prior and believed_position(ctx, item, location) is None:
            # Believed here by a prior alone and not in sight: look at the other parts of
            # the place where things were seen, then at the map's other boards here (the
            # top of a shelf), before giving it up. (The first look has lowered the
            # belief here already when the place's centre was in view.)
            seen = _search(ctx, item, cls, location, target, perceptions)
        seen_any = seen_any or seen is not None
        if seen is None and memory.place_of(item) != location:
            # Looked where it should be and it is not there: the world memory moved it.
            outcome = Outcome.fail(
                FailureReason.NOT_FOUND,
                f"{item} is not at {location}: looked and did not see it "
                f"(now believed at {memory.place_of(item) or 'an unknown place'})",
            )
            break
        outcome = _reach(ctx, item, cls, location, stand, target, perceptions, extra)
        # Out of reach, or the arm would meet the furniture (no object to move aside):
        # another stand may still do.
        furniture = outcome.reason is FailureReason.COLLISION and outcome.obstacle is None
        if outcome.success or not (outcome.reason in RETRY_ELSEWHERE or furniture):
            break
    grasped = _grasped(ctx, outcome)
    if outcome.success and grasped == item:
        memory.picked(item, hand)
    elif outcome.success:
        # Something else came up at the item's believed pose: the hand says what it
        # holds, the item is probably not there, and the executive replans.
        held = grasped or "something"
        if grasped is not None:
            memory.picked(grasped, hand)
        if memory.place_of(item) == location:
            memory.missed(item, location)
        outcome = Outcome.fail(
            FailureReason.UNKNOWN,
            f"picked up {held} where {item} was believed, not {item}",
            observations=outcome.observations,
            duration=outcome.duration,
        )
    elif memory.place_of(item) == location and (
        outcome.reason is FailureReason.NOT_FOUND or not seen_any
    ):
        # Not seen there and not picked there: it is probably elsewhere.
        memory.missed(item, location)
    observations = tuple(extra) + tuple(outcome.observations)
    return SkillResult(outcome, observations, tuple(perceptions), (), stand)


def _search(
    ctx: SkillContext,
    item: str,
    cls: str,
    location: str,
    target: NDArray[np.float64],
    perceptions: list[Perception],
) -> Observation | None:
    """Look for the item at the other parts of location; return its sighting, or None.

    First where things of the place were seen (:func:`search_spots`), then the map's
    boards at other heights (:func:`search_levels`); it stops once the item is seen.
    """
    symbol = ctx.memory.symbols.get(location)
    looked = [np.asarray(target, dtype=np.float64)]

    def look_at(spots: list[NDArray[np.float64]]) -> Observation | None:
        for spot in spots:
            looked.append(spot)
            perception = look(ctx, spot)
            perceptions.append(perception)
            seen = _seen(perception, item)
            if seen is not None:
                return seen
        return None

    seen = look_at(search_spots(symbol, target, SEARCH_LOOKS))
    if seen is not None:
        return seen
    levels = map_levels(ctx.world, cls, np.asarray(symbol.mean, dtype=np.float64))
    return look_at(search_levels(symbol, levels, looked, SEARCH_LEVELS))


def _seen(perception: Perception, item: str) -> Observation | None:
    return next((o for o in perception.observations if o.object == item), None)


def believed_position(ctx: SkillContext, item: str, location: str) -> NDArray[np.float64] | None:
    """Return where the item is believed to be at location (3,), or None (only a prior).

    The position comes from the latest look or put-down that placed it there (the
    world memory keeps the freshest); an item believed at location by a prior alone
    has none.
    """
    entry = ctx.memory.objects.get(item)
    if entry is None or entry.position is None or entry.place != location:
        return None
    return np.asarray(entry.position, dtype=np.float64)


def _open_container(ctx: SkillContext, location: str, stand: str) -> bool:
    """Open location's door when it is believed closed and operated from stand; True if opened."""
    memory = ctx.memory
    door = memory.doors.get(location)
    if door is None or memory.accessible(location) or memory.door_stands.get(door) != stand:
        return False
    return ctx.world.holding() is None and open_door(ctx, door)


def _reach(
    ctx: SkillContext,
    item: str,
    cls: str,
    location: str,
    stand: str,
    target: NDArray[np.float64],
    perceptions: list[Perception],
    extra: list[Observation],
) -> Outcome:
    """Grasp the item at its believed pose from stand: once, then once more after a remedy.

    Refused as closed: the door of this stand's furniture is believed closed, opened,
    and the place looked at again. Blocked by a neighbour: it is moved aside. Nothing
    (or something else) at the believed pose: the belief there is lowered, the robot
    looks again and tries once more if it sees the item now.
    """
    memory = ctx.memory
    position = believed_position(ctx, item, location)
    if position is None:
        return Outcome.fail(
            FailureReason.NOT_FOUND,
            f"{item} has no believed position at {location} (only a prior): "
            "not reaching for it blindly",
        )
    outcome = ctx.world.pick(cls, position)
    if outcome.reason is FailureReason.CLOSED:
        # Behind a door or in a drawer found closed: believe it so, open it if it is
        # this stand's, look again, and try once more.
        door = memory.refused_closed(stand, position)
        if door is None or ctx.world.holding() is not None or not open_door(ctx, door):
            return outcome
        perceptions.append(look(ctx, target))
        position = believed_position(ctx, item, location)
        if position is None:
            return _not_seen_again(item, location, outcome)
        outcome = ctx.world.pick(cls, position)
    if outcome.reason is FailureReason.COLLISION:
        # Something stands in the way of the hand: move the neighbour nearest the
        # robot aside on the same place, then try once more.
        cleared = make_room(ctx, item, location, stand, outcome.obstacle)
        extra += cleared
        if not cleared:
            return outcome
        if ctx.world.current_stand() != stand:
            go(ctx, stand)  # it was set aside on another place
        position = believed_position(ctx, item, location)
        if position is None:
            return _not_seen_again(item, location, outcome)
        outcome = ctx.world.pick(cls, position)
    if outcome.reason is FailureReason.NOT_FOUND:
        # Nothing at the seen pose: a glimpse of part of the item (its top cut off by the
        # board above) puts its middle too low or high. Where the map rests a model of
        # its class under that point is where it can only be; try there once.
        rest = _resting_pose(ctx, cls, position)
        if rest is not None:
            outcome = ctx.world.pick(cls, rest)
    if outcome.reason in MISSED:
        # The belief at that pose was wrong (or the grasp slid off): lower it, look
        # again from here, and try once more if the item is seen now.
        place = memory.place_of(item)
        if place is not None:
            memory.missed(item, place)
        perception = look(ctx, target)
        perceptions.append(perception)
        position = believed_position(ctx, item, location)
        if _seen(perception, item) is None or position is None:
            return outcome
        outcome = ctx.world.pick(cls, position)
    return outcome


#: A resting pose nearer the believed one than this (m) is not worth another grasp.
REST_APART = 0.01


def _resting_pose(
    ctx: SkillContext, cls: str, position: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """Return where the map rests the class's model under position, when it differs; else None.

    Asked from ``ctx.lift`` above the believed pose, so the support found is the one
    the item stands on, not the board above it.
    """
    raised = np.asarray(position, dtype=np.float64) + np.array([0.0, 0.0, ctx.lift])
    check = ctx.world.check_on_map(cls, raised)
    rest = check.position
    if not check.supported or rest is None:
        return None
    rest = np.asarray(rest, dtype=np.float64)
    if float(np.linalg.norm(rest - position)) < REST_APART:
        return None
    return rest


def _not_seen_again(item: str, location: str, before: Outcome) -> Outcome:
    why = before.reason.value if before.reason is not None else "a failure"
    return Outcome.fail(
        FailureReason.NOT_FOUND,
        f"{item} is not at {location}: looked again after {why} and did not see it",
    )


def _grasped(ctx: SkillContext, outcome: Outcome) -> str | None:
    """Return the object a successful pick grasped, updating the memory of it; else None.

    The pickup observation names it (as perception identifies it), else the hand.
    """
    if not outcome.success:
        return None
    pickup = next((o for o in outcome.observations if o.action == "pickup"), None)
    if pickup is not None:
        if pickup.object not in ctx.memory.objects:
            ctx.memory.add_object(
                pickup.object,
                pickup.label,
                position=pickup.mean,
                time=pickup.time,
                spread=spread_of(pickup.cov),
            )
        return pickup.object
    return ctx.world.holding()


def make_room(
    ctx: SkillContext, item: str, location: str, stand: str, obstacle: str | None = None
) -> list[Observation]:
    """Move aside what may block the hand on its way to item; return the observations made.

    The object the world named as the obstacle is moved when it is on the same place;
    otherwise the candidates are the objects the robot knows on the way from its stand
    to the item (within ctx.clearance of that path, in the floor plane) or next to it,
    and the one nearest the stand is chosen (a world that names no obstacle leaves the
    robot these). It is grasped at its believed pose (what comes up is what is moved)
    and put down elsewhere on the same place (away from the item), or, with no room
    there, on the nearest other open place: then the world memory notes it as set aside
    (``set_aside``), and the episode puts it back once the item is gone. Nothing is done
    when there is no such object.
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
        and off_path(base[:2], goal, np.asarray(other.position[:2])) < ctx.clearance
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
    if where is None:  # pragma: no cover - candidates have believed positions
        return []
    taken = ctx.world.pick(memory.objects[blocker].cls, np.asarray(where))
    if not taken.success:
        if taken.reason in MISSED and memory.place_of(blocker) is not None:
            memory.missed(blocker, memory.place_of(blocker) or location)
        return []
    observations = list(taken.observations)
    # What came up is what is in the way now, whichever object it is.
    blocker = _grasped(ctx, taken) or blocker
    where = memory.objects[blocker].position if blocker in memory.objects else where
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
            rest, _ = sample_rest(
                ctx, target, cls, memory.symbols.get(target), blocker, keep_away=away
            )
            if rest is None:
                continue
            put = place_from_nearest_stand(ctx, rest)
            observations += list(put.observations)
            if not put.success and put.reason in REFUSED_THERE:
                look(ctx, rest)  # refused there: what is in the way, the belief learns
            if put.success:
                memory.released(
                    blocker, put.position if put.position is not None else rest, ctx.world.time()
                )
                if target != location:
                    memory.set_aside[blocker] = (location, item)
                return observations
            if ctx.world.holding() != blocker:
                memory.released(blocker, None, ctx.world.time())
                return observations
    finally:
        ctx.clearance = keep_clear
    if ctx.world.current_stand() != stand:
        go(ctx, stand)
    # Could not put it elsewhere here: put it back where it was.
    if where is None:  # pragma: no cover - neighbours have known positions
        return observations
    back = ctx.world.place(np.asarray(where))
    observations += list(back.observations)
    memory.released(blocker, back.position if back.success else None, ctx.world.time())
    return observations if back.success else []
