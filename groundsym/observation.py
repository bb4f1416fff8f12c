"""Observations: where an object of a class was seen, picked up or put down."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.errors import ObservationError

#: The actions an observation can come from.
ACTIONS: Final = ("seen", "pickup", "putdown")
#: The actions whose positions are support locations (paper Section IV-A).
SUPPORT_ACTIONS: Final = frozenset({"pickup", "putdown"})


#: A legal name as groundsym writes it in PDDL, for classes, objects and places: a
#: lower-case letter, then letters, digits, '-' or '_'. Every stage checks names with it.
NAME: Final = re.compile(r"[a-z][a-z0-9_-]*\Z")


def _plain_numbers(values: object) -> bool:
    """Return True unless values (nested lists) hold a boolean, a string or None."""
    if isinstance(values, list | tuple):
        return all(_plain_numbers(v) for v in values)
    return not isinstance(values, bool | str | bytes) and values is not None


def _finite_number(value: object) -> bool:
    """Return True for an int or float (not a bool) that is a finite float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an integer of hundreds of digits
        return False


def _short(values: object) -> str:
    text = repr(values)
    return text if len(text) <= 80 else text[:77] + "..."


def readonly(values: ArrayLike, shape: tuple[int, ...], what: str) -> NDArray[np.float64]:
    """Return a read-only float64 copy of values, checked for shape and finiteness."""
    if not _plain_numbers(values):
        raise ObservationError(f"{what} must be numbers, got {_short(values)}")
    try:
        array = np.array(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ObservationError(f"{what} must be numbers, got {_short(values)}") from exc
    if array.shape != shape:
        raise ObservationError(f"{what} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ObservationError(f"{what} must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


#: The smallest variance an observation may state (m²): a standard deviation of 1 µm,
#: far below any sensor's. Smaller ones make the determinants of the merge test underflow
#: to zero (three variances of 1e-300 multiply to 0.0).
MIN_VARIANCE: Final = 1e-12


def check_covariance(cov: NDArray[np.float64], what: str = "covariance") -> None:
    """Raise ObservationError unless cov is symmetric positive-definite, no variance tiny."""
    if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-12):
        raise ObservationError(f"{what} must be symmetric, got {cov.tolist()}")
    try:
        np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        raise ObservationError(
            f"{what} must be positive-definite (m², all eigenvalues > 0), "
            f"got eigenvalues {np.linalg.eigvalsh(cov).tolist()}"
        ) from None
    smallest = float(np.linalg.eigvalsh(cov)[0])
    if smallest < MIN_VARIANCE:
        raise ObservationError(
            f"{what} states a variance of {smallest:.3g} m²: expected at least {MIN_VARIANCE:g} "
            "m² (a standard deviation of 1 µm; no sensor is surer)"
        )


@dataclass(frozen=True, slots=True, eq=False)
class Observation:
    """One observation of an object: class label, position Gaussian (m, m²), action, task, time.

    ``mean`` is a read-only (3,) array in the world frame (z up, metres); ``cov`` a
    read-only (3, 3) symmetric positive-definite covariance in m². ``object`` names the
    instance (``milk-1``) and defaults to the label. ``enclosed`` says whether the robot
    had to open a door or a drawer to reach the spot (a pickup from, or a putdown into, a
    container): True, False, or None when not known (a seen object, an old record).
    Grounding uses it as evidence of containment (:mod:`groundsym.grounding.evidence`).
    """

    label: str
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    action: str = "seen"
    task: str | None = None
    time: float | None = None
    object: str = field(default="")
    enclosed: bool | None = None

    def __post_init__(self) -> None:
        for what, name in (("label", self.label), ("object", self.object or self.label)):
            if not isinstance(name, str) or not NAME.match(name):
                raise ObservationError(
                    f"{what} must be a lower-case name (a letter, then letters, digits, '-' "
                    f"or '_'), got {name!r}"
                )
        object.__setattr__(self, "mean", readonly(self.mean, (3,), "mean"))
        object.__setattr__(self, "cov", readonly(self.cov, (3, 3), "cov"))
        check_covariance(self.cov, "cov")
        if self.action not in ACTIONS:
            raise ObservationError(
                f"action must be one of {', '.join(ACTIONS)}, got {self.action!r}"
            )
        if self.time is not None and not _finite_number(self.time):
            raise ObservationError(
                f"time must be a finite number of seconds, got {_short(self.time)}"
            )
        if not self.object:
            object.__setattr__(self, "object", self.label)
        if self.enclosed is not None and not isinstance(self.enclosed, bool):
            raise ObservationError(
                f"enclosed must be true, false or null, got {_short(self.enclosed)}"
            )

    @property
    def is_support(self) -> bool:
        """Return True for pickup and putdown observations (support locations)."""
        return self.action in SUPPORT_ACTIONS

    @classmethod
    def isotropic(
        cls,
        label: str,
        mean: ArrayLike,
        sigma: float,
        action: str = "seen",
        task: str | None = None,
        time: float | None = None,
        object: str = "",
        enclosed: bool | None = None,
    ) -> Observation:
        """Return an observation whose covariance is sigma² · I (sigma in metres)."""
        if not _finite_number(sigma) or sigma <= 0:
            raise ObservationError(
                f"sigma must be a positive number of metres, got {_short(sigma)}"
            )
        return cls(
            label,
            readonly(mean, (3,), "mean"),
            np.eye(3) * float(sigma) ** 2,
            action,
            task,
            time,
            object,
            enclosed,
        )

    def to_json(self) -> dict[str, Any]:
        """Return the JSON Lines record of this observation."""
        record: dict[str, Any] = {
            "label": self.label,
            "object": self.object,
            "mean": self.mean.tolist(),
            "cov": self.cov.tolist(),
            "action": self.action,
        }
        if self.task is not None:
            record["task"] = self.task
        if self.time is not None:
            record["time"] = self.time
        if self.enclosed is not None:
            record["enclosed"] = self.enclosed
        return record

    @classmethod
    def from_json(cls, record: Any) -> Observation:
        """Return the observation of a JSON Lines record; raise ObservationError if it is bad."""
        if not isinstance(record, dict):
            raise ObservationError(f"expected a JSON object, got {type(record).__name__}")
        known = {"label", "object", "mean", "cov", "sigma", "action", "task", "time", "enclosed"}
        extra = sorted(set(record) - known)
        if extra:
            raise ObservationError(
                f"unknown field {extra[0]!r} (known: {', '.join(sorted(known))})"
            )
        if "label" not in record or "mean" not in record:
            raise ObservationError("an observation needs 'label' and 'mean'")
        if ("cov" in record) == ("sigma" in record):
            raise ObservationError("an observation needs exactly one of 'cov' and 'sigma'")
        task = record.get("task")
        if task is not None and not isinstance(task, str):
            raise ObservationError(f"task must be a string, got {task!r}")
        name = record.get("object", "")
        if not isinstance(name, str):
            raise ObservationError(f"object must be a string, got {name!r}")
        action = record.get("action", "seen")
        time = record.get("time")
        if isinstance(time, bool):
            raise ObservationError(f"time must be a number, got {time!r}")
        enclosed = record.get("enclosed")
        if enclosed is not None and not isinstance(enclosed, bool):
            raise ObservationError(f"enclosed must be true, false or null, got {enclosed!r}")
        if "sigma" in record:
            return cls.isotropic(
                record["label"],
                record["mean"],
                record["sigma"],
                action,
                task,
                time,
                name,
                enclosed,
            )
        return cls(
            record["label"], record["mean"], record["cov"], action, task, time, name, enclosed
        )
