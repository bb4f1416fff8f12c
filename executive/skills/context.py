"""What every skill acts with and returns, and the moves they share: go, look, open a door.

A :class:`SkillContext` holds the world, the world memory, the random generator and
the bounds of the skills; a :class:`SkillResult` is the world's outcome with the robot's
own observations, what it saw and, for a putdown, every :class:`Candidate` pose it tried.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from groundsym.errors import GroundsymError
from groundsym.observation import Observation
from groundsym.world import FailureReason, Outcome, Perception, World

from ..world_memory import WorldMemory


@dataclass(frozen=True, slots=True, eq=False)
class Candidate:
    """A sampled putdown position, where the placement check put it, and whether it passed."""

    sample: NDArray[np.float64]
    rest: NDArray[np.float64] | None
    accepted: bool
    why: str
    detail: str = ""

    def to_json(self) -> dict[str, Any]:
        """Return the candidate as a JSON object."""
        return {
            "sample": [round(float(v), 4) for v in self.sample],
            "rest": None if self.rest is None else [round(float(v), 4) for v in self.rest],
            "accepted": self.accepted,
            "why": self.why,
            "detail": self.detail,
        }


@dataclass(frozen=True, slots=True, eq=False)
class SkillResult:
    """What a skill did: the world's outcome, the robot's own observations, what it saw.

    ``no_room`` says a putdown found no room at its place: no pose was accepted, or
    every pose tried was refused there (occupied, colliding, unsupported).
    """

    outcome: Outcome
    observations: tuple[Observation, ...] = ()
    perceptions: tuple[Perception, ...] = ()
    candidates: tuple[Candidate, ...] = ()
    stand: str | None = None
    no_room: bool = False

    @property
    def success(self) -> bool:
        """Return True when the skill succeeded."""
        return self.outcome.success


@dataclass(slots=True)
class SkillContext:
    """What skills act with: the world, the world memory, a random generator, the bounds."""

    world: World
    memory: WorldMemory
    rng: np.random.Generator
    place_attempts: int = 60
    lift: float = 0.05  # candidates are raised this much (m) before looking for the support
    spread: float = 2.0  # half the candidates come from the region's Gaussian widened so
    choose_among: int = 4  # accepted putdown poses to choose the best reachable one from
    clearance: float = 0.12  # m kept between a putdown and the objects the robot knows of
    reach_around: float = 0.45  # m: radius of the last round of putdown candidates
    grid_step: float = 0.03  # m between the grid points swept when no draw was accepted
    grid_points: int = 600  # at most this many grid points (0: no sweep)
    height_tolerance: float = 0.08  # m: a rest outside the region stays this near its height
    stands_tried: int = 3  # on an unreachable target, try this many stands nearest to it
    place_retries: int = 4  # a putdown refused at the place: look, resample, try this often more
    perceived: Callable[[Perception], None] | None = field(default=None)


def stands_near(world: World, point: NDArray[np.float64]) -> list[str]:
    """Return the world's stand names, nearest (in the floor plane) to point first."""
    stands = list(world.stands())
    stands.sort(key=lambda s: (float(np.linalg.norm(s.position[:2] - point[:2])), s.name))
    return [s.name for s in stands]


def go(ctx: SkillContext, stand: str) -> Outcome:
    if ctx.world.current_stand() == stand:
        return Outcome.ok()
    return ctx.world.move_to(stand)


def searched_from_here(world: World, memory: WorldMemory) -> Callable[[str], bool]:
    """Return a test: is a symbol's place served by the stand the robot is at?"""
    here = world.current_stand()

    def test(symbol: str) -> bool:
        mean = np.asarray(memory.symbols.get(symbol).mean, dtype=np.float64)
        return here is not None and stands_near(world, mean)[0] == here

    return test


