from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from groundsym.gaussian import Cluster
from groundsym.reduction import (
    METHODS,
    ReductionError,
    from_sym6,
    integral_squared_difference,
    kl_divergence,
    merge_pair6,
    reduce_mixture,
    reference_reduction,
    runnalls_cost,
    to_sym6,
)


@st.composite
def mixtures(draw: Any, min_size: int = 2, max_size: int = 8) -> tuple[np.ndarray, ...]:
    n = draw(st.integers(min_size, max_size))
    weights = draw(arrays(np.float64, n, elements=st.floats(0.1, 5.0)))
    means = draw(arrays(np.float64, (n, 3), elements=st.floats(-2.0, 2.0)))
    factors = draw(arrays(np.float64, (n, 3, 3), elements=st.floats(-0.3, 0.3)))
    covs = factors @ np.swapaxes(factors, 1, 2) + 1e-3 * np.eye(3)
    return weights, means, covs


def second_moment(weights: np.ndarray, means: np.ndarray, covs: np.ndarray) -> np.ndarray:
    return np.einsum("i,ijk->jk", weights, covs + np.einsum("ij,ik->ijk", means, means))


def groups(clusters: list[Cluster]) -> list[list[float]]:
    return [c.weights.tolist() for c in clusters]


@settings(max_examples=40, deadline=None)
@given(mixtures(2, 2))
def test_a_merge_preserves_weight_mean_and_covariance(mix: tuple[np.ndarray, ...]) -> None:
    w, m, c = mix
    mw, mm, mc = merge_pair6(w[0], m[0], to_sym6(c[0]), w[1], m[1], to_sym6(c[1]))
    assert mw == pytest.approx(w.sum())
    np.testing.assert_allclose(mm, (w @ m) / w.sum(), atol=1e-12)
    np.testing.assert_allclose(
        mw * (from_sym6(mc) + np.outer(mm, mm)), second_moment(w, m, c), atol=1e-10
    )


@settings(max_examples=30, deadline=None)
@given(mixtures(), st.sampled_from(METHODS), st.integers(1, 4))
def test_a_reduction_preserves_the_mixture_moments(
    mix: tuple[np.ndarray, ...], method: str, k: int
) -> None:
    w, m, c = mix
    result = reduce_mixture(w, m, c, method, clusters=k)
    cw = np.array([r.weight for r in result])
    cm = np.array([r.mean for r in result])
    cc = np.array([r.cov for r in result])
    assert cw.sum() == pytest.approx(w.sum())
    np.testing.assert_allclose(cw @ cm, w @ m, atol=1e-9)
    np.testing.assert_allclose(second_moment(cw, cm, cc), second_moment(w, m, c), atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(mixtures(2, 2))
def test_runnalls_cost_is_symmetric_and_zero_for_identical_components(
    mix: tuple[np.ndarray, ...],
) -> None:
    w, m, c = mix
    assert runnalls_cost(w[0], m[0], c[0], w[1], m[1], c[1]) == runnalls_cost(
        w[1], m[1], c[1], w[0], m[0], c[0]
    )
    assert runnalls_cost(w[0], m[0], c[0], w[1], m[0], c[0]) == pytest.approx(0.0, abs=1e-9)
    assert runnalls_cost(w[0], m[0], c[0], w[1], m[1], c[1]) >= -1e-9


@settings(max_examples=40, deadline=None)
@given(mixtures(), mixtures())
def test_isd_is_non_negative_and_zero_for_identical_mixtures(
    a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]
) -> None:
    assert integral_squared_difference(*a, *b) >= 0.0
    assert integral_squared_difference(*a, *a) == pytest.approx(0.0, abs=1e-9)


def test_isd_matches_numerical_integration_in_one_direction() -> None:
    # Two isotropic Gaussians: ∫(N1 − N2)² has the closed form 2·N(0; 0, 2σ²I) − 2·N(d; 0, 2σ²I).
    sigma, d = 0.1, 0.15
    cov = np.eye(3)[None] * sigma**2
    isd = integral_squared_difference([1.0], [[0, 0, 0]], cov, [1.0], [[d, 0, 0]], cov)
    norm = (4 * np.pi * sigma**2) ** -1.5
    assert isd == pytest.approx(2 * norm - 2 * norm * np.exp(-(d**2) / (4 * sigma**2)))


def test_kl_is_zero_for_equal_gaussians_and_positive_otherwise() -> None:
    cov = np.diag([0.01, 0.02, 0.03])
    assert kl_divergence([0, 0, 0], cov, [0, 0, 0], cov) == pytest.approx(0.0, abs=1e-12)
    assert kl_divergence([0, 0, 0], cov, [0.1, 0, 0], cov) == pytest.approx(0.5 * 0.01 / 0.01)


