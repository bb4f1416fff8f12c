"""The fridge experiment: two clusters, and the fridge cluster is the more likely fridge."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from groundsym.experiment import (
    FRIDGE,
    FRIDGE_OBJECTS,
    TABLE,
    format_fridge,
    plot_fridge,
    run_fridge,
    run_fridge_many,
    simulate_fridge,
    summary,
)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fridge_cluster_is_clearly_more_likely_the_fridge(seed: int) -> None:
    result = run_fridge(seed)
    assert result.clusters == 2
    assert result.fridge_cluster != result.table_cluster
    assert result.p_fridge_in_fridge > result.p_fridge_on_table + 0.2
    assert result.table.get("fridge").cluster == result.fridge_cluster
    assert result.table.get("table").cluster == result.table_cluster


def test_without_swaps_the_fridge_cluster_is_the_papers_053() -> None:
    result = run_fridge(0, swap=0.0)
    # only beer, juice and milk in the fridge, each handled as often: the mean of Table I
    assert result.p_fridge_in_fridge == pytest.approx((0.6045 + 0.6064 + 0.3832) / 3, abs=1e-3)


def test_simulation_places_objects_at_home_but_for_swaps() -> None:
    observations = simulate_fridge(np.random.default_rng(4), placements=50)
    assert len(observations) == 50 * 8 * 2
    assert {o.action for o in observations} == {"putdown", "pickup"}
    home = [FRIDGE.inside(o.mean, 0.05)[0] == (o.label in FRIDGE_OBJECTS) for o in observations]
    assert 0.8 < np.mean(home) < 0.97
    assert all(
        FRIDGE.inside(o.mean, 0.05)[0] or TABLE.inside(o.mean, 0.05)[0] for o in observations
    )
    again = simulate_fridge(np.random.default_rng(4), placements=50)
    assert [o.mean.tolist() for o in again] == [o.mean.tolist() for o in observations]


def test_summary_and_report(tmp_path: Path) -> None:
    assert summary([1.0, 3.0]) == pytest.approx((2.0, np.sqrt(2.0)))
    results = run_fridge_many([5, 6], placements=6)
    text = format_fridge(results)
    assert text.splitlines()[0].startswith("seed  clusters")
    assert "over 2 seeds: P(fridge | fridge cluster) = " in text
    plot_fridge(results[0], tmp_path / "fig7.png")
    assert (tmp_path / "fig7.png").read_bytes()[:4] == b"\x89PNG"
