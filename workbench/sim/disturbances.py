"""Disturbances of the simulated robot, all set by ``config.disturbance``.

- Ground adhesion by region: a factor scaling the traction limits (``Robot.set_adhesion``)
  inside rectangles ``"xmin ymin xmax ymax factor; ..."`` (later ones win), a default
  factor elsewhere.
- Lateral force pulses: a Poisson process of sideways pushes with random magnitude,
  duration, side and point of application along the body (so they also twist it).
- Sensing: the controller gets a past true state (latency plus a uniform sampling
  jitter, rounded to physics steps) with Gaussian noise on x, y, psi, v and w.

``enabled = false`` (``disturbances_off(config)``) gives exact, current sensing, no
pulses and full grip everywhere. Pulses and sensing noise draw from separate generators
spawned from one seed, so turning one off leaves the other's sequence unchanged::

    dist = Disturbances(config.disturbance, np.random.default_rng(seed), physics_dt_s=0.005)
    robot.set_adhesion(dist.adhesion_at(x, y))
    force_n, offset_m = dist.pulse_at(t_s)
    sensed = dist.sense(delay_line, t_s)
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from workbench.config import Config, DisturbanceConfig, with_value
from workbench.core.geometry import wrap_angle
from workbench.core.types import RobotState
from workbench.errors import InputError
from workbench.sim.robot import state_from_raw


def disturbances_off(config: Config) -> Config:
    """A copy of ``config`` with every disturbance off (exact sensing, no pulses, full grip)."""
    return with_value(config, "disturbance.enabled", False)


def parse_adhesion_regions(text: str) -> np.ndarray:
    """``"xmin ymin xmax ymax factor; ..."`` -> (K, 5) array; InputError naming the bad part.

    >>> parse_adhesion_regions("0 0 2 1 0.4").tolist()
    [[0.0, 0.0, 2.0, 1.0, 0.4]]
    """
    rows = []
    for part in text.replace("\n", ";").split(";"):
        if not part.strip():
            continue
        fields = part.replace(",", " ").split()
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != 5 or not all(math.isfinite(v) for v in values):
            raise InputError(f"disturbance.adhesion_regions: '{part.strip()}' is not 'xmin ymin xmax ymax factor'")
        x0, y0, x1, y1, f = values
        if x1 <= x0 or y1 <= y0 or not 0.0 < f <= 1.0:
            raise InputError(
                f"disturbance.adhesion_regions: '{part.strip()}' needs xmin < xmax, ymin < ymax and 0 < factor <= 1"
            )
        rows.append(values)
    return np.asarray(rows, dtype=float).reshape(-1, 5)


class SensorDelayLine:
    """The last true states, one per physics step, newest last: what a late sensor reads.

    ``push_raw`` keeps the robot's raw tuple and builds the RobotState only when it is
    read: most recorded states are never sensed, and the plant records every 5 ms.
    """

    def __init__(self, max_age_steps: int):
        self._states: deque = deque(maxlen=max_age_steps + 1)

    def push(self, state: RobotState) -> None:
        self._states.append(state)

    def push_raw(self, t_s: float, raw: tuple) -> None:
        """Record ``Robot.raw_state()`` taken at ``t_s``."""
        self._states.append((t_s, raw))

    def sample(self, age_steps: int) -> RobotState:
        """The state ``age_steps`` physics steps ago (the oldest one kept if younger history)."""
        if not self._states:
            raise RuntimeError("sensor delay line is empty: push the initial state first")
        item = self._states[-1 - min(age_steps, len(self._states) - 1)]
        return item if isinstance(item, RobotState) else state_from_raw(*item)


class Disturbances:
    """Adhesion map, pulse schedule and sensing model of one episode (seeded)."""

    def __init__(self, cfg: DisturbanceConfig, rng: np.random.Generator, physics_dt_s: float):
        self.cfg = cfg
        self.enabled = bool(cfg.enabled)
        self.dt_s = float(physics_dt_s)
        self.regions = parse_adhesion_regions(cfg.adhesion_regions)  # checked even when off
        self._pulse_rng, self._sense_rng = rng.spawn(2)
        # The pulse in progress or the next one: (start_s, end_s, force_n, offset_m).
        self._pulse: tuple[float, float, float, float] | None = None
        self._pulse_from_s: float | None = None
        self.pulses: list[tuple[float, float, float, float]] = []  # every pulse drawn, for logs

    @property
    def max_age_steps(self) -> int:
        """The longest delay the sensing model can ask of a SensorDelayLine."""
        if not self.enabled:
            return 0
        return int(math.ceil((self.cfg.sensor_latency_s + self.cfg.sampling_jitter_s) / self.dt_s)) + 1

    # --- ground -----------------------------------------------------------------------
    def adhesion_at(self, x_m: float, y_m: float) -> float:
        if not self.enabled:
            return 1.0
        factor = self.cfg.adhesion_default
        # Few rectangles: a plain loop beats numpy's call overhead here; the last match wins.
        for x0, y0, x1, y1, f in self.regions.tolist():
            if x0 <= x_m < x1 and y0 <= y_m < y1:
                factor = f
        return factor

    # --- pulses -----------------------------------------------------------------------
    def _draw_pulse(self, after_s: float) -> tuple[float, float, float, float]:
        c = self.cfg
        rng = self._pulse_rng
        start = after_s + rng.exponential(1.0 / c.pulse_rate_hz)
        duration = rng.uniform(*c.pulse_duration_s)
        magnitude = rng.uniform(*c.pulse_force_n)
        side = 1.0 if rng.random() < 0.5 else -1.0
        # Where along the body it hits, as a fraction of the half-length: +-0.5 of it.
        offset_frac = rng.uniform(-0.5, 0.5)
        pulse = (float(start), float(start + duration), float(side * magnitude), float(offset_frac))
        self.pulses.append(pulse)
        return pulse

    def pulse_at(self, t_s: float, half_length_m: float = 0.41) -> tuple[float, float]:
        """(lateral force N, offset m ahead of the centre) acting at sim time ``t_s``."""
        if not self.enabled or self.cfg.pulse_rate_hz <= 0 or self.cfg.pulse_force_n[1] <= 0:
            return 0.0, 0.0
        if self._pulse is None:
            self._pulse = self._draw_pulse(t_s)
        while t_s >= self._pulse[1]:  # that one is over: schedule the next after its end
            self._pulse = self._draw_pulse(self._pulse[1])
        start, _, force, offset_frac = self._pulse
        if t_s < start:
            return 0.0, 0.0
        return force, offset_frac * half_length_m

    # --- sensing ----------------------------------------------------------------------
    def sense(self, delay_line: SensorDelayLine, t_s: float) -> RobotState:
        """The state the controller gets at ``t_s``: late, noisy, stamped with ``t_s``."""
        if not self.enabled:
            true = delay_line.sample(0)
            return RobotState(t_s, true.x_m, true.y_m, true.psi_rad, true.v_mps, true.w_radps)
        c = self.cfg
        rng = self._sense_rng
        age_s = c.sensor_latency_s + (rng.uniform(0.0, c.sampling_jitter_s) if c.sampling_jitter_s > 0 else 0.0)
        s = delay_line.sample(int(round(age_s / self.dt_s)))
        n = rng.standard_normal(5)
        psi = s.psi_rad + c.pose_noise_psi_rad * n[2]
        return RobotState(
            t_s=t_s,
            x_m=s.x_m + c.pose_noise_xy_m * n[0],
            y_m=s.y_m + c.pose_noise_xy_m * n[1],
            psi_rad=wrap_angle(psi),
            v_mps=s.v_mps + c.velocity_noise_mps * n[3],
            w_radps=s.w_radps + c.yaw_rate_noise_radps * n[4],
        )
