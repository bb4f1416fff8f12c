from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groundsym.errors import UnknownNameError
from groundsym.memory import MemorySettings, MemorySettingsError, SpatialMemory, replay
from groundsym.observation import Observation
from groundsym.ontology import Ontology
from groundsym.reduction import ReductionError


def obs(
    label: str, x: float, sigma: float = 0.02, action: str = "putdown", **kw: Any
) -> Observation:
    return Observation.isotropic(label, [x, 0.0, 0.8], sigma, action, **kw)


def eager_update(
    observations: list[Observation], s: MemorySettings
) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The update of one mixture, written out directly (eq. 2, 3, 1, 4) for comparison."""
    comps: list[tuple[float, np.ndarray, np.ndarray]] = []
    for o in observations:
        comps = [(w * s.gamma, m, c) for w, m, c in comps]
        comps = [(w, m, c) for w, m, c in comps if not w < s.prune_below]
        comps.append((1.0, o.mean, o.cov))
        k = len(comps) - 1
        while True:
            best = None
            for j, (_, m, c) in enumerate(comps):
                if j == k:
                    continue
                d = comps[k][1] - m
                dist = float(np.sqrt(d @ np.linalg.solve(comps[k][2] + c, d)))
                if dist < s.merge_below and (best is None or dist < best[0]):
                    best = (dist, j)
            if best is None:
                break
            a, b = sorted((k, best[1]))
            (wa, ma, ca), (wb, mb, cb) = comps[a], comps[b]
            w = wa + wb
            m = (wa * ma + wb * mb) / w
            c = (wa * (ca + np.outer(ma - m, ma - m)) + wb * (cb + np.outer(mb - m, mb - m))) / w
            comps[a] = (w, m, c)
            del comps[b]
            k = a
    return comps


def test_aging_then_pruning_then_adding() -> None:
    memory = SpatialMemory(MemorySettings(gamma=0.5, prune_below=0.3, merge_below=0.0))
    for x in (0.0, 1.0, 2.0):
        memory.add(obs("cup", x))
    mixture = memory.mixture("cup")
    # Third add: ages [1, 0.5] to [0.5, 0.25], prunes 0.25 (< 0.3), then adds 1.
    assert mixture.weights.tolist() == [0.5, 1.0]
    assert mixture.means[:, 0].tolist() == [1.0, 2.0]
    assert [dict(s) for s in mixture.sources] == [{2: 0.5}, {3: 1.0}]


def test_close_observations_merge_moment_preserving_with_provenance() -> None:
    memory = SpatialMemory(MemorySettings(gamma=0.9, prune_below=0.0, merge_below=2.0))
    memory.add(obs("cup", 0.00, object="cup-1"))
    memory.add(obs("cup", 0.01, object="cup-2"))
    mixture = memory.mixture("cup")
    assert len(mixture) == 1
    assert mixture.weights[0] == pytest.approx(1.9)
    assert mixture.means[0, 0] == pytest.approx(0.01 / 1.9)
    spread = 0.9 * 1.0 / 1.9**2 * 0.01**2
    assert mixture.covs[0, 0, 0] == pytest.approx(0.02**2 + spread)
    assert dict(mixture.sources[0]) == pytest.approx({1: 0.9, 2: 1.0})
    assert memory.object_weights("cup") == [pytest.approx({"cup-1": 0.9, "cup-2": 1.0})]


def test_merging_repeats_until_no_pair_is_closer_than_d_min() -> None:
    s = MemorySettings(gamma=1.0, prune_below=0.0, merge_below=2.0)
    memory = SpatialMemory(s)
    # Two components 0.2 m apart (d ≈ 2.8 with their σ = 0.05); a broad observation in
    # the middle merges with one, and the result then merges with the other.
    memory.add(obs("cup", 0.0, sigma=0.05))
    memory.add(obs("cup", 0.2, sigma=0.05))
    assert len(memory.mixture("cup")) == 2
    memory.add(obs("cup", 0.1, sigma=0.2))
    mixture = memory.mixture("cup")
    assert len(mixture) == 1
    assert mixture.weights.tolist() == [3.0]
    assert dict(mixture.sources[0]) == {1: 1.0, 2: 1.0, 3: 1.0}


def test_distance_is_mahalanobis_not_squared() -> None:
    # d = 0.06 / sqrt(2 · 0.02²) ≈ 2.12: merged with D_min 2.2, kept apart with D_min 2.0
    # (the squared distance 4.5 would be above both).
    for d_min, count in ((2.2, 1), (2.0, 2)):
        memory = SpatialMemory(MemorySettings(1.0, 0.0, d_min))
        memory.add(obs("cup", 0.0))
        memory.add(obs("cup", 0.06))
        assert len(memory.mixture("cup")) == count


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 1), st.floats(0.01, 0.2)), min_size=1, max_size=20),
    st.floats(0.5, 1.0),
    st.floats(0.0, 0.4),
    st.one_of(st.just(0.0), st.floats(0.1, 3.0)),
)
def test_incremental_update_matches_the_direct_one(
    points: list[tuple[float, float]], gamma: float, prune: float, d_min: float
) -> None:
    s = MemorySettings(gamma, prune, d_min)
    observations = [obs("cup", x, sigma) for x, sigma in points]
    memory = SpatialMemory(s)
    memory.add_many(observations)
    expected = eager_update(observations, s)
    mixture = memory.mixture("cup")
    assert len(mixture) == len(expected)
    np.testing.assert_allclose(mixture.weights, [w for w, _, _ in expected], rtol=1e-9)
    np.testing.assert_allclose(mixture.means, [m for _, m, _ in expected], atol=1e-9)
    np.testing.assert_allclose(mixture.covs, [c for _, _, c in expected], atol=1e-9)
    for weight, source in zip(mixture.weights, mixture.sources, strict=True):
        assert sum(source.values()) == pytest.approx(weight)
    # After every add no pair is closer than D_min.
    for a in range(len(mixture)):
        for b in range(a):
            d = mixture.means[a] - mixture.means[b]
            assert d @ np.linalg.solve(mixture.covs[a] + mixture.covs[b], d) >= d_min**2 - 1e-9


def test_tiny_aging_factor_keeps_weights_exact_over_long_runs() -> None:
    # γ = 0.01 over 200 adds would underflow a scale of γ^n; the buffer folds it in.
    s = MemorySettings(gamma=0.01, prune_below=0.0, merge_below=0.0)
    memory = SpatialMemory(s)
    for k in range(200):
        memory.add(obs("cup", float(k)))
    weights = memory.mixture("cup").weights
    assert weights[-1] == 1.0
    assert weights[-2] == pytest.approx(0.01)
    assert np.all(weights > 0)


def test_keep_everything_settings() -> None:
    memory = SpatialMemory(MemorySettings(gamma=1, prune_below=0, merge_below=0))
    memory.add_many(obs("cup", 0.0) for _ in range(5))
    assert memory.mixture("cup").weights.tolist() == [1.0] * 5


def test_support_and_seen_are_separate_mixtures() -> None:
    memory = SpatialMemory()
    memory.add(obs("cup", 0.0, action="pickup"))
    memory.add(obs("cup", 3.0, action="seen"))
    memory.add(obs("milk", 1.0, action="seen"))
    assert memory.classes() == ("cup",)
    assert memory.classes("seen") == ("cup", "milk")
    assert memory.mixture("cup").means[:, 0].tolist() == [0.0]
    assert memory.mixture("cup", "seen").means[:, 0].tolist() == [3.0]
    assert len(memory.mixture("milk")) == 0
    assert memory.observation_count() == 3
    with pytest.raises(UnknownNameError, match="unknown mixture kind 'sen'"):
        memory.classes("sen")


def test_latest_observations_are_per_object_of_any_action() -> None:
    memory = SpatialMemory()
    memory.add(obs("cup", 0.0, object="cup-1", action="putdown"))
    memory.add(obs("cup", 1.0, object="cup-2", action="putdown"))
    memory.add(obs("cup", 2.0, object="cup-1", action="seen"))
    latest = memory.latest_observations()
    assert sorted(latest) == ["cup-1", "cup-2"]
    assert latest["cup-1"].mean[0] == 2.0
    assert latest["cup-1"].action == "seen"


def test_query_reads_an_ontology_node_from_its_descendants() -> None:
    memory = SpatialMemory(MemorySettings(1.0, 0.0, 0.0))
    memory.add(obs("milk", 0.0))
    memory.add(obs("bread", 0.05))
    memory.add(obs("cup", 3.0))
    food = memory.query(["food"], clusters=1)
    assert [dict(c.members) for c in food] == [{"bread": 1.0, "milk": 1.0}]
    both = memory.query(["dairy", "cup"], clusters=2)
    assert [dict(c.members) for c in both] == [{"cup": 1.0}, {"milk": 1.0}]
    everything = memory.query(None, "west", clusters=2)
    assert [sorted(c.members) for c in everything] == [["bread", "milk"], ["cup"]]
    assert memory.query(["cutlery"], clusters=1) == []
    tiny = Ontology({"milk": "stuff"})
    assert [dict(c.members) for c in memory.query(["stuff"], clusters=1, ontology=tiny)] == [
        {"milk": 1.0}
    ]


def test_query_refuses_unknown_classes_and_missing_stop_conditions() -> None:
    memory = SpatialMemory()
    memory.add(obs("milk", 0.0))
    with pytest.raises(UnknownNameError) as error:
        memory.query(["mlik"], clusters=1)
    assert "unknown class 'mlik'" in str(error.value)
    assert str(error.value).endswith("Did you mean 'milk'?")
    with pytest.raises(ReductionError, match="needs a stop condition"):
        memory.query(["cutlery"])


def test_replay_gives_identical_mixtures() -> None:
    rng = np.random.default_rng(5)
    observations = [
        Observation.isotropic(
            str(rng.choice(["cup", "milk"])), rng.uniform(0, 1, 3), 0.03, "putdown"
        )
        for _ in range(200)
    ]
    memory = SpatialMemory()
    memory.add_many(observations[:100])
    copy = memory.copy()
    memory.add_many(observations[100:])
    copy.add_many(observations[100:])
    again = replay(observations, memory.settings)
    for label in ("cup", "milk"):
        assert memory.mixture(label).same_as(again.mixture(label))
        assert memory.mixture(label).same_as(copy.mixture(label))


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ((0.0, 0.01, 2.0), "gamma must be in (0, 1] (1 = no aging), got 0.0"),
        ((1.5, 0.01, 2.0), "gamma must be in (0, 1] (1 = no aging), got 1.5"),
        ((0.9, -1.0, 2.0), "prune_below must be ≥ 0 (0 = never prune), got -1.0"),
        ((0.9, 0.01, float("nan")), "merge_below must be finite, got nan"),
        ((0.9, 0.01, "2"), "merge_below must be a number, got '2'"),
    ],
)
def test_bad_settings(values: tuple[Any, ...], message: str) -> None:
    with pytest.raises(MemorySettingsError) as error:
        MemorySettings(*values)
    assert str(error.value) == message


def test_clusters_carry_the_weight_of_their_enclosed_observations() -> None:
    memory = SpatialMemory()
    # four putdowns into a fridge board (the door opened), two onto a table, one unknown
    for k in range(4):
        memory.add(
            Observation.isotropic("milk", [0.0, 0.01 * k, 1.0], 0.02, "putdown", enclosed=True)
        )
    for k in range(2):
        memory.add(
            Observation.isotropic("cup", [3.0, 0.01 * k, 0.8], 0.02, "putdown", enclosed=False)
        )
    memory.add(Observation.isotropic("cup", [3.0, 0.02, 0.8], 0.02, "pickup"))
    fridge, table = sorted(memory.query(max_deviation=0.4), key=lambda c: c.mean[0])
    assert fridge.enclosed_share == pytest.approx(1.0)
    assert fridge.known == pytest.approx(fridge.weight)
    assert table.enclosed_share == pytest.approx(0.0)
    assert table.known < table.weight  # the pickup's containment is not known
    assert SpatialMemory().copy().observation_count() == 0


def shopping_then_breakfast() -> list[Observation]:
    """Milk taken from the fridge, unpacked on the counter, put back; then set on the table."""
    return [
        obs("milk", 0.0, action="pickup", object="milk-1", task="shopping"),
        obs("milk", 1.0, action="putdown", object="milk-1", task="shopping"),
        obs("plate", 1.2, action="seen", object="plate-1", task="shopping"),
        obs("milk", 1.0, action="pickup", object="milk-1", task="shopping"),
        obs("milk", 0.0, action="putdown", object="milk-1", task="shopping"),
        obs("milk", 0.0, action="pickup", object="milk-1", task="breakfast"),
        obs("milk", 2.0, action="putdown", object="milk-1", task="breakfast"),
        obs("milk", 2.0, action="pickup", object="milk-1", task="tidying"),
        obs("milk", 0.0, action="putdown", object="milk-1", task="tidying"),
    ]


def test_a_putdown_picked_up_again_in_the_same_task_run_is_a_stop_in_transit() -> None:
    memory = SpatialMemory(MemorySettings(1.0, 0.0, 0.0))
    memory.add_many(shopping_then_breakfast())
    # the counter (ids 2 and 4); the table's putdown and pickup are in two task runs
    assert memory.transit() == frozenset({2, 4})
    mixture = memory.mixture("milk")
    shares = [memory.resting_share(source) for source in mixture.sources]
    assert shares == [1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    assert memory.resting_share({2: 0.5, 5: 1.5}) == 0.75
    # the same task label again after another task is another run
    again = SpatialMemory()
    again.add_many(
        [
            obs("cup", 0.0, action="putdown", object="cup-1", task="tidying"),
            obs("cup", 1.0, action="seen", object="cup-2", task="breakfast"),
            obs("cup", 0.0, action="pickup", object="cup-1", task="tidying"),
            obs("cup", 3.0, action="putdown", object="cup-1"),
            obs("cup", 3.0, action="pickup", object="cup-1"),
        ]
    )
    assert again.transit() == frozenset()  # no task: never a stop
    copied = memory.copy()
    copied.add(obs("milk", 1.0, action="putdown", object="milk-1", task="tidying"))
    copied.add(obs("milk", 1.0, action="pickup", object="milk-1", task="tidying"))
    assert copied.transit() == frozenset({2, 4, 10, 11}) and memory.transit() == {2, 4}