def size_of(world: World, memory: WorldMemory, label: str) -> NDArray[np.float64]:
    """Return the full size (3,) in m of the class's shape model (asked once, then kept)."""
    size = memory.sizes.get(label)
    if size is None:
        size = np.asarray(world.model_size(label), dtype=np.float64)
        memory.sizes[label] = size
    return size


def know_sizes(world: World, memory: WorldMemory) -> None:
    """Ask the world once for the shape model's size of every class the memory holds.

    The memory needs them to judge whether an object's last known position was in view
    (:meth:`executive.world_memory.WorldMemory.in_sight`). A class the world has no model
    of is left out (its centre alone decides).
    """
    for entry in memory.objects.values():
        if entry.cls in memory.no_size:
            continue
        try:
            size_of(world, memory, entry.cls)
        except (GroundsymError, KeyError, ValueError):
            memory.no_size.add(entry.cls)


#: How many looks from one pose before an object whose known position was in view is
#: believed gone: a detector that misses one object in ten misses it three times running
#: once in a thousand.
LOOKS = 3


def perceive(
    world: World, memory: WorldMemory, target: NDArray[np.float64] | None
) -> tuple[Perception, dict[str, bool]]:
    """Look at target and update the memory; return the perception and the doors seen.

    A detector misses things now and then: while the looks missed an object whose known
    position was in view (:meth:`~executive.world_memory.WorldMemory.unseen_in_view`),
    the robot looks again from the same pose, up to :data:`LOOKS` looks in all, and what
    a later look sees of the objects the earlier ones missed is added. Only an object
    no look showed is believed gone from there.
    """
    perception = world.perceive(target)
    doors = memory.saw_doors(perception)
    know_sizes(world, memory)
    searched = searched_from_here(world, memory)
    for _ in range(LOOKS - 1):
        if not memory.unseen_in_view(perception, searched):
            break
        again = world.perceive(target)
        doors |= memory.saw_doors(again)
        before = {o.object for o in perception.observations}
        perception = Perception(
            perception.observations
            + tuple(o for o in again.observations if o.object not in before),
            perception.views,
            perception.articulations,
        )
    memory.perceived(perception, searched)
    return perception, doors


def look(ctx: SkillContext, target: NDArray[np.float64] | None) -> Perception:
    perception, _doors = perceive(ctx.world, ctx.memory, target)
    if ctx.perceived is not None:
        ctx.perceived(perception)
    return perception


#: Failures after which the same action is tried from the next stand.
RETRY_ELSEWHERE = frozenset({FailureReason.UNREACHABLE, FailureReason.NOT_AT_STAND})
#: Failures of a base motion after which another stand may still do.
BASE_BLOCKED = frozenset({FailureReason.COLLISION, FailureReason.UNREACHABLE})


def open_door(ctx: SkillContext, articulation: str) -> bool:
    """Open an articulation from the current stand; return True when it is open now.

    Success (also "already open") makes it believed open; an articulation tied to no
    symbol is remembered as opened outside the plan (closed again at the end).
    """
    if not ctx.world.open(articulation).success:
        return False
    ctx.memory.believe_door(articulation, True)
    if not ctx.memory.tied_to(articulation):
        ctx.memory.opened_extra.add(articulation)
    return True


def open_here(ctx: SkillContext) -> str | None:
    """Open an articulation operated from the current stand believed closed; return it, or None."""
    here = ctx.world.current_stand()
    for name, stand in sorted(ctx.memory.door_stands.items()):
        if stand == here and not ctx.memory.door_open.get(name, False) and open_door(ctx, name):
            return name
    return None


def off_path(
    start: NDArray[np.float64], end: NDArray[np.float64], point: NDArray[np.float64]
) -> float:
    """Return the distance (m) from point to the segment start-end, all (2,) in the floor plane."""
    along = end - start
    length = float(along @ along)
    t = 0.0 if length == 0 else float(np.clip((point - start) @ along / length, 0.0, 1.0))
    return float(np.linalg.norm(point - (start + t * along)))
