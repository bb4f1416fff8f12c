"""Run one plan step's skill: the step's arguments by role, then the skill."""

from __future__ import annotations

from groundsym.world import Outcome

from .articulate import articulate
from .context import SkillContext, SkillResult
from .pick import pick
from .putdown import place
from .skill_map import Skill, SkillKind, SkillMapError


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
