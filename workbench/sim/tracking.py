"""A tracking episode: one controller follows one reference on the simulated robot.

The shared protocol of ``workbench track``, the PSO tuner and the controller baselines::

    run = run_tracking(reference, controller, config, seed=0)           # open field
    run = run_tracking(reference, controller, config, seed=0, grid=grid, movers=[spec])
    tracking_metrics(run, reference)                                     # workbench.sim.metrics

The controller (workbench.core.control) is used as::

    state = controller.initial_state(reference)
    command, state = controller.step(state, sensed_robot_state, reference)  # every control period
    state.telemetry()                                                       # dict of floats, logged

The robot starts on the first reference pose, moving at the first reference speed; sim
time starts at the reference's first time stamp, so ``RobotState.t_s`` and the
reference's ``t_s`` share one clock. The episode ends when the robot, after the
reference's duration, is within ``end_tolerance_m`` of its last point (``reached_end``),
when it touches an obstacle (``collided``), or at ``max_time_s`` (default: reference
duration + 10 s). A grid of None is an open field around the reference.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.config import Config
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command
from workbench.errors import InputError, PlanningError
from workbench.sim.movers import MoverSpec
from workbench.sim.plant import Plant
from workbench.sim.world import open_field_grid

END_TOLERANCE_M = 0.2  # how close to the reference's last point counts as "arrived"
EXTRA_TIME_S = 10.0  # default time allowed beyond the reference's duration


@dataclass(frozen=True, eq=False)
class TrackingRun:
    """One row per control period: the true and sensed state at the tick, the command issued."""

    t_s: np.ndarray
    x_m: np.ndarray  # true pose
    y_m: np.ndarray
    psi_rad: np.ndarray
    v_mps: np.ndarray  # true body-frame forward speed
    w_radps: np.ndarray  # true yaw rate
    sensed_x_m: np.ndarray  # what the controller got (noisy, late)
    sensed_y_m: np.ndarray
    sensed_psi_rad: np.ndarray
    cmd_v_mps: np.ndarray
    cmd_w_radps: np.ndarray
    telemetry: dict[str, np.ndarray] = field(default_factory=dict)
    collided: bool = False
    collision_time_s: float = math.nan
    collision_kind: str = ""  # "static" | "border" | "mover" | ""
    reached_end: bool = False
    end_time_s: float = math.nan  # sim time when the episode stopped
    final_pose: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    @property
    def xy(self) -> np.ndarray:
        return np.column_stack([self.x_m, self.y_m])

    @property
    def duration_s(self) -> float:
        return float(self.end_time_s - self.t_s[0]) if len(self.t_s) else 0.0

    def __len__(self) -> int:
        return len(self.t_s)


def _telemetry_arrays(rows: list[dict[str, float]]) -> dict[str, np.ndarray]:
    """Column arrays of the logged telemetry; keys missing in a row become NaN there."""
    keys: dict[str, None] = {}
    for row in rows:
        keys.update(dict.fromkeys(row))
    return {k: np.array([float(row.get(k, math.nan)) for row in rows]) for k in keys}


def run_tracking(
    reference: Trajectory,
    controller: Any,
    config: Config,
    seed: int,
    grid: OccupancyGrid | None = None,
    movers: Iterable[MoverSpec] = (),
    max_time_s: float | None = None,
    end_tolerance_m: float = END_TOLERANCE_M,
) -> TrackingRun:
    """Run ``controller`` along ``reference`` in the simulated world; see the module doc."""
    if max_time_s is not None and not (math.isfinite(max_time_s) and max_time_s > 0):
        raise InputError(f"max_time_s must be positive, got {max_time_s}")
    t0 = float(reference.t_s[0])
    duration = reference.duration_s
    limit_s = duration + EXTRA_TIME_S if max_time_s is None else float(max_time_s)
    if grid is None:
        grid = open_field_grid(reference.xy)
    start = (float(reference.x_m[0]), float(reference.y_m[0]), float(reference.psi_rad[0]))
    if not bool(grid.in_bounds(np.array(start[:2]))):
        raise InputError(f"the reference starts at ({start[0]:.2f}, {start[1]:.2f}) m, outside the map {grid.bounds_m}")
    plant = Plant(grid, config, start=start, seed=seed, movers=movers, v0_mps=float(reference.v_mps[0]), t0_s=t0)
    end_xy = np.array([reference.x_m[-1], reference.y_m[-1]])
    # Tick count instead of a float comparison of times: the same number of ticks every run.
    max_ticks = int(math.ceil(limit_s / plant.clock.control_period_s - 1e-9))

    cols: dict[str, list[float]] = {k: [] for k in ("t", "x", "y", "psi", "v", "w", "sx", "sy", "spsi", "cv", "cw")}
    telemetry_rows: list[dict[str, float]] = []
    state = controller.initial_state(reference)
    reached = False
    for _ in range(max_ticks):
        true = plant.true_state()
        sensed = plant.sense()
        command, state = controller.step(state, sensed, reference)
        v_cmd, w_cmd = float(command.v_mps), float(command.w_radps)
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise PlanningError(f"controller returned a non-finite command ({v_cmd}, {w_cmd}) at t = {true.t_s:.3f} s")
        for key, value in zip(cols, (true.t_s, true.x_m, true.y_m, true.psi_rad, true.v_mps, true.w_radps,
                                     sensed.x_m, sensed.y_m, sensed.psi_rad, v_cmd, w_cmd)):
            cols[key].append(value)
        telemetry = getattr(state, "telemetry", None)
        telemetry_rows.append(telemetry() if callable(telemetry) else {})

        plant.advance(Command(v_cmd, w_cmd))
        if plant.collision is not None:
            break
        if plant.time_s - t0 >= duration - 1e-9:
            x, y, _ = plant.robot.pose()
            if math.hypot(x - end_xy[0], y - end_xy[1]) <= end_tolerance_m:
                reached = True
                break

    hit = plant.collision
    a = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    return TrackingRun(
        t_s=a["t"], x_m=a["x"], y_m=a["y"], psi_rad=a["psi"], v_mps=a["v"], w_radps=a["w"],
        sensed_x_m=a["sx"], sensed_y_m=a["sy"], sensed_psi_rad=a["spsi"],
        cmd_v_mps=a["cv"], cmd_w_radps=a["cw"],
        telemetry=_telemetry_arrays(telemetry_rows),
        collided=hit is not None,
        collision_time_s=hit.t_s if hit is not None else math.nan,
        collision_kind=hit.kind if hit is not None else "",
        reached_end=reached,
        end_time_s=plant.time_s,
        final_pose=plant.robot.pose(),
    )
