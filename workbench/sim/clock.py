"""Sim time: a fixed physics step, control and planning ticks counted in physics steps.

Time is an integer step count times ``physics_dt_s`` (never a running float sum), so two
runs with the same inputs see exactly the same time stamps::

    clock = SimClock.from_config(config.sim)      # InputError if dt does not divide 1/control_hz
    for step in range(n):
        if clock.is_control_tick(step): ...        # every clock.steps_per_control steps
        if clock.is_planning_tick(step): ...       # 20 Hz, the first step at or after each tick
        t_s = clock.time_s(step)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from workbench.config import SimConfig
from workbench.errors import InputError

# Relative tolerance when checking that the physics step divides the control period:
# 0.02 / 0.005 is 3.9999999999999996 in floating point.
_DIVIDES_RTOL = 1e-9


@dataclass(frozen=True)
class SimClock:
    physics_dt_s: float
    steps_per_control: int
    planning_hz: float
    t0_s: float = 0.0

    @classmethod
    def from_config(cls, sim: SimConfig, t0_s: float = 0.0) -> SimClock:
        period_s = 1.0 / sim.control_hz
        ratio = period_s / sim.physics_dt_s
        steps = round(ratio)
        if steps < 1 or abs(ratio - steps) > _DIVIDES_RTOL * ratio:
            raise InputError(
                f"sim.physics_dt_s = {sim.physics_dt_s} s does not divide the control period "
                f"{period_s:g} s (1 / sim.control_hz)"
            )
        return cls(physics_dt_s=float(sim.physics_dt_s), steps_per_control=int(steps), planning_hz=float(sim.planning_hz), t0_s=float(t0_s))

    @property
    def control_period_s(self) -> float:
        return self.steps_per_control * self.physics_dt_s

    def time_s(self, step: int) -> float:
        """Sim time at the start of physics step ``step``."""
        return self.t0_s + step * self.physics_dt_s

    def is_control_tick(self, step: int) -> bool:
        return step % self.steps_per_control == 0

    def planning_tick_index(self, step: int) -> int:
        """How many planning ticks are due by physics step ``step`` (tick 0 at step 0)."""
        # The small epsilon keeps exact multiples (0.05 s / 0.005 s) on the right side.
        return math.floor(step * self.physics_dt_s * self.planning_hz + 1e-9)

    def is_planning_tick(self, step: int) -> bool:
        """True on the first physics step at or after each planning time k / planning_hz."""
        return step == 0 or self.planning_tick_index(step) > self.planning_tick_index(step - 1)