@settings(max_examples=30, deadline=None)
@given(mixtures(2, 10), st.sampled_from(METHODS), st.data())
def test_each_reduction_reaches_exactly_k(
    mix: tuple[np.ndarray, ...], method: str, data: Any
) -> None:
    k = data.draw(st.integers(1, len(mix[0])))
    assert len(reduce_mixture(*mix, method, clusters=k)) == k


@settings(max_examples=30, deadline=None)
@given(mixtures(2, 10), st.sampled_from(METHODS), st.floats(0.0, 2.5))
def test_max_deviation_guarantees(mix: tuple[np.ndarray, ...], method: str, limit: float) -> None:
    w, m, c = mix
    # Each component's member label is its index, so a cluster tells which it holds.
    members = [{str(i): 1.0} for i in range(len(w))]
    result = reduce_mixture(w, m, c, method, max_deviation=limit, members=members)
    assert all(cluster.deviation <= limit for cluster in result)
    held = [sorted(int(i) for i in cluster.members) for cluster in result]
    for x in range(len(result)):
        for y in range(x + 1, len(result)):
            both = sorted(held[x] + held[y])
            assert Cluster.from_components(w[both], m[both], c[both], {}).deviation > limit


@settings(max_examples=25, deadline=None)
@given(mixtures(2, 7), st.sampled_from(METHODS), st.integers(1, 3), st.booleans())
def test_fast_reductions_match_the_reference(
    mix: tuple[np.ndarray, ...], method: str, k: int, with_limit: bool
) -> None:
    limit = 0.8 if with_limit else None
    if method == "williams":
        # The reference sums the squared difference afresh, the fast version updates it:
        # equal up to rounding, so exact ties (duplicate components) may break differently.
        w, m, _ = mix
        gaps = [np.abs(m[a] - m[b]).max() for a in range(len(w)) for b in range(a)]
        assume(min(gaps) > 1e-3)
    fast = reduce_mixture(*mix, method, clusters=k, max_deviation=limit)
    slow = reference_reduction(*mix, method, clusters=k, max_deviation=limit)
    assert groups(fast) == groups(slow)


def test_fast_reductions_match_the_reference_on_a_kitchen() -> None:
    rng = np.random.default_rng(7)
    sites = rng.uniform([0, 0, 0.7], [4, 3, 1.5], (5, 3))
    n = 30
    means = sites[rng.integers(0, 5, n)] + rng.normal(0, 0.05, (n, 3))
    factors = rng.normal(0, 0.02, (n, 3, 3))
    covs = factors @ np.swapaxes(factors, 1, 2) + 1e-4 * np.eye(3)
    weights = rng.uniform(0.1, 1.0, n)
    for method in ("runnalls", "west"):
        for stop in ({"clusters": 5}, {"max_deviation": 0.2}):
            fast = reduce_mixture(weights, means, covs, method, **stop)
            assert groups(fast) == groups(reference_reduction(weights, means, covs, method, **stop))
    few = slice(0, 14)
    fast = reduce_mixture(weights[few], means[few], covs[few], "williams", clusters=4)
    slow = reference_reduction(weights[few], means[few], covs[few], "williams", clusters=4)
    assert groups(fast) == groups(slow)


@pytest.mark.parametrize("method", METHODS)
def test_ties_go_to_the_lowest_index_and_merges_keep_the_lower_slot(method: str) -> None:
    cov = np.eye(3)[None].repeat(4, axis=0) * 0.01
    means = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0]])
    result = reduce_mixture(np.ones(4), means, cov, method, clusters=3)
    # Components 0 and 2 are identical (as are 1 and 3): the lowest tied pair is (0, 2).
    assert [r.means[:, 0].tolist() for r in result] == [[0.0, 0.0], [1.0], [1.0]]
    assert result[0].weights.tolist() == [1.0, 1.0]


def test_members_are_summed_per_cluster_with_the_given_weights() -> None:
    cov = np.eye(3)[None].repeat(3, axis=0) * 0.01
    means = np.array([[0.0, 0, 0], [0.01, 0, 0], [3.0, 0, 0]])
    members = [{"cup": 2.0}, {"plate": 0.5, "cup": 1.0}, {"milk": 4.0}]
    result = reduce_mixture([2.0, 1.5, 4.0], means, cov, "runnalls", clusters=2, members=members)
    assert [dict(r.members) for r in result] == [{"cup": 3.0, "plate": 0.5}, {"milk": 4.0}]
    assert result[0].weight == 3.5


