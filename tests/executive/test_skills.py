"""The skills: putdown sampling (region draws, the grid sweep, the room check on the map
and from belief), picks at the believed pose, put-downs checked at the place."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pytest
from numpy.typing import NDArray
from scripted_world import (
    BoxSymbol,
    BoxSymbols,
    Failure,
    ScriptedWorld,
    at,
    box_symbols,
    world,
)

from executive.skills import SkillContext, pick, place, room_for
from executive.skills.context import look, off_path
from executive.skills.putdown import believed_in_the_way, sample_rest
from executive.world_memory import WorldMemory
from groundsym.region import region_draws, region_grid, surface_grid
from groundsym.world import (
    Articulation,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
)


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


def test_the_surface_grid_sweeps_the_disc_around_a_region_beyond_its_own_grid() -> None:
    symbol = TwoBoards()
    around = surface_grid(symbol, radius=0.45, step=0.03, limit=600)
    assert 0 < len(around) <= 600
    offset = around[:, :2] - symbol.mean[:2]
    distance = np.hypot(offset[:, 0], offset[:, 1])
    assert distance.max() <= 0.45 + 1e-9 and np.all(np.diff(distance) >= -1e-12)
    # none of the points the region's own grid covers (± 2.5 standard deviations)
    assert np.all((np.abs(offset[:, 0]) > 0.25) | (np.abs(offset[:, 1]) > 0.125))
    assert sorted({round(float(z), 2) for z in around[:, 2]}) == [0.4, 0.9]


def test_a_free_spot_beyond_a_narrow_region_is_found_by_the_surface_sweep() -> None:
    gap = np.array([1.0, 2.16, 0.9])  # at the symbol (3.2 sd) but off the region's grid
    assert not np.any(np.all(np.abs(region_grid(TwoBoards())[:, :2] - gap[:2]) < 0.025, axis=1))
    without = OneGap(gap)
    ctx = context(without, grid=0)
    assert room_for(ctx, "cup-1", "cup", "shelf") is None
    world = OneGap(gap)
    rest = room_for(context(world), "cup-1", "cup", "shelf")
    assert rest is not None and np.linalg.norm(rest[:2] - gap[:2]) < 0.025
    assert world.asked > 60 + len(region_grid(TwoBoards()))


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


# -- the skills against the scripted world: acting on belief, finding out at the place ------


def scripted(w: ScriptedWorld) -> SkillContext:
    """A skill context on the scripted kitchen, the robot believing what it was given."""
    memory = WorldMemory(box_symbols(w.places))
    memory.tie_doors(w.articulations())
    return SkillContext(w, memory, np.random.default_rng(0))


def test_two_knives_lie_side_by_side_where_their_discs_would_overlap() -> None:
    # A knife is 17 cm long and 2 cm wide; put down, it points along its stand's heading
    # (+y here). 6 cm across, the rectangles are apart; 6 cm along, they overlap.
    w = world({}, sizes={"knife": (0.022, 0.17, 0.02)})
    ctx = scripted(w)
    spot = at(w.places, "table")
    ctx.memory.add_object("knife-2", "knife", position=spot)
    assert believed_in_the_way(ctx, "knife-1", "knife", spot + np.array([0.06, 0.0, 0.0])) is None
    assert (
        believed_in_the_way(ctx, "knife-1", "knife", spot + np.array([0.0, 0.06, 0.0])) == "knife-2"
    )
    # Beside a cup (8 cm across), the knife's rectangle meets the cup's square.
    ctx.memory.add_object("cup-1", "cup", position=spot + np.array([0.3, 0.0, 0.0]))
    beside_cup = spot + np.array([0.3 - 0.04, 0.05, 0.0])
    assert believed_in_the_way(ctx, "knife-1", "knife", beside_cup) == "cup-1"
    assert (
        believed_in_the_way(ctx, "knife-1", "knife", spot + np.array([0.3 - 0.065, 0.0, 0.0]))
        is None
    )


@dataclass
class TwoPieces(ScriptedWorld):
    """The scripted kitchen whose map says the shelf's right part is another piece, shelf2."""

    cut: float = 0.0

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        check = super().check_on_map(label, position)
        if check.position is None:
            return check
        piece = "shelf2" if float(check.position[0]) > self.cut else "shelf"
        return dataclasses.replace(check, support=piece)


