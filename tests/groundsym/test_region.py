"""Region membership, the nearest-region fallback, the putdown's acceptance, boxes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from numpy.typing import ArrayLike

from groundsym.region import NEAR, UNKNOWN, Box, locate, locate_near, rests_at
from groundsym.symbols import LocationSymbol, SymbolTable, table_of

SIGMA = 0.01


def board(name: str, x: float, z: float) -> LocationSymbol:
    """Three putdowns 10 cm apart along x on a board at height z."""
    means = np.array([[x - 0.1, 0.0, z], [x, 0.0, z], [x + 0.1, 0.0, z]])
    covs = np.repeat((np.eye(3) * SIGMA**2)[None], 3, axis=0)
    return LocationSymbol(name, 0.9, "on", np.ones(3), means, covs, {"cup": 3.0}, name)


def test_locate_takes_the_nearest_region_holding_the_position() -> None:
    low, high = board("low", 0.0, 0.4), board("high", 0.0, 0.9)
    assert locate([low, high], [0.0, 0.0, 0.41]) == "low"
    assert locate([low, high], [0.0, 0.0, 0.88]) == "high"
    assert locate([low, high], [3.0, 0.0, 0.4]) == UNKNOWN


def test_locate_near_falls_back_to_the_nearest_region_within_reach() -> None:
    table = table_of([board("low", 0.0, 0.4), board("far", 2.0, 0.4)])
    outside = np.array([0.45, 0.0, 0.4])  # beyond the low board's region, 0.45 m from its mean
    assert table.locate(outside) == UNKNOWN
    assert locate_near(table, outside) == "low"
    assert locate_near(table, outside, near=0.3, sigmas=0.0) == UNKNOWN
    assert locate_near(table, outside, near=0.3) == "low"  # 2.1 widened deviations off
    assert locate_near(table, [1.3, 0.0, 0.4]) == UNKNOWN  # 0.7 m from both


def test_locate_near_takes_the_place_at_the_height_before_one_beside_it() -> None:
    # A drawer seen used at one spot, under a long worktop seen used at many: a knife
    # 0.3 m to the side of the drawer's spot, at its height, is in the drawer; at the
    # worktop's height it is on the worktop.
    one = np.array([[0.0, 0.0, 0.7]])
    drawer = LocationSymbol(
        "drawer", 0.9, "in", np.ones(1), one, (np.eye(3) * 0.005**2)[None], {"knife": 1.0},
        "drawer",
    )  # fmt: skip
    spots = [[x, y, z] for x in (-0.4, -0.1, 0.2, 0.5) for y, z in ((0.1, 0.93), (0.4, 1.03))]
    covs = np.repeat((np.eye(3) * SIGMA**2)[None], len(spots), axis=0)
    worktop = LocationSymbol(
        "counter", 0.9, "on", np.ones(len(spots)), np.array(spots), covs, {"pot": 8.0}, "c"
    )
    table = table_of([drawer, worktop])
    in_drawer = np.array([-0.3, 0.0, 0.7])
    assert table.locate(in_drawer) == UNKNOWN
    # by the plain Mahalanobis distance the worktop, 0.28 m higher, would be the nearer
    assert worktop.mahalanobis(in_drawer) < drawer.mahalanobis(in_drawer)
    assert locate_near(table, in_drawer) == "drawer"
    assert locate_near(table, [-0.3, 0.0, 0.97]) == "counter"


def test_locate_near_takes_a_wide_region_beyond_near_before_one_at_another_height() -> None:
    # A counter used along its middle (spread 0.2 m along it) above a drawer seen used at
    # one spot: a pot at the counter's far end, 0.68 m from its region's mean and 0.55 m
    # from the drawer's, is on the counter, 26 cm above the drawer.
    drawer = LocationSymbol(
        "drawer", 0.9, "in", np.ones(1), np.array([[-0.63, 1.27, 0.70]]),
        (np.eye(3) * 0.007**2)[None], {"knife": 1.0}, "drawer",
    )  # fmt: skip
    spots = np.array([[x, 1.62, 1.0] for x in (-0.67, -0.52, -0.37, -0.22, -0.07)])
    covs = np.repeat((np.eye(3) * SIGMA**2)[None], len(spots), axis=0)
    counter = LocationSymbol(
        "counter", 0.9, "on", np.ones(len(spots)), spots, covs, {"plate": 5.0}, "c"
    )
    table = table_of([drawer, counter])
    pot = np.array([-1.05, 1.63, 0.96])
    assert table.locate(pot) == UNKNOWN
    assert float(np.linalg.norm(pot[:2] - np.asarray(counter.mean)[:2])) > NEAR
    assert locate_near(table, pot) == "counter"
    assert locate_near(table, [-0.63, 1.27, 0.70]) == "drawer"


@dataclass
class Nearest:
    """A symbol table whose locate also takes the nearest region (as the executive's does)."""

    table: SymbolTable

    def names(self) -> tuple[str, ...]:
        return self.table.names()

    def get(self, name: str) -> LocationSymbol:
        return self.table.get(name)

    def function(self, name: str) -> str:
        return self.table.function(name)

    def locate(self, position: ArrayLike) -> str:
        return locate_near(self.table, position)


def test_a_rest_is_at_a_symbol_inside_its_region_or_located_there_at_its_height() -> None:
    low = board("low", 0.0, 0.4)
    table = table_of([low, board("high", 0.0, 0.9)])
    near = Nearest(table)
    assert rests_at(low, "low", near, np.array([0.0, 0.0, 0.4]), 0.08)
    # Beside the region, at its height: perception will say "low".
    assert rests_at(low, "low", near, np.array([0.4, 0.0, 0.45]), 0.08)
    # Beside it but 20 cm lower: on another board, or down in a drawer.
    assert not rests_at(low, "low", near, np.array([0.4, 0.0, 0.2]), 0.08)
    # Without the nearest-region fallback, beside the region is nowhere.
    assert not rests_at(low, "low", table, np.array([0.4, 0.0, 0.45]), 0.08)


def test_a_box_holds_points_within_its_corners_grown_by_a_margin() -> None:
    box = Box(np.array([0.0, 0.0, 0.0]), np.array([1.0, 2.0, 0.5]))
    assert box.contains([0.5, 1.0, 0.25]) and not box.contains([1.05, 1.0, 0.25])
    assert box.contains([1.05, 1.0, 0.25], margin=0.1)
    assert box.inside([[0.5, 1.0, 0.25], [2.0, 0.0, 0.0]]).tolist() == [True, False]
    assert box.centre.tolist() == [0.5, 1.0, 0.25]
    with pytest.raises(ValueError, match=r"box high corner \[0.0, 0.0, 0.0\] must be >= low"):
        Box(np.ones(3), np.zeros(3))
