"""The skills that act in a World, and which PDDL action is which skill.

The skills ground a plan step in the world, acting only on what the robot sensed:
``pick`` goes to where the item is believed to be, looks, and grasps it at its believed
pose (:mod:`.pick`); ``place`` samples candidate positions from the location symbol's
region, lets the map (``check_on_map``) move each onto the support below and refuse
those that meet furniture, float or cannot be reached, refuses those too near an
object it believes there (a bounded number of attempts), and puts the item down at the
best accepted one, looking and sampling again when the world refuses it at the place
(:mod:`.putdown`); ``open``/``close`` operate the door tied to a container symbol
(:mod:`.articulate`). The world memory follows every action and look, doors included.
:mod:`.skill_map` says which action is which skill.
"""

from .articulate import articulate
from .context import (
    BASE_BLOCKED,
    RETRY_ELSEWHERE,
    Candidate,
    SkillContext,
    SkillResult,
    know_sizes,
    perceive,
    searched_from_here,
    stands_near,
)
from .dispatch import run_skill
from .pick import pick
from .putdown import place, room_for
from .skill_map import KITCHEN_SKILLS, Skill, SkillKind, SkillMap, SkillMapError

__all__ = [
    "BASE_BLOCKED",
    "KITCHEN_SKILLS",
    "RETRY_ELSEWHERE",
    "Candidate",
    "Skill",
    "SkillContext",
    "SkillKind",
    "SkillMap",
    "SkillMapError",
    "SkillResult",
    "articulate",
    "know_sizes",
    "perceive",
    "pick",
    "place",
    "room_for",
    "run_skill",
    "searched_from_here",
    "stands_near",
]