def test_a_rest_counts_only_on_the_furniture_under_the_region_mean() -> None:
    # A wide shelf region reaches over the next piece along the wall: a spot there is
    # supported and reachable, but not on the shelf the region was learned on.
    w = world({})
    mean = np.asarray(box_symbols(w.places).get("shelf").mean, dtype=np.float64)
    w = TwoPieces(w.places, w.positions, cut=float(mean[0]) + 0.02)
    ctx = scripted(w)
    for _ in range(5):
        rest, candidates = sample_rest(
            ctx, "shelf", "cup", ctx.memory.symbols.get("shelf"), "cup-1"
        )
        assert rest is not None and float(rest[0]) <= w.cut
        accepted = [c.rest for c in candidates if c.accepted and c.rest is not None]
        assert accepted and all(float(r[0]) <= w.cut for r in accepted)
    elsewhere = [c for c in candidates if c.why == "elsewhere"]
    assert elsewhere and {c.detail for c in elsewhere} == {"on shelf2, not shelf"}


@dataclass
class MilkInFront(ScriptedWorld):
    """The scripted kitchen whose arm cannot get past the milk to a spot behind it."""

    refusals: int = 0

    def place(self, position: NDArray[np.float64]) -> Outcome:
        milk, p = self.positions["milk-1"], np.asarray(position)
        stand = self.place_named("shelf").stand_position[:2]
        if self.hand is not None and p[1] > milk[1] and off_path(stand, p[:2], milk[:2]) < 0.1:
            self.refusals += 1
            return Outcome.fail(
                FailureReason.COLLISION, "the arm would collide with milk-1", obstacle="milk-1"
            )
        return super().place(position)


@pytest.mark.parametrize("remember", [True, False])
def test_an_object_named_in_the_arms_way_is_kept_out_of_it(remember: bool) -> None:
    # The milk stands at the front middle of the shelf between two bottles. Once the world
    # has said the arm would hit it on the way behind it, no later put-down there tries
    # behind it again.
    w = world({})
    front = at(w.places, "shelf") + np.array([0.0, -0.12, 0.0])
    shelf = {"juice-1": -0.22, "milk-1": 0.0, "beer-1": 0.22}
    w = MilkInFront(w.places, {n: front + np.array([dx, 0.0, 0.0]) for n, dx in shelf.items()})
    ctx = scripted(w)
    for name in shelf:
        ctx.memory.add_object(name, name.split("-")[0], position=w.positions[name])
    w.move_to("shelf-stand")
    for i in range(8):
        w.hand, w.positions[f"cup-{i}"], w.labels[f"cup-{i}"] = f"cup-{i}", np.zeros(3), "cup"
        ctx.memory.add_object(f"cup-{i}", "cup")
        ctx.memory.picked(f"cup-{i}")
        result = place(ctx, f"cup-{i}", "shelf", None)
        assert result.success, result.outcome.message
        ctx.memory.objects.pop(f"cup-{i}")  # out of the way of the next put-down
        w.positions.pop(f"cup-{i}")
        if not remember:
            ctx.memory.arm_in_the_way.clear()
    if remember:
        assert w.refusals == 1 and ctx.memory.arm_in_the_way == {"shelf": {"milk-1"}}
    else:  # each put-down is refused behind the milk once more
        assert w.refusals > 1


def test_room_at_an_unseen_place_is_judged_from_belief_not_truth() -> None:
    # A pot the robot never saw takes the whole shelf: the belief has room there.
    w = world({"pot-1": "shelf"}, sizes={"pot": (0.7, 0.5, 0.2)})
    ctx = scripted(w)
    rest = room_for(ctx, "cup-1", "cup", "shelf")
    assert rest is not None and w.place_named("shelf").holds(rest)
    assert w.trace == []  # nothing moved, nothing looked: the map and the belief alone
    # A pot believed there that is truly gone: every spot of the shelf is refused.
    w = world({}, sizes={"pot": (0.7, 0.5, 0.2)})
    ctx = scripted(w)
    ctx.memory.add_object("pot-1", "pot", position=at(w.places, "shelf"))
    ctx.grid_points = 50
    rest, candidates = sample_rest(ctx, "shelf", "cup", ctx.memory.symbols.get("shelf"), "cup-1")
    assert rest is None
    occupied = [c for c in candidates if c.why == "occupied"]
    assert occupied and {c.detail for c in occupied} == {"pot-1 is believed there"}


