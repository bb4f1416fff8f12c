"""Putdown sampling: region draws, the grid sweep over a crowded region, the room check."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from executive.skills import SkillContext, room_for
from executive.world_memory import WorldMemory
from groundsym.region import region_draws, region_grid
from groundsym.world import Articulation, FailureReason, PlacementCheck, StandPose


@dataclass(frozen=True, slots=True, eq=False)
class TwoBoards:
    """A region over two boards (heights 0.4 and 0.9 m), 10 × 5 cm spread in the floor plane."""

    name: str = "shelf"
    function: str = "on"
    mean: NDArray[np.float64] = field(default_factory=lambda: np.array([1.0, 2.0, 0.65]))
    cov: NDArray[np.float64] = field(default_factory=lambda: np.diag([0.10**2, 0.05**2, 0.25**2]))
    means: NDArray[np.float64] = field(
        default_factory=lambda: np.array([[0.95, 2.0, 0.4], [1.05, 2.0, 0.9], [1.0, 2.01, 0.92]])
    )

    def contains(self, position: NDArray[np.float64]) -> bool:
        offset = (np.asarray(position) - self.mean)[:2]
        return bool(offset @ np.linalg.inv(self.cov[:2, :2]) @ offset < 12.0)

    def sample(self, rng: np.random.Generator, n: int = 1) -> NDArray[np.float64]:
        picks = self.means[rng.integers(len(self.means), size=n)]
        return np.asarray(picks + rng.normal(0.0, 0.01, size=(n, 3)))


@dataclass
class Table:
    symbol: TwoBoards

    def names(self) -> tuple[str, ...]:
        return (self.symbol.name,)

    def get(self, name: str) -> TwoBoards:
        return self.symbol

    def locate(self, position: NDArray[np.float64]) -> str:
        return self.symbol.name if self.symbol.contains(position) else "unknown"


@dataclass
class OneGap:
    """A map whose only free spot is a gap 5 cm wide at ``gap`` on the upper board."""

    gap: NDArray[np.float64]
    asked: int = 0

    def stands(self) -> tuple[StandPose, ...]:
        return (StandPose("shelf", np.array([1.0, 1.3, 0.0]), 0.0),)

    def articulations(self) -> tuple[Articulation, ...]:
        return ()

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        self.asked += 1
        rest = np.array([position[0], position[1], 0.9])
        if np.linalg.norm(rest[:2] - self.gap[:2]) < 0.025:
            return PlacementCheck(True, True, True, rest)
        return PlacementCheck(True, False, True, rest, FailureReason.COLLISION, "furniture")

    def model_size(self, label: str) -> NDArray[np.float64]:
        return np.array([0.08, 0.08, 0.1])


def context(world: OneGap, attempts: int = 60, grid: int = 600) -> SkillContext:
    memory = WorldMemory(Table(TwoBoards()))
    return SkillContext(
        world,  # type: ignore[arg-type]
        memory,
        np.random.default_rng(0),
        attempts,
        grid_points=grid,
    )


def test_the_grid_covers_the_region_at_every_board_most_typical_first() -> None:
    symbol = TwoBoards()
    grid = region_grid(symbol, step=0.03, limit=600)
    assert 0 < len(grid) <= 600
    assert sorted({round(float(z), 2) for z in grid[:, 2]}) == [0.4, 0.9]  # 0.9 and 0.92 merge
    assert grid[:, 0].min() <= 1.0 - 0.22 and grid[:, 0].max() >= 1.0 + 0.22
    assert grid[:, 1].min() <= 2.0 - 0.1 and grid[:, 1].max() >= 2.0 + 0.1
    offset = grid[:, :2] - symbol.mean[:2]
    distance = np.einsum("ni,ij,nj->n", offset, np.linalg.inv(symbol.cov[:2, :2]), offset)
    assert np.all(np.diff(distance) >= -1e-12)
    # A limit thins the grid out rather than shrinking it.
    coarse = region_grid(symbol, step=0.03, limit=50)
    assert len(coarse) <= 50 and np.ptp(coarse[:, 0]) > 0.35


def test_widened_draws_keep_the_heights_things_were_put_at() -> None:
    draws = region_draws(TwoBoards(), np.random.default_rng(1), 200, 3.0)
    near_a_board = np.minimum(np.abs(draws[:, 2] - 0.4), np.abs(draws[:, 2] - 0.91))
    assert np.all(near_a_board < 0.05)
    assert np.ptp(draws[1::2, 0]) > np.ptp(draws[0::2, 0])  # wide in the floor plane


def test_a_narrow_gap_random_draws_miss_is_found_by_the_grid_sweep() -> None:
    gap = np.array([1.21, 2.09, 0.9])  # near the edge of the region: seldom drawn
    without = OneGap(gap)
    assert room_for(context(without, grid=0), "cup-1", "cup", "shelf") is None
    assert without.asked == 60
    world = OneGap(gap)
    rest = room_for(context(world), "cup-1", "cup", "shelf")
    assert rest is not None and np.linalg.norm(rest[:2] - gap[:2]) < 0.025
    assert 60 < world.asked <= 60 + 600
    # Nothing but the asking: no place the symbol does not stand for has room.
    assert room_for(context(OneGap(gap)), "cup-1", "cup", "drawer") is None


def test_a_pose_a_room_check_kept_is_tried_first_and_only_once() -> None:
    gap = np.array([1.21, 2.09, 0.9])
    world = OneGap(gap)
    ctx = context(world)
    ctx.memory.reserved["cup-1"] = ("shelf", gap)
    rest = room_for(ctx, "cup-1", "cup", "shelf")
    assert rest is not None and np.allclose(rest, gap) and world.asked == 1
    assert "cup-1" not in ctx.memory.reserved
    # Kept for another place, it is dropped and the place sampled as usual.
    ctx.memory.reserved["cup-1"] = ("counter", gap)
    ctx.grid_points = 0
    assert room_for(ctx, "cup-1", "cup", "shelf") is None  # random draws miss the gap
    assert "cup-1" not in ctx.memory.reserved
