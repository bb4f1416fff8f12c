import numpy as np
import pytest

from groundsym.errors import ObservationError
from groundsym.observation import Observation


def test_observation_is_frozen_and_read_only() -> None:
    obs = Observation("milk", [1.0, 2.0, 0.9], np.eye(3) * 1e-4, "putdown", "stow", 3.0, "milk-1")
    assert obs.is_support
    assert obs.object == "milk-1"
    with pytest.raises(ValueError):
        obs.mean[0] = 5.0
    assert Observation("cup", [0, 0, 0], np.eye(3)).object == "cup"


@pytest.mark.parametrize(
    ("mean", "cov", "action", "message"),
    [
        ([0, 0], np.eye(3), "seen", "mean must have shape (3,), got (2,)"),
        ([0, np.nan, 0], np.eye(3), "seen", "mean must be finite"),
        ([0, 0, 0], np.eye(2), "seen", "cov must have shape (3, 3), got (2, 2)"),
        ([0, 0, 0], [[1, 2, 0], [0, 1, 0], [0, 0, 1]], "seen", "cov must be symmetric"),
        ([0, 0, 0], -np.eye(3), "seen", "cov must be positive-definite"),
        ([0, 0, 0], np.eye(3), "grasp", "action must be one of seen, pickup, putdown"),
    ],
)
def test_bad_observations_are_refused(mean, cov, action, message) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ObservationError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Observation("cup", mean, cov, action)


def test_json_round_trip_and_sigma() -> None:
    obs = Observation.from_json(
        {"label": "cup", "mean": [1, 2, 3], "sigma": 0.01, "action": "pickup"}
    )
    assert np.allclose(obs.cov, np.eye(3) * 1e-4)
    again = Observation.from_json(obs.to_json())
    assert again.to_json() == obs.to_json()
    with pytest.raises(ObservationError, match="exactly one of 'cov' and 'sigma'"):
        Observation.from_json({"label": "cup", "mean": [1, 2, 3]})
    with pytest.raises(ObservationError, match="unknown field 'colour'"):
        Observation.from_json({"label": "cup", "mean": [1, 2, 3], "sigma": 1, "colour": 1})


@pytest.mark.parametrize("field", ["mean", "sigma", "time"])
def test_integers_of_400_digits_are_refused_not_a_traceback(field: str) -> None:
    huge = 10**400
    record: dict[str, object] = {"label": "cup", "mean": [0, 0, 1], "sigma": 0.01}
    record[field] = [huge, 0, 1] if field == "mean" else huge
    with pytest.raises(ObservationError, match=f"^{field} must be .*\\.\\.\\.$"):
        Observation.from_json(record)


@pytest.mark.parametrize(
    ("record", "message"),
    [
        (
            {"label": "Milk", "object": "milk-2", "mean": [0, 0, 1], "sigma": 0.01},
            "label must be a lower-case name (a letter, then letters, digits, '-' or '_'), "
            "got 'Milk'",
        ),
        (
            {"label": "milk", "object": "Milk-2", "mean": [0, 0, 1], "sigma": 0.01},
            "object must be a lower-case name (a letter, then letters, digits, '-' or '_'), "
            "got 'Milk-2'",
        ),
        (
            {"label": "milk", "mean": [0, 0, 1], "sigma": True},
            "sigma must be a positive number of metres, got True",
        ),
        (
            {"label": "milk", "mean": [True, 0, 1], "sigma": 0.01},
            "mean must be numbers, got [True, 0, 1]",
        ),
        (
            {"label": "milk", "mean": ["0", "0", "1"], "sigma": 0.01},
            "mean must be numbers, got ['0', '0', '1']",
        ),
        (
            {"label": "milk", "mean": [[0, 0], 1, 2], "sigma": 0.01},
            "mean must be numbers, got [[0, 0], 1, 2]",
        ),
    ],
)
def test_names_and_numbers_are_checked_at_the_door(record: dict, message: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ObservationError) as error:
        Observation.from_json(record)
    assert str(error.value) == message


def test_enclosed_round_trips_and_is_checked() -> None:
    inside = Observation.isotropic("milk", [1.0, 0.0, 1.0], 0.02, "putdown", enclosed=True)
    assert inside.to_json()["enclosed"] is True
    assert Observation.from_json(inside.to_json()).enclosed is True
    unknown = Observation.isotropic("milk", [1.0, 0.0, 1.0], 0.02, "putdown")
    assert "enclosed" not in unknown.to_json()
    assert (
        Observation.from_json({"label": "milk", "mean": [0, 0, 0], "sigma": 0.1}).enclosed is None
    )
    with pytest.raises(ObservationError, match="enclosed must be true, false or null, got 1"):
        Observation.from_json({"label": "milk", "mean": [0, 0, 0], "sigma": 0.1, "enclosed": 1})