def test_a_believed_footprint_is_widened_by_its_spread() -> None:
    w = world({})
    ctx = scripted(w)
    spot = at(w.places, "table")
    beside = spot + np.array([0.11, 0.0, 0.0])  # 8 cm + 1 cm apart, and 2 cm to spare
    ctx.memory.add_object("cup-2", "cup", position=spot)
    assert believed_in_the_way(ctx, "cup-1", "cup", beside) is None
    ctx.memory.add_object("cup-2", "cup", position=spot, spread=0.02)
    assert believed_in_the_way(ctx, "cup-1", "cup", beside) == "cup-2"
    # A board above is no obstacle; a prior without a position is none either.
    assert believed_in_the_way(ctx, "cup-1", "cup", spot + np.array([0.0, 0.0, 0.3])) is None
    ctx.memory.add_object("cup-2", "cup", at="table")
    assert believed_in_the_way(ctx, "cup-1", "cup", spot) is None


def test_a_pick_at_a_stale_pose_fails_and_lowers_the_belief() -> None:
    # The cup was put down at `old` and moved 15 cm since; the camera sees nothing.
    w = world({"cup-1": "table"}, dark=True)
    ctx = scripted(w)
    old = w.positions["cup-1"].copy()
    w.positions["cup-1"] = old + np.array([0.15, 0.0, 0.0])
    ctx.memory.add_object("cup-1", "cup", position=old)
    result = pick(ctx, "cup-1", "table", "hand")
    assert result.outcome.reason is FailureReason.NOT_FOUND
    assert [(label, p.tolist()) for label, p in w.picked_at] == [("cup", old.tolist())]
    assert ctx.memory.place_of("cup-1") != "table"
    assert ctx.memory.objects["cup-1"].belief["table"] < 0.02
    assert ctx.memory.objects["cup-1"].position is None and w.hand is None
    # With the camera back, a look sees it: the next pick grasps it where it was seen.
    w.dark = False
    ctx.memory.add_object("cup-1", "cup", at="table")
    result = pick(ctx, "cup-1", "table", "hand")
    assert result.success and w.hand == "cup-1" and ctx.memory.held["hand"] == "cup-1"
    assert np.allclose(w.picked_at[-1][1], w.positions["cup-1"])


def test_an_item_known_by_a_prior_alone_is_not_reached_for_blindly() -> None:
    w = world({"cup-1": "table"}, dark=True)
    ctx = scripted(w)
    ctx.memory.add_object("cup-1", "cup", at="table")  # no position
    result = pick(ctx, "cup-1", "table", "hand")
    assert result.outcome.reason is FailureReason.NOT_FOUND
    assert "only a prior" in result.outcome.message
    assert w.picked_at == []


@dataclass(frozen=True, slots=True)
class Boards(BoxSymbol):
    """A box symbol whose region has components at spots (two boards of a shelf).

    Its middle (``mean``) is hidden from the camera, as behind a shelf's upper board: a
    look there that misses the item proves nothing, and it stays believed there.
    """

    spots: tuple[tuple[float, float, float], ...] = ()

    @property
    def means(self) -> NDArray[np.float64]:
        return np.array(self.spots, dtype=np.float64).reshape(-1, 3)

    @property
    def mean(self) -> NDArray[np.float64]:
        return np.array([8.0, 0.2, 40.0])  # out of every view of the scripted kitchen


