"""What an episode measures: the per-control-period log and the metrics made from it.

The episode hands the recorder its planning-period report and, every control period,
the true and sensed state, the command and the navigator's telemetry; the recorder logs
them with the tracking error, the footprint clearance and the recovery timing (the
definitions are in ``workbench.sim.nav_metrics``)::

    rec = EpisodeRecorder(config)
    rec.on_planning_period(t_s, report)          # once per planning period
    rec.add_references(t_s, report)              # any other report (reset, replan)
    events = rec.on_control_period(true, sensed, command, tel, nav.error_reference,
                                   truth_fields, world.movers)  # recovery events, if any
    live = rec.running_metrics()                 # cheap: only the new samples are read
    events += rec.close(t_end_s)
    log = rec.columns()
    metrics = rec.metrics(log, events, "goal", t_end_s)
"""

from __future__ import annotations

import math

import numpy as np

from workbench.config import Config
from workbench.core.footprint import checker_for, robot_radius_m
from workbench.core.geometry import closest_sample
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.navigation.monitor import footprint_points
from workbench.core.navigation.navigator import NavigatorReport
from workbench.core.types import Command, RobotState
from workbench.sim.metrics import project_on_polyline
from workbench.sim.nav_metrics import RecoveryTracker, episode_metrics

# The clearance metric is exact (python-fcl) wherever the robot is closer than this to a wall.
_EXACT_CLEARANCE_BELOW_M = 0.5
LOG_COLUMNS = ("t", "x", "y", "psi", "v", "w", "sx", "sy", "spsi", "cmd_v", "cmd_w", "error_m", "lateral_m",
               "clearance_m", "stopped", "has_ref")


