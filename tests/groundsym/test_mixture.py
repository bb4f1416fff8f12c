import numpy as np
import pytest

from groundsym.memory import MemorySettings, SpatialMemory
from groundsym.mixture import ComponentBuffer, Mixture
from groundsym.observation import Observation


def two_component_mixture() -> Mixture:
    return Mixture(
        "cup",
        "support",
        [1.0, 3.0],
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        [np.eye(3) * 0.01, np.eye(3) * 0.04],
        ({1: 1.0}, {2: 1.0, 3: 2.0}),
    )


def test_mixture_values_are_frozen() -> None:
    mixture = two_component_mixture()
    assert len(mixture) == 2
    assert mixture.total_weight == 4.0
    assert mixture.members() == [{"cup": 1.0}, {"cup": 3.0}]
    with pytest.raises(ValueError, match="read-only"):
        mixture.weights[0] = 2.0
    with pytest.raises(TypeError):
        mixture.sources[0][5] = 1.0  # type: ignore[index]


def test_mixture_density_is_the_weighted_sum_of_normal_densities() -> None:
    mixture = two_component_mixture()
    at = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    n0 = (2 * np.pi * 0.01) ** -1.5
    n1 = (2 * np.pi * 0.04) ** -1.5
    expected = [
        1.0 * n0 + 3.0 * n1 * np.exp(-0.5 / 0.04),
        1.0 * n0 * np.exp(-0.5 / 0.01) + 3.0 * n1,
    ]
    np.testing.assert_allclose(mixture.density(at), expected)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kind": "held"}, "kind must be one of support, seen, got 'held'"),
        ({"weights": [1.0, 0.0]}, "mixture weights must be > 0"),
        ({"sources": ({1: 1.0},)}, "expected sources for 2 components, got 1"),
        ({"means": [[0.0, 0.0, 0.0]]}, r"means must have shape \(2, 3\), got \(1, 3\)"),
    ],
)
def test_bad_mixtures_are_refused(kwargs: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {
        "label": "cup",
        "kind": "support",
        "weights": [1.0, 3.0],
        "means": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        "covs": [np.eye(3) * 0.01, np.eye(3) * 0.04],
        "sources": ({1: 1.0}, {2: 3.0}),
    }
    fields.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Mixture(**fields)  # type: ignore[arg-type]


def test_same_as_compares_every_component_exactly() -> None:
    a = two_component_mixture()
    b = two_component_mixture()
    assert a.same_as(b)
    c = Mixture("cup", "support", [1.0, 3.0 + 1e-15], a.means, a.covs, a.sources)
    assert not a.same_as(c)


def test_buffer_copy_is_independent() -> None:
    memory = SpatialMemory(MemorySettings(0.9, 0.0, 0.0))
    memory.add(Observation.isotropic("cup", [0, 0, 0], 0.02, "putdown"))
    buffer = memory.buffers()[("support", "cup")]
    copy = buffer.copy()
    buffer.add(2, np.ones(3), np.array([1e-4, 1e-4, 1e-4, 0, 0, 0]), 0.9, 0.0, 0.0)
    assert copy.n == 1
    assert buffer.n == 2
    assert copy.snapshot("cup", "support").weights.tolist() == [1.0]
    assert buffer.snapshot("cup", "support").weights.tolist() == pytest.approx([0.9, 1.0])


def test_buffer_from_arrays_round_trips() -> None:
    buffer = ComponentBuffer.from_arrays(
        0.5,
        np.array([2.0, 4.0]),
        np.zeros((2, 3)),
        np.tile([0.01, 0.01, 0.01, 0.0, 0.0, 0.0], (2, 1)),
        [{1: 2.0}, {2: 1.0, 3: 3.0}],
    )
    mixture = buffer.snapshot("milk", "seen")
    assert mixture.weights.tolist() == [1.0, 2.0]
    assert [dict(s) for s in mixture.sources] == [{1: 1.0}, {2: 0.5, 3: 1.5}]
    np.testing.assert_array_equal(mixture.covs[1], np.eye(3) * 0.01)