def test_an_item_known_by_a_prior_alone_is_looked_for_at_the_other_parts_of_its_place() -> None:
    # The camera sees only 0.2 m around where it looks; the cup stands on the shelf's
    # upper board, 0.25 m from the place's middle, where cups were put before.
    w = world({}, sight=0.2)
    w.positions["cup-1"] = np.array([8.2, 0.3, 1.25])
    w.labels["cup-1"] = "cup"
    boxes = box_symbols(w.places)
    shelf = next(b for b in boxes.symbols if b.name == "shelf")
    boards = Boards(
        shelf.name, shelf.function, shelf.lo, shelf.hi, spots=((7.9, 0.1, 1.05), (8.2, 0.3, 1.25))
    )
    symbols = BoxSymbols(tuple(boards if b.name == "shelf" else b for b in boxes.symbols))
    for table, found in ((symbols, True), (boxes, False)):
        w.stand, w.hand, w.picked_at = None, None, []
        memory = WorldMemory(table)
        memory.tie_doors(w.articulations())
        ctx = SkillContext(w, memory, np.random.default_rng(0))
        memory.add_object("cup-1", "cup", at="shelf")  # believed there by a prior alone
        result = pick(ctx, "cup-1", "shelf", "hand")
        assert result.success is found
        if found:  # seen at a further look, at the upper board, and grasped there
            assert w.hand == "cup-1" and len(result.perceptions) >= 2
            assert np.allclose(w.picked_at[-1][1], w.positions["cup-1"], atol=0.02)
        else:  # a box has no parts to look at: one look, the cup not seen, not reached for
            assert len(result.perceptions) == 1 and w.picked_at == []


@dataclass(frozen=True, slots=True)
class LowerBoard(Boards):
    """A shelf's symbol learned from its lower board only: its middle is there, in view."""

    @property
    def mean(self) -> NDArray[np.float64]:
        return np.array([8.0, 0.2, 1.05])


@dataclass
class ShelfWithTop(ScriptedWorld):
    """The scripted kitchen whose map knows a second board over the shelf, at 1.2 m."""

    boards: tuple[float, ...] = (1.0, 1.2)

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        p = np.asarray(position, dtype=np.float64)
        shelf = self.place_named("shelf")
        over = np.all(p[:2] >= shelf.lo[:2]) and np.all(p[:2] <= shelf.hi[:2])
        below = [b for b in self.boards if p[2] - 0.35 <= b <= p[2] + 0.05]
        if not over or not below:
            return super().check_on_map(label, position)
        return PlacementCheck(True, True, True, np.array([p[0], p[1], max(below) + 0.05]))


def test_a_search_looks_at_the_boards_of_the_map_where_nothing_was_seen() -> None:
    # Cups were only ever seen on the shelf's lower board; this one stands on the board
    # above it, out of sight of every look at the lower one (the camera sees 0.2 m).
    # The first look had the place's middle in view and lowered the belief there: the
    # search goes on all the same.
    cup = np.array([8.1, 0.25, 1.25])
    spots = ((7.75, 0.05, 1.05), (7.75, 0.38, 1.05))
    for kind, found in ((ShelfWithTop, True), (ScriptedWorld, False)):
        w = kind(world({}).places, {"cup-1": cup.copy()}, sight=0.2)
        boxes = box_symbols(w.places)
        shelf = next(b for b in boxes.symbols if b.name == "shelf")
        lower = LowerBoard(shelf.name, shelf.function, shelf.lo, shelf.hi, spots=spots)
        memory = WorldMemory(BoxSymbols(tuple(lower if b is shelf else b for b in boxes.symbols)))
        memory.tie_doors(w.articulations())
        ctx = SkillContext(w, memory, np.random.default_rng(0))
        memory.add_object("cup-1", "cup", at="shelf")  # believed there by a prior alone
        result = pick(ctx, "cup-1", "shelf", "hand")
        assert result.success is found, result.outcome.message
        if found:  # the middle, the two spots, then the upper board of the map
            assert len(result.perceptions) == 4 and w.hand == "cup-1"
            assert np.allclose(w.picked_at[-1][1], cup, atol=0.02)
        else:  # the map has no other board: the middle and the two spots, not reached for
            assert len(result.perceptions) == 3 and w.picked_at == []


@dataclass
class Blinking(ScriptedWorld):
    """The scripted kitchen whose detector misses the named objects in the first looks."""

    blind: tuple[str, ...] = ()
    blind_looks: int = 1
    looks: int = 0

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        perception = super().perceive(target)
        self.looks += 1
        if self.looks > self.blind_looks:
            return perception
        kept = tuple(o for o in perception.observations if o.object not in self.blind)
        return Perception(kept, perception.views, perception.articulations)


