"""The truth's verdict on an episode: which true place a symbol stands for, goals met or not."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from executive.evaluation import judge, symbol_place, true_place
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
