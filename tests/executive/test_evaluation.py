"""The truth's verdict: the household's goals, the executive's own, the symbols' places."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
from numpy.typing import NDArray

from executive.evaluation import (
    FAILURE,
    PLACED_ELSEWHERE,
    SUCCESS,
    TABLE_ITEMS,
    household_goals,
    judge,
    judge_household,
    symbol_place,
    true_place,
)
from groundsym.pddl.plan import Goal


@dataclass(frozen=True)
class Box:
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> Box:
    return Box(np.array(lo), np.array(hi))


@dataclass
class Truth:
    """A counter top over a drawer, 4 cm apart, and a fridge; where each object is."""

    places: dict[str, Box] = field(
        default_factory=lambda: {
            "counter": box((-1.3, 1.4, 0.90), (-0.1, 2.0, 1.25)),
            "drawer": box((-1.0, 1.2, 0.68), (-0.4, 1.85, 0.86)),
            "fridge": box((-2.2, 1.35, 0.3), (-1.6, 2.0, 1.7)),
        }
    )
    objects: dict[str, str] = field(default_factory=dict)
    open: dict[str, bool] = field(default_factory=dict)
    held: str | None = None

    def place_at(self, point: NDArray[np.float64]) -> str | None:
        q = np.asarray(point)
        for name, b in self.places.items():
            if np.all(q >= b.lo) and np.all(q <= b.hi):
                return name
        return None

    def place_of(self, name: str) -> str | None:
        return self.objects.get(name)


@dataclass(frozen=True)
class Region:
    weights: NDArray[np.float64]
    means: NDArray[np.float64]

    @property
    def mean(self) -> NDArray[np.float64]:
        return np.asarray(self.weights @ self.means / self.weights.sum())


@dataclass
class Symbols:
    table: dict[str, Region]

    def get(self, name: str) -> Region:
        return self.table[name]


def counter_and_drawer() -> Region:
    # 60 % of the putdowns on the counter top, 40 % in the drawer: the mean falls inside
    # the drawer's volume (z 0.85), though most of the region is the counter's.
    return Region(
        np.array([0.3, 0.3, 0.4]),
        np.array([[-0.8, 1.5, 0.95], [-0.5, 1.5, 0.95], [-0.6, 1.45, 0.70]]),
    )


def test_a_region_in_one_place_stands_for_the_place_holding_its_mean() -> None:
    truth = Truth()
    fridge = Region(np.array([1.0, 1.0]), np.array([[-1.9, 1.6, 0.4], [-1.9, 1.6, 1.0]]))
    assert symbol_place(truth, fridge) == "fridge" == true_place(truth, fridge.mean)


def test_a_region_over_two_places_stands_for_the_one_holding_most_of_it() -> None:
    truth = Truth()
    region = counter_and_drawer()
    assert true_place(truth, region.mean) == "drawer"  # where the mean alone would say
    assert symbol_place(truth, region) == "counter"


def test_the_verdict_follows_the_truth_not_the_belief() -> None:
    truth = Truth(objects={"plate-1": "counter", "knife-1": "counter"}, open={"door": True})
    symbols = Symbols({"counter": counter_and_drawer()})
    goals = [
        Goal(("at", "plate-1", "counter")),
        Goal(("at", "knife-1", "counter")),
        Goal(("open", "counter"), False),
    ]
    assert judge(truth, symbols, goals[:2]).success
    truth.objects["knife-1"] = "drawer"
    verdict = judge(truth, symbols, goals, {"counter": "door"})
    assert not verdict.success
    assert verdict.failures == ("knife-1 is in drawer, not in counter (counter)", "door is open")


@dataclass(frozen=True)
class Thing:
    label: str


@dataclass
class Household:
    """A truth for the household's judge: each object's class and place, the open doors."""

    where: dict[str, str | None]
    open: dict[str, bool] = field(default_factory=dict)
    held: str | None = None
    places: dict[str, Box] = field(default_factory=dict)

    @property
    def objects(self) -> dict[str, Thing]:
        return {name: Thing(name.split("-")[0]) for name in self.where}

    def place_of(self, name: str) -> str | None:
        return None if name == self.held else self.where[name]

    def place_at(self, point: NDArray[np.float64]) -> str | None:
        return None


HOMES = {
    "cup": ("shelf",),
    "knife": ("drawer",),
    "milk": ("fridge",),
    "coffee": ("shelf", "cupboard"),
}


def homes(cls: str) -> tuple[str, ...]:
    return HOMES.get(cls, ())


def test_the_household_fixes_the_stow_away_goals_from_the_truth_at_the_start() -> None:
    truth = Household(
        {"cup-1": "table", "knife-1": "table", "milk-1": "fridge", "pot-1": "table"},
        open={"fridge-door": False, "drawer": True},
    )
    goals = household_goals(truth, homes, "stow-away")
    # every object in the table, whichever the executive saw; the pot has no home here
    assert dict(goals.homes) == {"cup-1": ("shelf",), "knife-1": ("drawer",), "pot-1": ()}
    assert goals.closed == ("drawer", "fridge-door")
    assert household_goals(truth, homes, "set-table").items == TABLE_ITEMS
    with pytest.raises(ValueError, match="not 'dance'"):
        household_goals(truth, homes, "dance")


def test_the_household_tells_success_placed_elsewhere_and_failure_apart() -> None:
    start = Household({"cup-1": "table", "knife-1": "table", "pot-1": "table"}, {"drawer": True})
    goals = household_goals(start, homes, "stow-away")
    done = Household({"cup-1": "shelf", "knife-1": "drawer", "pot-1": "counter"}, {"drawer": False})
    assert judge_household(done, goals).outcome == SUCCESS
    # the shelf was full: the executive re-homed the cup to the cupboard, and said so
    done.where["cup-1"] = "cupboard"
    verdict = judge_household(done, goals, {"cup-1": "cupboard"})
    assert verdict.outcome == PLACED_ELSEWHERE and not verdict.success
    assert verdict.elsewhere == ("cup-1 is in cupboard (re-homed), not at its home shelf",)
    # the same place without a re-homing is a plain failure, and so is an open drawer
    assert judge_household(done, goals).outcome == FAILURE
    done.where["cup-1"], done.open["drawer"] = "shelf", True
    assert judge_household(done, goals).failures == ("drawer is open",)
    # a re-homed object left on the table, or in the hand, is not placed elsewhere
    done.open["drawer"], done.held = False, "knife-1"
    verdict = judge_household(done, goals, {"knife-1": "counter"})
    assert verdict.outcome == FAILURE
    assert verdict.failures == ("knife-1 is held, not at its home drawer",)


def test_set_table_needs_one_object_of_every_item_in_the_true_table() -> None:
    goals = household_goals(Household({}), homes, "set-table", ("cup", "knife"))
    truth = Household({"cup-1": "table", "cup-2": "shelf", "knife-1": "drawer"})
    verdict = judge_household(truth, goals)
    assert verdict.outcome == FAILURE and verdict.failures == ("no knife is in the table",)
    truth.where["knife-1"] = "table"
    assert judge_household(truth, goals).success


def test_a_stowed_object_is_at_home_at_any_household_home_and_the_lighter_ones_are_listed() -> None:
    start = Household({"coffee-1": "table", "coffee-2": "table", "cup-1": "table"})
    goals = household_goals(start, homes, "stow-away")
    assert goals.homes["coffee-1"] == ("shelf", "cupboard")
    done = Household({"coffee-1": "shelf", "coffee-2": "cupboard", "cup-1": "shelf"})
    verdict = judge_household(done, goals)
    assert verdict.outcome == SUCCESS
    assert verdict.other_home == ("coffee-2 is in cupboard, a home of its class (not shelf)",)
    assert verdict.to_json()["other_home"] == list(verdict.other_home)
    # a place that is no home of the class stays a failure, naming every home
    done.where["coffee-2"] = "counter"
    verdict = judge_household(done, goals)
    assert verdict.outcome == FAILURE and verdict.other_home == ()
    assert verdict.failures == ("coffee-2 is in counter, not at its home shelf or cupboard",)