class EpisodeRecorder:
    """The measurements of one run, from its start (or the episode's last reset)."""

    def __init__(self, config: Config):
        # Built again on every episode reset; robot and sim changes reset the episode, so
        # the footprint and control rate read here stay current, while the recovery
        # thresholds hold from the reset on.
        self.config = config
        self.outline = footprint_points(config)
        self.recovery = RecoveryTracker(config.supervisor.recovery_error_m, config.supervisor.recovery_hold_s)
        self.log: dict[str, list] = {k: [] for k in LOG_COLUMNS}
        self.telemetry_log: list[dict] = []
        self.references: list[tuple[float, np.ndarray]] = []
        # What a recording needs besides the log: the map after every change, the movers
        # every control period, the global plan's raw path whenever it changes.
        self.world: list[tuple[float, object]] = []  # (t_s, OccupancyGrid)
        self.movers: list[tuple[float, np.ndarray]] = []  # (t_s, (K, 5) x, y, vx, vy, radius)
        self.plans: list[tuple[float, np.ndarray]] = []  # (t_s, (N, 2) waypoints)
        self._plan = None
        self._error_reference = None  # what the tracking error was last measured against ...
        self._error_index = None  # ... and its sample closest to the robot then
        self._triggered = False  # the navigator reported a trigger in this planning period
        self._acc = {"n": 0, "sum": 0.0, "count": 0, "min_clear": math.inf, "max_lat": 0.0}

    # --- feeding ---------------------------------------------------------------------------
    def on_planning_period(self, t_s: float, report: NavigatorReport) -> None:
        """The planning period's report: a trigger opens a recovery incident."""
        self._triggered = report.trigger is not None
        if self._triggered:
            self.recovery.on_trigger(t_s)
        self.add_references(t_s, report)

    def add_references(self, t_s: float, report: NavigatorReport) -> None:
        """Every new reference the tracking error is measured against (the recording's references)."""
        t = round(t_s, 4)
        for ref in report.error_references:
            self.references.append((t, ref.as_array()))

    def add_world(self, t_s: float, grid) -> None:
        """The world's map from ``t_s`` on (the start's, then one after every change).

        Kept as a bare grid of its cells: the live grid carries the checkers and fields
        cached on it (python-fcl boxes included), which a recording never needs and
        which would otherwise stay alive for every edit of a long session."""
        self.world.append((round(t_s, 4), OccupancyGrid(grid.occupied, grid.resolution_m, grid.origin_xy)))

    def add_plan(self, t_s: float, plan) -> None:
        """The navigator's current plan; kept when it is a new one with a path."""
        if plan is not self._plan:
            self._plan = plan
            if plan is not None and len(plan.path_xy):
                self.plans.append((round(t_s, 4), np.array(plan.path_xy, float).reshape(-1, 2)))

    def on_control_period(self, true: RobotState, sensed: RobotState, command: Command, tel, error_reference,
                          truth_fields, movers) -> list[tuple]:
        """Log one control period; returns the recovery events it completed."""
        if movers or self.movers:  # from the first mover on, every period (also when none is left)
            self.movers.append((round(true.t_s, 4), np.array(
                [[*m.position_xy, *m.velocity_xy, m.spec.bounding_radius_m] for m in movers], float).reshape(-1, 5)))
        err, lat = self._tracking_error(true, error_reference)
        clear = self._clearance(true, truth_fields, movers)
        L = self.log
        for k, v in (("t", true.t_s), ("x", true.x_m), ("y", true.y_m), ("psi", true.psi_rad), ("v", true.v_mps),
                     ("w", true.w_radps), ("sx", sensed.x_m), ("sy", sensed.y_m), ("spsi", sensed.psi_rad),
                     ("cmd_v", command.v_mps), ("cmd_w", command.w_radps), ("error_m", err),
                     ("lateral_m", lat), ("clearance_m", clear), ("stopped", float(tel.stopped)),
                     ("has_ref", float(tel.following))):
            L[k].append(float(v))
        self.telemetry_log.append(tel.controller)
        ok = tel.following and not tel.stopped and not self._triggered
        self.recovery.on_sample(true.t_s, err, ok)
        return self.recovery.pop_events()

    def close(self, t_end_s: float) -> list[tuple]:
        """The run ended: an open recovery incident counts until then; returns its event."""
        self.recovery.close(t_end_s)
        return self.recovery.pop_events()

    def _tracking_error(self, true: RobotState, ref) -> tuple[float, float]:
        """Distance from the true position to the error reference near its closest sample."""
        if ref is None:
            return math.nan, math.nan
        if ref is not self._error_reference:
            self._error_reference, self._error_index = ref, None
        i = self._error_index = closest_sample(ref.x_m, ref.y_m, true.x_m, true.y_m, self._error_index,
                                               headings=ref.psi_rad)
        lo, hi = max(i - 3, 0), min(i + 4, len(ref))
        proj = project_on_polyline(np.array([[true.x_m, true.y_m]]), ref.xy[lo:hi])
        return float(proj.distance_m[0]), float(proj.lateral_m[0])

    def _clearance(self, true: RobotState, tf, movers) -> float:
        """Footprint to the nearest obstacle surface of the true map ``tf`` and the movers, in metres."""
        c, s = math.cos(true.psi_rad), math.sin(true.psi_rad)
        o = self.outline
        pts = np.column_stack([true.x_m + c * o[:, 0] - s * o[:, 1], true.y_m + s * o[:, 0] + c * o[:, 1]])
        # The exact footprint-to-box distance (python-fcl) of the true map where it can be
        # small; far from walls the lower bound centre clearance - circumradius is logged.
        bound = float(tf.clearance_at(np.array([true.x_m, true.y_m]))) - robot_radius_m(self.config)
        if bound > _EXACT_CLEARANCE_BELOW_M:
            clear = bound
        else:
            clear = checker_for(tf.grid, self.config.robot, tf.clearance_m).min_distance(
                np.array([[true.x_m, true.y_m]]), np.array([true.psi_rad]))
        for mv in movers:
            p = mv.position_xy
            d = float(np.min(np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]))) - mv.spec.bounding_radius_m
            clear = min(clear, d)
        return max(clear, 0.0)

    # --- reading ---------------------------------------------------------------------------
    def latest(self) -> dict:
        """The last control period's telemetry with its speed and tracking error (for a frame)."""
        tel = dict(self.telemetry_log[-1]) if self.telemetry_log else {}
        tel.update(v=float(self.log["v"][-1]) if self.log["v"] else 0.0,
                   error_m=float(self.log["error_m"][-1]) if self.log["error_m"] else math.nan)
        return tel

    def running_metrics(self) -> dict:
        """The live tracking, recovery and clearance metrics so far."""
        # Incremental over the samples added since the last call (the logs only grow).
        acc = self._acc
        errs, clear = self.log["error_m"], self.log["clearance_m"]
        new_e = np.asarray(errs[acc["n"]:], float)
        new_e = new_e[np.isfinite(new_e)]
        acc["sum"] += float(new_e.sum())
        acc["count"] += int(new_e.size)
        if len(clear) > acc["n"]:
            acc["min_clear"] = min(acc["min_clear"], min(clear[acc["n"]:]))
        new_lat = np.abs(np.asarray(self.log["lateral_m"][acc["n"]:], float))
        new_lat = new_lat[np.isfinite(new_lat)]
        if new_lat.size:
            acc["max_lat"] = max(acc["max_lat"], float(new_lat.max()))
        acc["n"] = len(errs)
        recoveries = self.recovery.times_s
        return {"mean_tracking_error_m": acc["sum"] / acc["count"] if acc["count"] else math.nan,
                "max_lateral_error_m": acc["max_lat"] if acc["count"] else math.nan,
                "recovery_time_s": float(np.mean(recoveries)) if recoveries else 0.0,
                "min_clearance_m": acc["min_clear"] if math.isfinite(acc["min_clear"]) else math.nan}

    def columns(self) -> dict[str, np.ndarray]:
        """The log as column arrays, the controller's telemetry as ``tel_<key>`` (NaN where a period lacks it)."""
        log = {k: np.asarray(v, float) for k, v in self.log.items()}
        keys: dict = {}
        for row in self.telemetry_log:
            keys.update(dict.fromkeys(row))
        for k in keys:
            log[f"tel_{k}"] = np.array([float(r.get(k, math.nan)) for r in self.telemetry_log])
        return log

    def metrics(self, log: dict, events, status: str, t_end_s: float) -> dict:
        """The episode metrics of ``columns()``'s log, the run's events and its recovery times."""
        return episode_metrics(log, events, status, t_end_s, self.config, self.recovery.times_s)
