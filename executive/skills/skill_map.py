"""Which PDDL action is which skill: the skill map of a domain.

A :class:`SkillMap` says, for each action of a domain, which skill runs it and which
of the action's parameters is the item, the location and the hand. The map for
``domains/kitchen.pddl`` ships as :data:`KITCHEN_SKILLS`; a user writes one for another
domain (in code, or as a TOML table: ``[actions.putdown_to_region] skill = "place"
item = 1 location = 2``, parameters counted from 0).
"""

from __future__ import annotations

import enum
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from groundsym.errors import InputError, UnknownNameError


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
