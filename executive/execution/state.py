"""The state of one episode: its goals, its counts and what the replanning decisions remember."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from groundsym.pddl.plan import Goal

from .monitor import Discrepancy
from .report import EpisodeStatus


@dataclass(slots=True)
class EpisodeState:
    """What an episode keeps while it runs (mutable: the loop updates it).

    ``goals`` are fixed when the episode starts but for re-homing; ``signatures`` count
    each discrepancy's return since a goal was last gained (``best_unmet`` goals unmet
    at best); ``full`` counts the putdowns that found no pose per (item, place) and
    ``searches`` the picks that did not find their item where it was believed;
    ``deferred`` maps a goal to the goal it waits for (an item's, until a neighbour
    made room for it). ``put_backs`` maps the goal that puts a set-aside object back
    to the place it was set down at (where it stays when its own place has no room).
    ``failed``, ``lost`` and ``blocked`` are what the last step found: the (item, place)
    of a putdown with no pose, the item a pick did not find, the (item, obstacle) of a
    pick the world refused because it would hit the object named. ``unfound`` are the
    goals of objects memory held at the cleared place that the first looks found
    nowhere (by object): each is dropped once its object is searched for in vain too
    often (``misses`` counts the searches).
    """

    task: str
    goals: tuple[Goal, ...] = ()
    first_record: int = 0
    best_unmet: int = 0
    discrepancies: list[Discrepancy] = field(default_factory=list)
    signatures: dict[tuple[Any, ...], int] = field(default_factory=dict)
    steps: int = 0
    looks: int = 0
    plans: int = 0
    replans: int = 0
    swept: bool = False
    resurveyed: bool = False
    full: dict[tuple[str, str], int] = field(default_factory=dict)
    searches: dict[str, int] = field(default_factory=dict)
    deferred: dict[Goal, Goal] = field(default_factory=dict)
    put_backs: dict[Goal, str] = field(default_factory=dict)
    unfound: dict[str, Goal] = field(default_factory=dict)
    misses: dict[str, int] = field(default_factory=dict)
    failed: tuple[str, str] | None = None
    lost: str | None = None
    blocked: tuple[str, str] | None = None
    status: EpisodeStatus = EpisodeStatus.REACHED
    message: str = ""

    def end(self, status: EpisodeStatus, message: str) -> None:
        """Set how the episode ends and why."""
        self.status = status
        self.message = message
