"""The putdown skill: sample a pose from the location symbol's region, check it, put down.

Candidate positions come from the region (:func:`groundsym.region.region_draws`, in
ever wider rounds, then a grid sweep over it, :func:`groundsym.region.region_grid`, and
over the surface around it, :func:`groundsym.region.surface_grid`). The map
(:meth:`groundsym.world.World.check_on_map`) moves each onto the support below and
refuses those that float, meet furniture, cannot be reached or rest on another piece of
furniture than the one under the region's mean (a wide region may reach over the next
shelf along the wall); the robot's belief
refuses those too near an object it believes there (:func:`believed_in_the_way`); a
rest must be at the symbol (:func:`groundsym.region.rests_at`), keep the hand's way
clear and leave room beside the objects the robot knows of. The item goes down at the
best of the first accepted poses. Nothing in this is the world's truth: whether the
pose is really free is found out at the place, where the world may refuse the
put-down; then the robot looks there, its belief follows, and it samples again
(:attr:`SkillContext.place_retries` times). :func:`room_for` is the sampling as a dry run.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from groundsym.region import Symbol, region_draws, region_grid, rests_at, surface_grid
from groundsym.world import FailureReason, Outcome

from ..world_memory import spread_of
from .context import (
    BASE_BLOCKED,
    RETRY_ELSEWHERE,
    Candidate,
    SkillContext,
    SkillResult,
    go,
    look,
    off_path,
    size_of,
    stands_near,
)

#: Refusals at the place that say the belief about room there was wrong (look, resample).
REFUSED_THERE = frozenset(
    {
        FailureReason.OCCUPIED,
        FailureReason.COLLISION,
        FailureReason.NOT_SUPPORTED,
        FailureReason.CLOSED,
    }
)
#: Centimetre kept between two footprints beyond their radii and the belief's spread.
GAP = 0.01
#: How many standard deviations of a believed position a footprint is widened by.
SIGMAS = 2.0
#: A class whose shape model is this many times longer than wide is long and thin (a
#: knife): its footprint is its rectangle, not the disc around it.
LONG_THIN = 4.0
#: How far (m) past a rest the hand's way from the stand is taken to reach (the fingers
#: and the wrist beyond the object's middle), and how far above or below it an object
#: can be in that way: see :func:`in_the_arms_way`.
PAST_REST = 0.1
ARM_LEVEL = 0.2


def _closed_off_compartment(
    ctx: SkillContext, rest: NDArray[np.float64], location: str
) -> str | None:
    """Return why rest lies inside a drawer or door the robot may not fill, or None.

    The map holds every door and drawer open, so its support below may be the bottom of
    a drawer. A rest inside another place's compartment believed closed is refused
    ("drawer, believed closed": nothing can be put there); the location's own door is
    the plan's to open. A compartment tied to no symbol is refused even
    when believed open: the robot opens it only to take something out (the domain has
    no symbol for it), and an object put into it would be lost to the plan. The handle
    is the map's (the door closed); the state is the robot's belief.
    """
    memory = ctx.memory
    tied = set(memory.doors.values())
    for name, handle in sorted(memory.door_handles.items()):
        near = float(np.linalg.norm(rest[:2] - handle[:2])) < 0.35
        if not near or float(rest[2]) >= float(handle[2]) + 0.1:
            continue
        if name == memory.doors.get(location):
            continue
        if not memory.door_open.get(name, False):
            return f"{name}, believed closed"
        if name not in tied:
            return name
    return None


def model_size(ctx: SkillContext, label: str) -> NDArray[np.float64]:
    """Return the full size (3,) in m of the class's shape model (asked once, then kept)."""
    return size_of(ctx.world, ctx.memory, label)