@pytest.mark.parametrize(("blind_looks", "kept"), [(0, True), (1, True), (2, True), (3, False)])
def test_a_look_that_misses_a_known_object_is_taken_again(blind_looks: int, kept: bool) -> None:
    # The cup stands where the robot put it; the detector misses it in the first looks
    # (or in all three): each miss is a look more, three are proof it is gone from there.
    w = world({"cup-1": "table", "plate-1": "table"})
    w = Blinking(w.places, w.positions, blind=("cup-1",), blind_looks=blind_looks)
    ctx = scripted(w)
    for name, position in w.positions.items():
        ctx.memory.add_object(name, name.split("-")[0], position=position)
    w.move_to("table-stand")
    perception = look(ctx, w.positions["cup-1"])
    assert w.looks == min(blind_looks + 1, 3)
    assert ("cup-1" in {o.object for o in perception.observations}) is kept
    assert (ctx.memory.place_of("cup-1") == "table") is kept
    assert ctx.memory.place_of("plate-1") == "table"


class GlimpsedHigh(ScriptedWorld):
    """A camera that sees only the cup's top: every sighting puts its middle 8 cm too high."""

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        seen = super().perceive(target)
        lifted = tuple(
            dataclasses.replace(o, mean=o.mean + np.array([0.0, 0.0, 0.08]))
            if o.object == "cup-1"
            else o
            for o in seen.observations
        )
        return Perception(lifted, seen.views, seen.articulations)


def test_an_item_not_at_its_seen_pose_is_grasped_where_the_map_rests_it() -> None:
    w = world({"cup-1": "shelf"})
    w = GlimpsedHigh(w.places, w.positions)
    ctx = scripted(w)
    ctx.memory.add_object("cup-1", "cup", position=w.positions["cup-1"] + [0.0, 0.0, 0.08])
    w.move_to("shelf-stand")
    result = pick(ctx, "cup-1", "shelf", "hand")
    assert result.success, result.outcome.message
    assert w.hand == "cup-1"
    # the second grasp went to the rest on the shelf's floor, not to the seen pose
    assert len(w.picked_at) == 2
    assert np.allclose(w.picked_at[1][1], w.positions["cup-1"], atol=1e-6)


def test_another_object_grasped_at_the_believed_pose_is_held_and_the_pick_fails() -> None:
    w = world({"cup-2": "table"}, dark=True)
    ctx = scripted(w)
    ctx.memory.add_object("cup-1", "cup", position=w.positions["cup-2"])
    result = pick(ctx, "cup-1", "table", "hand")
    assert not result.success and result.outcome.reason is FailureReason.UNKNOWN
    assert result.outcome.message == "picked up cup-2 where cup-1 was believed, not cup-1"
    assert ctx.memory.held["hand"] == "cup-2" and w.hand == "cup-2"
    assert ctx.memory.place_of("cup-1") != "table"


def test_a_putdown_refused_at_the_place_looks_and_succeeds_elsewhere_in_the_region() -> None:
    # A plate the robot never saw stands where a room check kept a pose for the cup.
    w = world({"cup-1": "shelf", "plate-1": "table"}, hand="cup-1")
    ctx = scripted(w)
    ctx.memory.picked("cup-1")
    plate = w.positions["plate-1"].copy()
    ctx.memory.reserved["cup-1"] = ("table", plate)
    result = place(ctx, "cup-1", "table", "hand")
    assert result.success, result.outcome.message
    assert w.trace.count("place") == 2 and len(result.perceptions) == 1
    assert ctx.memory.confirmed("plate-1") and ctx.memory.place_of("plate-1") == "table"
    rest = w.positions["cup-1"]
    assert w.place_named("table").holds(rest)
    assert float(np.linalg.norm(rest[:2] - plate[:2])) >= 0.08 + 0.01
    assert ctx.memory.place_of("cup-1") == "table" and ctx.memory.held["hand"] is None


def test_a_putdown_refused_everywhere_at_the_place_says_there_is_no_room() -> None:
    w = world({"cup-1": "shelf"}, hand="cup-1", full=frozenset({"table"}))
    ctx = scripted(w)
    ctx.memory.picked("cup-1")
    result = place(ctx, "cup-1", "table", "hand")
    assert result.outcome.reason is FailureReason.OCCUPIED and result.no_room
    assert w.trace.count("place") == 1 + ctx.place_retries
    assert w.hand == "cup-1" and ctx.memory.held["hand"] == "cup-1"


