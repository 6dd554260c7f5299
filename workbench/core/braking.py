"""Reference speeds from which the robot can still brake before a wall straight ahead.

The collision monitor (``workbench.core.monitor``) judges each command by braking it
out: held for one period plus the actuator lag, then stopped, roughly along the current
heading. A reference that drives at a wall faster than that allows (full speed into a
passage entrance that needs a last turn) is stopped by the monitor short of the turn,
misaligned and a few centimetres from the wall, where it stands while pushes arrive.
So every reference sample gets the speed whose reaction-plus-braking distance fits
the free run straight ahead: where the footprint gap along the heading first falls below
what the monitor keeps (its wall margin, or the gap the sample already has if smaller)::

    traj = brake_safe(traj, fields, config)
"""

from __future__ import annotations

import numpy as np

from workbench.config import Config
from workbench.core.fields import StaticFields
from workbench.core.margins import footprint_gap
from workbench.core.monitor import wall_margin_m
from workbench.core.trajectory import Trajectory, retimed

# Spacing of the probes straight ahead of each sample.
_PROBE_STEP_M = 0.05
# A probe counts as blocked only this much below the floor (the disc model's rounding).
_SLACK_M = 0.005


def reaction_time_s(config: Config) -> float:
    """How long the monitor's rollout drives on before braking bites: one control period
    plus the sensing age, then the actuator lag (counted three times, as the monitor does)."""
    ds = config.disturbance
    age_s = ds.sensor_latency_s + ds.sampling_jitter_s if ds.enabled else 0.0
    return 1.0 / config.sim.control_hz + age_s + 3.0 * config.robot.actuator_tau_s


def brake_speed_cap(traj: Trajectory, fields: StaticFields, config: Config) -> np.ndarray:
    """(N,) the highest speed at each sample from which reaction and braking end before
    the free run straight ahead does (inf where nothing is within a full-speed stop)."""
    rb = config.robot
    t_r, a = reaction_time_s(config), rb.a_max_mps2
    reach = rb.v_max_mps * t_r + rb.v_max_mps**2 / (2.0 * a)
    steps = _PROBE_STEP_M * np.arange(1, int(np.ceil(reach / _PROBE_STEP_M)) + 1)
    xy, psi = traj.xy, traj.psi_rad
    heading = np.column_stack([np.cos(psi), np.sin(psi)])
    ahead = xy[:, None, :] + steps[None, :, None] * heading[:, None, :]
    here = footprint_gap(fields, xy, psi, config)
    gaps = footprint_gap(fields, ahead, np.broadcast_to(psi[:, None], ahead.shape[:2]), config)
    blocked = gaps < (np.minimum(wall_margin_m(config), here) - _SLACK_M)[:, None]
    free_m = np.where(blocked.any(axis=1), steps[np.argmax(blocked, axis=1)] - _PROBE_STEP_M, np.inf)
    # v t_r + v^2 / (2 a) <= free  ->  v <= a (sqrt(t_r^2 + 2 free / a) - t_r)
    with np.errstate(invalid="ignore"):
        cap = a * (np.sqrt(t_r**2 + 2.0 * np.maximum(free_m, 0.0) / a) - t_r)
    return np.where(np.isfinite(free_m), cap, np.inf)


def brake_safe(traj: Trajectory, fields: StaticFields, config: Config) -> Trajectory:
    """``traj`` re-timed so that no sample is faster than :func:`brake_speed_cap` allows."""
    if len(traj) < 2:
        return traj
    cap = brake_speed_cap(traj, fields, config)
    if np.all(traj.v_mps <= cap):
        return traj
    return retimed(traj, config, np.minimum(cap, traj.v_mps), v_start_mps=float(traj.v_mps[0]))