def believed_in_the_way(
    ctx: SkillContext, item: str, label: str, rest: NDArray[np.float64]
) -> str | None:
    """Return an object the robot believes too near rest for item to go there, or None.

    Decision: each footprint is a disc of radius half the larger floor extent of its
    class's shape model (exact for the round things of a kitchen, a little short at a
    box's corners, which the physical check at the place catches). A believed object
    (confirmed, with a position, not in the hand) is in the way when the two discs,
    each widened by ``GAP`` and the other's ``SIGMAS`` standard deviations of belief,
    overlap in the floor plane and the two bodies overlap in height. When one of the
    two is long and thin (``LONG_THIN``: a knife), overlapping discs are looked at
    again as rectangles, widened the same way, in the frame of the stand nearest
    rest: a put-down lays an object along that stand's heading (a knife pointing away
    from the robot), so two knives lie side by side where their discs would not. An
    object lying otherwise (a person moved it) is found at the place, which refuses.
    """
    memory = ctx.memory
    size = model_size(ctx, label)
    radius, height = 0.5 * float(max(size[0], size[1])), float(size[2])
    held = set(memory.held.values())
    heading: NDArray[np.float64] | None = None
    for other, belief in sorted(memory.objects.items()):
        if other == item or other in held or belief.position is None or not belief.confirmed:
            continue
        theirs = model_size(ctx, belief.cls)
        margin = GAP + SIGMAS * belief.spread
        apart = radius + 0.5 * float(max(theirs[0], theirs[1])) + margin
        offset = belief.position[:2] - rest[:2]
        if float(np.linalg.norm(offset)) >= apart:
            continue
        if abs(float(belief.position[2] - rest[2])) >= 0.5 * (height + float(theirs[2])) + GAP:
            continue
        if _long_thin(size) or _long_thin(theirs):
            if heading is None:
                heading = _stand_heading(ctx, rest)
            along = abs(float(np.dot(offset, heading)))
            across = abs(float(heading[0] * offset[1] - heading[1] * offset[0]))
            if along >= 0.5 * float(size[1] + theirs[1]) + margin:
                continue
            if across >= 0.5 * float(size[0] + theirs[0]) + margin:
                continue
        return other
    return None


def in_the_arms_way(ctx: SkillContext, location: str, rest: NDArray[np.float64]) -> str | None:
    """Return an object the world named in a put-down's way at location that is in rest's.

    Decision: the arm's way to a rest is the floor-plane segment from the stand nearest
    it to ``PAST_REST`` beyond it. An object the world once named as what the arm would
    hit there (:attr:`WorldMemory.arm_in_the_way`, this task) is in the way of a rest
    when its believed position is within ``ctx.clearance`` of that segment and within
    ``ARM_LEVEL`` of the rest's height: the milk goes beside the dough or onto the board
    above it, not behind it again. Nothing else about the arm is judged from belief.
    """
    named = ctx.memory.arm_in_the_way.get(location)
    if not named:
        return None
    stand = next(s for s in ctx.world.stands() if s.name == stands_near(ctx.world, rest)[0])
    start = np.asarray(stand.position[:2], dtype=np.float64)
    way = np.asarray(rest[:2], dtype=np.float64) - start
    length = float(np.linalg.norm(way))
    end = start + way * (1.0 + PAST_REST / length) if length > 0 else start
    for other in sorted(named):
        belief = ctx.memory.objects.get(other)
        if belief is None or belief.position is None or other in ctx.memory.held.values():
            continue
        if abs(float(belief.position[2] - rest[2])) >= ARM_LEVEL:
            continue
        if off_path(start, end, np.asarray(belief.position[:2])) < ctx.clearance:
            return other
    return None


def _long_thin(size: NDArray[np.float64]) -> bool:
    """Return whether a shape model's floor extents are ``LONG_THIN`` times apart or more."""
    long_side, short_side = float(max(size[0], size[1])), float(min(size[0], size[1]))
    return long_side >= LONG_THIN * short_side


