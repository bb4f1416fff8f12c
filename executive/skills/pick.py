"""The pickup skill: go where the item is believed to be, look, pick it up.

A pick looks inside a closed drawer or door at its stand when the item is not in
sight, opens what closes an unmodelled compartment, and moves a neighbour that blocks
the hand aside (:func:`make_room`).
"""

from __future__ import annotations

import numpy as np

from groundsym.observation import Observation
from groundsym.region import Symbol
from groundsym.world import FailureReason, Outcome, Perception

from ..world_memory import ELSEWHERE
from .context import (
    BASE_BLOCKED,
    RETRY_ELSEWHERE,
    SkillContext,
    SkillResult,
    go,
    look,
    off_path,
    open_here,
    stands_near,
)
from .putdown import place_from_nearest_stand, sample_rest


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
        perception = look(ctx, target)
        perceptions.append(perception)
        seen = next((o for o in perception.observations if o.object == item), None)
        if (
            seen is None
            and location != ELSEWHERE
            and memory.place_of(item) != location
            and open_here(ctx) is not None
        ):
            # Not in sight, but a drawer or door here was closed: look inside it first.
            memory.add_object(item, belief.cls if belief else None, at=location)
            perception = look(ctx, target)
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
            opened = open_here(ctx)
            if opened is not None:
                perceptions.append(look(ctx, target))
                outcome = ctx.world.pick(item)
        if outcome.reason is FailureReason.COLLISION:
            # Something stands in the way of the hand: move the neighbour nearest the
            # robot aside on the same place, then try once more.
            cleared = make_room(ctx, item, location, stand, outcome.obstacle)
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


def make_room(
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
            rest, _ = sample_rest(
                ctx, target, cls, memory.symbols.get(target), blocker, keep_away=away
            )
            if rest is None:
                continue
            put = place_from_nearest_stand(ctx, rest)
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
        go(ctx, stand)
    # Could not put it elsewhere here: put it back where it was.
    if where is None:  # pragma: no cover - neighbours have known positions
        return observations
    back = ctx.world.place(np.asarray(where))
    observations += list(back.observations)
    memory.released(blocker, back.position if back.success else None, ctx.world.time())
    return observations if back.success else []
