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
    art = next((a for a in ctx.world.articulations() if a.name == door), None)
    if art is None:
        return SkillResult(Outcome.fail(FailureReason.UNKNOWN, f"the world has no {door!r}"))
    moved = go(ctx, art.stand)
    if not moved.success:
        return SkillResult(moved, stand=art.stand)
    outcome = ctx.world.open(door) if opening else ctx.world.close(door)
    if outcome.success:
        memory.open[location] = opening
    return SkillResult(outcome, outcome.observations, (), (), art.stand)
