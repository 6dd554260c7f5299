"""Episode metrics of section 4.2, computed once from an episode's log.

All distances use the TRUE robot pose (not the sensed one), sampled every control period:

- ``success``: the goal was reached (centre within ``supervisor.goal_tolerance_m``) with
  no collision within the scenario's time limit.
- ``mean_tracking_error_m``: mean Euclidean distance from the robot to the closest point
  of the reference being tracked at that time (the polyline of its samples), over all
  periods with a reference.
- ``max_lateral_error_m``: peak |signed perpendicular offset| from that reference.
- ``recovery_time_s``: mean over replanning incidents of the time from the trigger until
  the tracking error stays below ``supervisor.recovery_error_m`` (default 0.1 m) for
  ``supervisor.recovery_hold_s`` (1 s) while no trigger is active and the collision
  monitor is not holding the robot; the start of that 1 s window ends the incident. An
  incident still open when the run ends counts until the end. 0 when nothing triggered.
- ``runtime_s``: sim seconds from the start until the episode ended (at the goal in a
  successful run).
- ``min_clearance_m``: smallest distance from the robot's footprint (its 0.82 m x 0.58 m
  rectangle) to any obstacle surface: walls and obstacles exactly (python-fcl against
  the map's boxes) wherever it is below 0.5 m, movers from their discs.

    metrics = episode_metrics(log, events, "goal", t_end_s, config, recovery.times_s)
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.events import event


class RecoveryTracker:
    """Online recovery timing: ``on_trigger`` opens an incident, ``on_sample`` closes it."""

    def __init__(self, threshold_m: float, hold_s: float):
        self.threshold_m = threshold_m
        self.hold_s = hold_s
        self.t_trigger: float | None = None
        self.window_start: float | None = None
        self.times_s: list[float] = []
        self._events: list[tuple] = []

    @property
    def active(self) -> bool:
        return self.t_trigger is not None

    def on_trigger(self, t_s: float) -> None:
        if self.t_trigger is None:
            self.t_trigger = t_s
        self.window_start = None  # a trigger that still holds is not a recovery

    def on_sample(self, t_s: float, error_m: float, ok: bool) -> None:
        if self.t_trigger is None:
            return
        if ok and math.isfinite(error_m) and error_m < self.threshold_m:
            if self.window_start is None:
                self.window_start = t_s
            if t_s - self.window_start >= self.hold_s - 1e-9:
                rt = self.window_start - self.t_trigger
                self.times_s.append(rt)
                self._events.append(event(t_s, "recovery", f"{rt:.2f} s after the trigger at {self.t_trigger:.2f} s"))
                self.t_trigger = None
                self.window_start = None
        else:
            self.window_start = None

    def close(self, t_end_s: float) -> None:
        """End of the run: an open incident counts until its window start or the end."""
        if self.t_trigger is None:
            return
        end = self.window_start if self.window_start is not None else t_end_s
        self.times_s.append(end - self.t_trigger)
        self._events.append(event(t_end_s, "recovery", f"open at the end: {end - self.t_trigger:.2f} s"))
        self.t_trigger = None

    def pop_events(self) -> list[tuple]:
        out, self._events = self._events, []
        return out


def _finite(a) -> np.ndarray:
    a = np.asarray(a, float)
    return a[np.isfinite(a)]


def episode_metrics(log: dict, events, status: str, t_end_s: float, config, recovery_times_s=()) -> dict:
    """The metrics above from an episode's column log, event list and the recovery times
    its RecoveryTracker measured."""
    err = _finite(log.get("error_m", []))
    lat = _finite(np.abs(np.asarray(log.get("lateral_m", []), float)))
    clear = _finite(log.get("clearance_m", []))
    rec = list(recovery_times_s)
    kinds = [e[1] for e in events]
    dt = 1.0 / config.sim.control_hz
    return {
        "mean_tracking_error_m": float(err.mean()) if err.size else math.nan,
        "max_lateral_error_m": float(lat.max()) if lat.size else math.nan,
        "recovery_time_s": float(np.mean(rec)) if rec else 0.0,
        "runtime_s": float(t_end_s),
        "min_clearance_m": float(clear.min()) if clear.size else math.nan,
        "triggers": kinds.count("trigger"),
        "replans": kinds.count("replan_end"),
        "recoveries": len(rec),
        "stopped_time_s": float(np.sum(log.get("stopped", [])) * dt),
    }
