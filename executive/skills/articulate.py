"""The open and close skills: operate the door or drawer tied to a container symbol."""

from __future__ import annotations

from groundsym.world import FailureReason, Outcome

from .context import SkillContext, SkillResult, go


def articulate(ctx: SkillContext, location: str, opening: bool) -> SkillResult:
    """Open or close the door tied to a container symbol (nothing to do without a door)."""
    memory = ctx.memory
    door = memory.doors.get(location)
    verb = "open" if opening else "close"
    if door is None:
        memory.open[location] = opening
        return SkillResult(Outcome.ok(f"{location} has no door to {verb}"))
    stand = memory.door_stands.get(door)
    if stand is None:
        return SkillResult(Outcome.fail(FailureReason.UNKNOWN, f"the map has no {door!r}"))
    moved = go(ctx, stand)
    if not moved.success:
        return SkillResult(moved, stand=stand)
    outcome = ctx.world.open(door) if opening else ctx.world.close(door)
    if outcome.success:
        # Done, or found so already: either way the robot now knows its state.
        memory.believe_door(door, opening)
    return SkillResult(outcome, outcome.observations, (), (), stand)