def test_a_putdown_into_a_container_found_closed_fails_and_believes_it_closed() -> None:
    w = world({"cup-1": "table"}, hand="cup-1")
    ctx = scripted(w)
    ctx.memory.picked("cup-1")
    ctx.memory.believe_door("fridge-door", True)  # believed open, truly closed
    result = place(ctx, "cup-1", "fridge", "hand")
    assert result.outcome.reason is FailureReason.CLOSED and not result.no_room
    assert w.trace.count("place") == 1
    assert ctx.memory.open["fridge"] is False and not ctx.memory.accessible("fridge")


def test_a_pick_in_a_container_found_closed_at_its_stand_opens_it() -> None:
    w = world({"milk-1": "fridge"})
    ctx = scripted(w)
    ctx.memory.add_object("milk-1", "milk", position=w.positions["milk-1"])
    ctx.memory.believe_door("fridge-door", True)  # believed open, truly closed
    result = pick(ctx, "milk-1", "fridge", "hand")
    assert result.success and w.hand == "milk-1"
    assert w.trace.index("open fridge-door") < w.trace.index("pick milk-1")
    assert ctx.memory.open["fridge"] is True


@dataclass
class DrawerBelow:
    """A map whose support below the shelf is a drawer's bottom (the map holds it open)."""

    def stands(self) -> tuple[StandPose, ...]:
        return (StandPose("shelf", np.array([1.0, 1.3, 0.0]), 0.0),)

    def articulations(self) -> tuple[Articulation, ...]:
        return (Articulation("drawer", "drawer", np.array([1.0, 1.85, 0.55]), "shelf"),)

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        return PlacementCheck(True, True, True, np.array([position[0], position[1], 0.4]))

    def model_size(self, label: str) -> NDArray[np.float64]:
        return np.array([0.08, 0.08, 0.1])


def test_nothing_is_put_into_a_drawer_believed_closed_that_the_map_holds_open() -> None:
    ctx = context(DrawerBelow(), attempts=20, grid=0)  # type: ignore[arg-type]
    memory = ctx.memory
    memory.tie_doors(ctx.world.articulations(), reach=0.0)  # the drawer stands for no symbol
    symbol = memory.symbols.get("shelf")
    rest, candidates = sample_rest(ctx, "shelf", "cup", symbol, "cup-1")
    assert rest is None
    assert {c.detail for c in candidates if c.why == "compartment"} == {
        "inside drawer, believed closed"
    }
    # Believed open, a drawer that stands for no symbol still takes nothing in.
    memory.door_open["drawer"] = True
    rest, candidates = sample_rest(ctx, "shelf", "cup", symbol, "cup-1")
    assert rest is None
    assert {c.detail for c in candidates if c.why == "compartment"} == {"inside drawer"}
    # The location's own drawer, believed closed, is the plan's to open: not refused here.
    memory.door_open["drawer"] = False
    memory.doors["shelf"] = "drawer"
    rest, _ = sample_rest(ctx, "shelf", "cup", symbol, "cup-1")
    assert rest is not None and rest[2] == 0.4


def test_a_pick_the_furniture_blocks_from_one_stand_is_tried_from_the_next() -> None:
    # The arm meets the furniture (no object named): another stand may still do.
    w = world({"cup-1": "table"}, failures=[Failure("pick", FailureReason.COLLISION)])
    ctx = scripted(w)
    ctx.memory.add_object("cup-1", "cup", position=w.positions["cup-1"])
    result = pick(ctx, "cup-1", "table", "hand")
    # tried from each of the nearest stands in turn (three)
    assert ctx.stands_tried == 3
    assert [label for label, _ in w.picked_at] == ["cup"] * ctx.stands_tried
    assert result.stand != "table-stand" and not result.success
    # A neighbour named in the way is moved aside instead, from the same stand.
    w = world({"cup-1": "table", "pot-1": "table"}, blocked_by={"cup-1": "pot-1"})
    w.perceived.add("pot-1")
    ctx = scripted(w)
    ctx.memory.add_object("cup-1", "cup", position=w.positions["cup-1"])
    ctx.memory.add_object("pot-1", "pot", position=w.positions["pot-1"])
    result = pick(ctx, "cup-1", "table", "hand")
    assert result.success and result.stand == "table-stand" and w.hand == "cup-1"
