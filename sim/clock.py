"""The kitchen's clock: physics steps at 240 Hz plus base travel, in simulated seconds."""

from __future__ import annotations

import time as wallclock

from sim.bullet import PHYSICS_HZ, p


class Clock:
    """Steps the physics of one client and counts simulated seconds (steps and base travel)."""

    def __init__(self, client: int, gui: bool) -> None:
        self.client = client
        self.gui = gui  # with a window, each step also waits its real duration
        self.steps = 0
        self.travel = 0.0  # seconds of base travel

    def step(self, n: int) -> None:
        """Advance the physics by n steps."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
            if self.gui:
                wallclock.sleep(1.0 / PHYSICS_HZ)
        self.steps += n

    def time(self) -> float:
        """Return simulated seconds: physics steps at 240 Hz plus base travel."""
        return self.steps / PHYSICS_HZ + self.travel
