"""The kitchen's tunables: settling, layout attempts, door travel and observation noise."""

from __future__ import annotations

from dataclasses import dataclass, field

from groundsym.errors import SettingsError
from sim.robot import RobotSettings


@dataclass(frozen=True, slots=True)
class KitchenSettings:
    """Tunables of the kitchen: settling, layout attempts, observation noise (steps, m)."""

    settle_steps: int = 60  # after a put-down (0.25 s)
    initial_settle_steps: int = 240  # after the layout (1 s)
    articulation_waypoints: int = 5  # positions a door or drawer passes when moved
    layout_attempts: int = 200
    action_sigma: float = 0.005  # σ (m) of the robot's own pickup/putdown observations
    robot: RobotSettings = field(default_factory=RobotSettings)

    def __post_init__(self) -> None:
        if min(self.settle_steps, self.initial_settle_steps, self.layout_attempts) < 1:
            raise SettingsError("settle steps and layout attempts must be at least 1")
        if self.action_sigma <= 0:
            raise SettingsError(f"action_sigma must be positive (m), got {self.action_sigma}")
