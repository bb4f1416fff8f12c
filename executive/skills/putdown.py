"""The putdown skill: sample a pose from the location symbol's region, check it, put down.

Candidate positions come from the region (:func:`groundsym.region.region_draws`, in
ever wider rounds, then a grid sweep, :func:`groundsym.region.region_grid`); the
world's placement check moves each onto the support below and refuses those that
collide, float or cannot be reached; a rest must be at the symbol
(:func:`groundsym.region.rests_at`), keep the hand's way clear and leave room beside
the objects the robot knows of. The item goes down at the best of the first accepted
poses. :func:`room_for` is the same sampling as a dry run.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from groundsym.region import Symbol, region_draws, region_grid, rests_at
from groundsym.world import FailureReason, Outcome

from .context import (
    BASE_BLOCKED,
    RETRY_ELSEWHERE,
    Candidate,
    SkillContext,
    SkillResult,
    go,
    off_path,
    stands_near,
)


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
            if off_path(start[:2], end[:2], np.asarray(rest[:2])) < ctx.clearance:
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
    symbol: Symbol = memory.symbols.get(location)
    label = memory.objects[item].cls if item in memory.objects else item
    # Each putdown of this item that found no pose earns the next one more attempts.
    tries = memory.place_failures.get(item, 0)
    base_attempts = ctx.place_attempts
    ctx.place_attempts = base_attempts * (1 + min(tries, 3))
    try:
        rest, candidates = sample_rest(ctx, location, label, symbol, item)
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
        moved = go(ctx, stand)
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