def _stand_heading(ctx: SkillContext, point: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the unit floor-plane heading (2,) of the stand nearest point."""
    nearest = stands_near(ctx.world, point)[0]
    yaw = next(s.yaw for s in ctx.world.stands() if s.name == nearest)
    return np.array([np.cos(yaw), np.sin(yaw)])


def place_from_nearest_stand(ctx: SkillContext, rest: NDArray[np.float64]) -> Outcome:
    """Put the held object at rest from the stand nearest it (going there first)."""
    stand = stands_near(ctx.world, rest)[0]
    moved = go(ctx, stand)
    if not moved.success:
        return moved
    return ctx.world.place(rest)


def sample_rest(
    ctx: SkillContext,
    name: str,
    label: str,
    symbol: Symbol,
    name_of_item: str = "",
    keep_away: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]] = (),
    avoid: Sequence[NDArray[np.float64]] = (),
) -> tuple[NDArray[np.float64] | None, list[Candidate]]:
    """Return an accepted resting position in the symbol's region (or None) and every candidate.

    A candidate is accepted by the map (``check_on_map``: support, furniture, reach)
    and by belief (:func:`believed_in_the_way`), never by the world's truth. Every
    candidate within ``ctx.clearance`` (floor plane) of a segment of ``keep_away``
    (the hand's way from a stand to an item) or of a point of ``avoid`` (poses refused
    at the place before) is refused, in every round.
    """
    candidates: list[Candidate] = []

    # Raised above the region before looking for the support below: more where the
    # region is tall (a few low putdowns pull its height under the surface), but never
    # by a whole shelf's height.
    cov = getattr(symbol, "cov", None)
    spread_z = 0.0 if cov is None else float(np.sqrt(np.asarray(cov)[2, 2]))
    lift = ctx.lift + min(2.0 * spread_z, 0.15)

    def _refused_by_belief(point: NDArray[np.float64]) -> tuple[str, str] | None:
        """Return (why, detail) when keep-away, earlier refusals or belief rule point out."""
        for start, end in keep_away:
            if off_path(start[:2], end[:2], point[:2]) < ctx.clearance:
                return "crowded", "keeps clear"
        for spot in avoid:
            if float(np.linalg.norm(np.asarray(spot)[:2] - point[:2])) < ctx.clearance:
                return "refused", "refused at the place before"
        believed = believed_in_the_way(ctx, name_of_item, label, point)
        if believed is not None:
            return "occupied", f"{believed} is believed there"
        blocking = in_the_arms_way(ctx, name, point)
        if blocking is not None:
            return "arm", f"{blocking} is in the arm's way"
        return None

    furniture: list[str] = []

    def region_furniture() -> str:
        """Return the furniture the map finds under the region's mean ("" for none)."""
        if not furniture:
            centre = np.asarray(symbol.mean, dtype=np.float64) + np.array([0.0, 0.0, lift])
            furniture.append(ctx.world.check_on_map(label, centre).support)
        return furniture[0]

    def accept(sample: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Return where the sample comes to rest when it is accepted, else None."""
        raised = np.asarray(sample, dtype=np.float64) + np.array([0.0, 0.0, lift])
        # What belief alone refuses is refused before the map is asked (its reach is the
        # costly part); the sample, at the region's height, stands for its rest here.
        early = _refused_by_belief(np.asarray(sample, dtype=np.float64))
        if early is not None:
            candidates.append(Candidate(raised, None, False, *early))
            return None
        check = ctx.world.check_on_map(label, raised)
        rest = check.position
        if not check.ok or rest is None:
            why = check.reason.value if check.reason is not None else "refused"
            if not check.supported:
                why = "not-supported"
            elif not check.free:
                why = "collision"  # the map's only obstacles are furniture
            elif not check.reachable:
                why = "unreachable"
            candidates.append(Candidate(raised, rest, False, why, check.message))
            return None
        # A wide region may reach over the next piece of furniture: a rest counts only
        # on the furniture the region stands for (the one under its mean, on the map).
        home = region_furniture() if check.support else ""
        if home and check.support != home:
            candidates.append(
                Candidate(raised, rest, False, "elsewhere", f"on {check.support}, not {home}")
            )
            return None
        for start, end in keep_away:
            if off_path(start[:2], end[:2], np.asarray(rest[:2])) < ctx.clearance:
                candidates.append(Candidate(raised, rest, False, "crowded", "keeps clear"))
                return None
        for point in avoid:
            if float(np.linalg.norm(np.asarray(point)[:2] - rest[:2])) < ctx.clearance:
                candidates.append(
                    Candidate(raised, rest, False, "refused", "refused at the place before")
                )
                return None
        believed = believed_in_the_way(ctx, name_of_item, label, rest)
        if believed is not None:
            candidates.append(
                Candidate(raised, rest, False, "occupied", f"{believed} is believed there")
            )
            return None
        blocking = in_the_arms_way(ctx, name, rest)
        if blocking is not None:
            candidates.append(
                Candidate(raised, rest, False, "arm", f"{blocking} is in the arm's way")
            )
            return None
        compartment = _closed_off_compartment(ctx, rest, name)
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
        # symbol at the region's own height.
        if not rests_at(symbol, name, ctx.memory.symbols, rest, ctx.height_tolerance):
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
        # over the region, most typical spots first, then over the rest of the surface
        # around it (a region learned from a few putdowns at one spot is narrower than
        # its place), nearest first, until one is accepted.
        sweeps = (
            region_grid(symbol, ctx.grid_step, ctx.grid_points),
            surface_grid(symbol, ctx.reach_around, ctx.grid_step, ctx.grid_points),
        )
        for draw in (d for sweep in sweeps for d in sweep):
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
    rest, _ = sample_rest(ctx, location, label, ctx.memory.symbols.get(location), item)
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


def place(ctx: SkillContext, item: str, location: str, hand: str | None) -> SkillResult:
    """Sample a pose in the location's region the map and belief allow, and put the item there.

    The world checks the put-down physically at the place. Refused there (occupied,
    colliding, unsupported, or in a compartment found closed), the robot looks at the
    refused pose from its stand, its belief follows what it sees, and it samples again
    away from the refused poses, up to ``ctx.place_retries`` more times; an object the
    world names as what the arm would hit is kept out of the arm's way from then on
    (:func:`in_the_arms_way`). A refusal
    because the location itself is closed ends the step (the plan must open it, with
    the hand free).
    """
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
    symbol: Symbol = memory.symbols.get(location)
    label = memory.objects[item].cls if item in memory.objects else item
    # Each putdown of this item that found no pose earns the next one more attempts.
    tries = memory.place_failures.get(item, 0)
    refused: list[NDArray[np.float64]] = []
    candidates: list[Candidate] = []
    perceptions = []
    observations: list[Any] = []
    outcome: Outcome | None = None
    stand = None
    for _ in range(1 + ctx.place_retries):
        base_attempts = ctx.place_attempts
        ctx.place_attempts = base_attempts * (1 + min(tries, 3))
        try:
            rest, sampled = sample_rest(ctx, location, label, symbol, item, avoid=refused)
        finally:
            ctx.place_attempts = base_attempts
        candidates += sampled
        if rest is None:
            break
        outcome, stand = _put_down(ctx, location, rest)
        observations += outcome.observations
        if outcome.success or ctx.world.holding() != item or outcome.reason not in REFUSED_THERE:
            break
        # Refused at the place: what the robot believed there was wrong. Look at it.
        blocker = outcome.obstacle if outcome.reason is FailureReason.COLLISION else None
        if blocker is not None and blocker in memory.objects:
            memory.arm_in_the_way.setdefault(location, set()).add(blocker)
        perceptions.append(look(ctx, rest))
        refused.append(rest)
        if outcome.reason is FailureReason.CLOSED:
            door = memory.refused_closed(stand, rest)
            if door is not None and door == memory.doors.get(location):
                break  # the place itself is closed: the plan must open it
    if outcome is None:
        memory.place_failures[item] = tries + 1
        return SkillResult(
            _no_pose(item, location, candidates), candidates=tuple(candidates), no_room=True
        )
    if outcome.success:
        putdown = next((o for o in outcome.observations if o.action == "putdown"), None)
        at = outcome.position
        if at is None:
            at = putdown.mean if putdown is not None else refused[-1] if refused else None
        memory.released(
            item,
            at,
            ctx.world.time(),
            hand,
            spread=0.0 if putdown is None else spread_of(putdown.cov),
        )
    elif ctx.world.holding() != item:
        # It left the hand (slipped): where it is now, only looking can tell.
        memory.released(item, None, ctx.world.time(), hand)
    no_room = (
        not outcome.success
        and ctx.world.holding() == item
        and outcome.reason in (REFUSED_THERE - {FailureReason.CLOSED})
    )
    return SkillResult(
        outcome,
        tuple(observations),
        tuple(perceptions),
        tuple(candidates),
        stand,
        no_room=no_room,
    )


def _put_down(
    ctx: SkillContext, location: str, rest: NDArray[np.float64]
) -> tuple[Outcome, str | None]:
    """Put the held item at rest from the stands nearest it; return the outcome and the stand."""
    outcome = Outcome.fail(FailureReason.UNREACHABLE, f"no stand reaches {location}")
    stand = None
    for stand in stands_near(ctx.world, rest)[: ctx.stands_tried]:
        moved = go(ctx, stand)
        if not moved.success:
            outcome = moved
            if moved.reason in BASE_BLOCKED:
                continue  # this stand cannot be used: try the next one
            break
        outcome = ctx.world.place(rest)
        if outcome.success or outcome.reason not in RETRY_ELSEWHERE:
            break
    return outcome, stand


def _no_pose(item: str, location: str, candidates: Sequence[Candidate]) -> Outcome:
    """Return the failure of a putdown for which no candidate pose was accepted."""
    reasons = Counter(c.why for c in candidates)
    common = ", ".join(f"{why} ×{n}" for why, n in reasons.most_common(3)) or "no candidates"
    reason = {
        "occupied": FailureReason.OCCUPIED,
        "not-supported": FailureReason.NOT_SUPPORTED,
        "unreachable": FailureReason.UNREACHABLE,
        "collision": FailureReason.COLLISION,
    }.get(reasons.most_common(1)[0][0] if reasons else "", FailureReason.UNKNOWN)
    return Outcome.fail(
        reason,
        f"no pose for {item} in the region of {location} was accepted after "
        f"{len(candidates)} attempts ({common})",
    )
