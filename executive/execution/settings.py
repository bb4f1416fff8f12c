"""The bounds of an episode: replans, steps, putdown samples, when to re-home, when to look."""

from __future__ import annotations

from dataclasses import dataclass

from groundsym.errors import SettingsError


@dataclass(frozen=True, slots=True)
class ExecutiveSettings:
    """Bounds of an episode.

    ``max_replans`` bounds the replans after the first plan; ``no_progress`` ends the
    episode when the same discrepancy comes back that many times with no goal gained;
    ``max_steps`` bounds the steps dispatched; ``place_attempts`` the putdown samples;
    after ``full_after`` putdowns of one item that found no pose at one place, the
    backend is asked for another home for it (stow-away only); after ``survey_after``
    picks that did not find their item where it was believed, the robot looks around
    from every stand once more (once an episode).
    """

    max_replans: int = 10
    planner_timeout: float = 30.0
    place_attempts: int = 60
    no_progress: int = 3
    max_steps: int = 120
    survey: bool = False  # look at every place once before planning
    full_after: int = 2  # putdowns with no pose at a place before a new home is asked for
    survey_after: int = 2  # picks that found no object before one more look from every stand

    def __post_init__(self) -> None:
        for name in (
            "max_replans",
            "place_attempts",
            "no_progress",
            "max_steps",
            "full_after",
            "survey_after",
        ):
            value = getattr(self, name)
            low = 0 if name == "max_replans" else 1
            if not isinstance(value, int) or value < low:
                raise SettingsError(f"{name} must be a whole number ≥ {low}, got {value!r}")
        if not self.planner_timeout > 0:
            raise SettingsError(f"planner_timeout must be > 0 s, got {self.planner_timeout!r}")