def test_more_clusters_than_components_keeps_every_component() -> None:
    result = reduce_mixture([1.0, 2.0], [[0, 0, 0], [1, 1, 1]], np.eye(3)[None] * [[[1]], [[2]]],
                            "west", clusters=5)  # fmt: skip
    assert [r.weight for r in result] == [1.0, 2.0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"method": "kmeans", "clusters": 2},
            "unknown reduction method 'kmeans' (known: runnalls, west, williams)",
        ),
        (
            {"method": "west"},
            "a reduction needs a stop condition: give clusters (a number of clusters) "
            "or max_deviation (metres)",
        ),
        ({"method": "west", "clusters": 0}, "clusters must be a whole number ≥ 1, got 0"),
        (
            {"method": "west", "max_deviation": -1.0},
            "max_deviation must be a finite number of metres ≥ 0, got -1.0",
        ),
    ],
)
def test_bad_requests_are_refused(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ReductionError) as error:
        reduce_mixture([1.0], [[0, 0, 0]], np.eye(3)[None], **kwargs)
    assert str(error.value) == message


def test_bad_mixtures_are_refused() -> None:
    with pytest.raises(ReductionError, match="covariance 1 is not positive-definite"):
        reduce_mixture([1, 1], [[0, 0, 0], [1, 0, 0]], [np.eye(3), -np.eye(3)], clusters=1)
    with pytest.raises(ReductionError, match="weights must be > 0"):
        reduce_mixture([1, 0], [[0, 0, 0], [1, 0, 0]], [np.eye(3), np.eye(3)], clusters=1)
    with pytest.raises(ReductionError, match=r"expected weights \(n,\), means \(n, 3\)"):
        reduce_mixture([1], [[0, 0]], [np.eye(3)], clusters=1)
    with pytest.raises(ReductionError, match="cannot reduce an empty mixture"):
        reduce_mixture([], np.zeros((0, 3)), np.zeros((0, 3, 3)), clusters=1)


@settings(max_examples=40, deadline=None)
@given(mixtures(2, 12), st.sampled_from(["runnalls", "west"]), st.floats(0.0, 3.0))
def test_radius_bounds_decide_as_the_deviation_does(
    mix: tuple[np.ndarray, ...], method: str, limit: float
) -> None:
    # The fast versions skip deviations that the cached radius bounds settle; the
    # reference computes every one: the merges must be the same.
    fast = reduce_mixture(*mix, method, max_deviation=limit)
    slow = reference_reduction(*mix, method, max_deviation=limit)
    assert groups(fast) == groups(slow)


@pytest.mark.parametrize("method", ["runnalls", "west"])
def test_radius_bounds_at_the_limit_and_with_equal_means(method: str) -> None:
    # Two pairs of equal means and a limit far below rounding: the bounds alone would
    # admit the merges of equal means, the deviation (computed) decides; then a limit of
    # exactly the deviation of a merge.
    means = np.array([[1.0, 2.0, 0.5], [1.0, 2.0, 0.5], [1.3, 2.0, 0.5], [1.3, 2.0, 0.5]])
    weights = np.array([1.0, 3.0, 1.0, 1.0])
    covs = np.repeat(1e-3 * np.eye(3)[None], 4, axis=0)
    for limit in (0.0, 1e-300, 0.15, 0.225, 0.3):
        fast = reduce_mixture(weights, means, covs, method, max_deviation=limit)
        slow = reference_reduction(weights, means, covs, method, max_deviation=limit)
        assert groups(fast) == groups(slow)


def test_a_level_gap_cuts_stacked_supports_apart_and_keeps_one_support_whole() -> None:
    # a counter top (z 0.91-1.0: objects of different heights) over its drawer (z 0.70):
    # within 0.4 m of one another, one cluster by deviation alone
    means = np.array(
        [
            [-0.6, 1.5, 0.91],
            [-0.5, 1.55, 1.0],
            [-0.7, 1.5, 0.95],
            [-0.6, 1.3, 0.70],
            [-0.65, 1.3, 0.71],
        ]
    )
    weights = np.ones(len(means))
    covs = np.repeat(np.eye(3)[None] * 1e-4, len(means), axis=0)
    members = [{"plate": 1.0}, {"wine": 1.0}, {"cup": 1.0}, {"knife": 1.0}, {"knife": 1.0}]
    whole = reduce_mixture(weights, means, covs, max_deviation=0.4, members=members)
    assert len(whole) == 1
    cut = reduce_mixture(weights, means, covs, max_deviation=0.4, members=members, level_gap=0.15)
    assert sorted((dict(c.members) for c in cut), key=len) == [
        {"knife": 2.0},
        {"cup": 1.0, "plate": 1.0, "wine": 1.0},
    ]
    assert sum(c.weight for c in cut) == pytest.approx(5.0)
    with pytest.raises(ValueError, match="level_gap must be a positive"):
        reduce_mixture(weights, means, covs, max_deviation=0.4, level_gap=-1.0)
