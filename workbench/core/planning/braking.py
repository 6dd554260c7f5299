"""Reference speeds from which the robot can still brake before a wall straight ahead.

The collision monitor (``workbench.core.navigation.monitor``) judges each command by braking it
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
from workbench.core.footprint import robot_radius_m
from workbench.core.maps.fields import StaticFields
from workbench.core.planning.margins import footprint_gap, footprint_gap_below
from workbench.core.planning.smoothing import retimed
from workbench.core.safety import command_hold_s, wall_margin_m
from workbench.core.trajectory import Trajectory

# Spacing of the probes straight ahead of each sample.
_PROBE_STEP_M = 0.05
# A probe counts as blocked only this much below the floor (the disc model's rounding).
_SLACK_M = 0.005
# The cap never goes below this: a reference that stops itself stalls the tracker (its
# feedforward reads zero speed at the robot's own position), while from a creep the
# monitor turns the robot on the spot or holds it where going on is unsafe.
CREEP_MPS = 0.1


def reaction_time_s(config: Config) -> float:
    """How long the monitor's rollout drives on before braking bites: one control period
    plus the sensing age, then the actuator lag (counted three times, as the monitor does)."""
    return command_hold_s(config) + 3.0 * config.robot.actuator_tau_s


def brake_speed_cap(traj: Trajectory, fields: StaticFields, config: Config) -> np.ndarray:
    """(N,) the highest speed at each sample from which reaction and braking end before
    the free run straight ahead does (inf where nothing is within a full-speed stop),
    at least ``CREEP_MPS``."""
    rb = config.robot
    t_r, a = reaction_time_s(config), rb.a_max_mps2
    reach = rb.v_max_mps * t_r + rb.v_max_mps**2 / (2.0 * a)
    steps = _PROBE_STEP_M * np.arange(1, int(np.ceil(reach / _PROBE_STEP_M)) + 1)
    cap = np.full(len(traj), np.inf)
    # Samples farther from every wall than a full-speed stop plus the footprint's reach
    # cannot be capped; only the rest are probed.
    near = np.flatnonzero(fields.clearance_at(traj.xy) < reach + robot_radius_m(config) + 2 * fields.grid.resolution_m)
    if len(near) == 0:
        return cap
    xy, psi = traj.xy[near], traj.psi_rad[near]
    heading = np.column_stack([np.cos(psi), np.sin(psi)])
    ahead = xy[:, None, :] + steps[None, :, None] * heading[:, None, :]
    floor = np.minimum(wall_margin_m(config), footprint_gap(fields, xy, psi, config)) - _SLACK_M
    # A probe whose centre is farther from walls than the footprint's reach above the
    # floor cannot be blocked; the exact disc gaps are computed for the rest only.
    slack = fields.clearance_at(ahead) - robot_radius_m(config) - 2 * fields.grid.resolution_m
    check = slack < floor[:, None]
    rows, cols = np.nonzero(check)
    blocked = np.zeros(check.shape, bool)
    blocked[rows, cols] = footprint_gap_below(fields, ahead[rows, cols], psi[rows], config, floor[rows])
    hit = blocked.any(axis=1)
    free_m = steps[np.argmax(blocked[hit], axis=1)] - _PROBE_STEP_M
    # v t_r + v^2 / (2 a) <= free  ->  v <= a (sqrt(t_r^2 + 2 free / a) - t_r)
    cap[near[hit]] = np.maximum(a * (np.sqrt(t_r**2 + 2.0 * np.maximum(free_m, 0.0) / a) - t_r), CREEP_MPS)
    return cap


def brake_safe(traj: Trajectory, fields: StaticFields, config: Config) -> Trajectory:
    """``traj`` re-timed so that no sample is faster than :func:`brake_speed_cap` allows."""
    if len(traj) < 2:
        return traj
    cap = brake_speed_cap(traj, fields, config)
    if np.all(traj.v_mps <= cap):
        return traj
    return retimed(traj, config, np.minimum(cap, traj.v_mps), v_start_mps=float(traj.v_mps[0]))
