"""The smoothing stage every planner's path goes through, and the check of its result.

    traj, reason, curve, where = smoothed(path_xy, problem, config, clock)   # reason '' when valid
    reason = validate(traj, problem, config)

A trajectory is valid when it starts at the start, ends at the goal, stays off the
inflated grid, and the robot's oriented footprint (python-fcl) touches no real obstacle
along it. The stage tries curves in turn and keeps the first valid one (see ``smoothed``),
so it may improve a path, never lose one the robot can drive.
"""

from __future__ import annotations

import numpy as np

from workbench.core.planning.fillets import drivable, fillet_curve, made_drivable
from workbench.core.planning.smoothing import heading_curvature, smooth_path, trajectory_along
from workbench.core.planning.stages import StageClock
from workbench.core.safety import reference_checker
from workbench.core.trajectory import Trajectory
from workbench.core.validity import validity_checker

# Poses of the trajectory checked with the exact footprint, at most this far apart.
FOOTPRINT_SPACING_M = 0.05


def validate(traj: Trajectory, problem, config) -> str:
    """'' if the trajectory is valid for the problem, else a one-line reason."""
    return invalid_at(traj, problem, config)[0]


def invalid_at(traj: Trajectory, problem, config) -> tuple[str, np.ndarray | None]:
    """Why the trajectory is invalid for the problem ('' if it is valid) and the first
    point where it is (None when valid or when an end is wrong)."""
    fields = problem.fields
    xy = traj.xy
    tol = 1e-6
    if np.hypot(*(xy[0] - problem.start_xy)) > tol:
        return f"trajectory does not start at the start ({xy[0, 0]:.2f}, {xy[0, 1]:.2f})", None
    if np.hypot(*(xy[-1] - problem.goal_xy)) > tol:
        return f"trajectory does not end at the goal ({xy[-1, 0]:.2f}, {xy[-1, 1]:.2f})", None
    validity = validity_checker(fields, config.robot)
    free = validity.points_free(xy)
    if not free.all():
        at = xy[np.flatnonzero(~free)[0]]
        return f"smoothed trajectory enters the inflated obstacles at ({at[0]:.2f}, {at[1]:.2f})", at
    step = max(int(round(FOOTPRINT_SPACING_M / config.smoothing.sample_spacing_m)), 1)
    idx = np.unique(np.append(np.arange(0, len(traj), step), len(traj) - 1))
    clear = validity.poses_free_exact(xy[idx], traj.psi_rad[idx])
    if not clear.all():
        at = xy[idx[np.flatnonzero(~clear)[0]]]
        return f"robot footprint touches an obstacle at ({at[0]:.2f}, {at[1]:.2f})", at
    return "", None


def smoothed(path_xy, problem, config, clock: StageClock) -> tuple[Trajectory, str, str, np.ndarray | None]:
    """The trajectory of a raw path, why it is invalid ('' if valid), which curve it is,
    and where the best attempt failed (None if valid).

    The B-spline first, repaired against the footprint grown by the monitor's margin;
    where those repairs cannot fit (a turn into a passage barely wider than the robot),
    repaired against the exact footprint; where neither validates, the polyline with
    arc-rounded corners (:mod:`workbench.core.planning.fillets`), which is valid by
    construction whenever the robot can drive the raw path itself. A smoothing stage
    may improve a path, never lose it.
    """
    fields = problem.fields
    attempts = (("b-spline", reference_checker(fields, config)),
                ("b-spline (exact footprint)", validity_checker(fields, config.robot).exact))
    for name, footprint in attempts:
        traj = smooth_path(path_xy, fields, config, footprint=footprint)
        clock.lap("smoothing")
        reason, where = invalid_at(traj, problem, config)
        clock.lap("validation")
        if not reason:
            return traj, "", name, None
    arcs, why_not = filleted(path_xy, problem, config)
    clock.lap("smoothing")
    if arcs is None:
        return traj, f"{reason}; {why_not}", "none", where
    return arcs, "", "arc fillets", None


def filleted(path_xy, problem, config) -> tuple[Trajectory | None, str]:
    """The smoothing stage's last curve: the path made drivable, each corner rounded by
    the largest arc its clearance allows (:mod:`fillets`), as a valid trajectory; or None
    and why not."""
    fields = problem.fields
    polyline = made_drivable(path_xy, fields, config)
    curve = fillet_curve(polyline, fields, config)
    if curve is None:
        why = drivable(polyline, fields, config.robot)
        # A drivable polyline can still graze between its checked poses where no corner's
        # arc is allowed to reach.
        return None, (f"no drivable polyline either: {why}" if why
                      else "no arc-rounded curve of the drivable polyline clears the footprint")
    arcs = trajectory_along(curve.s_m, curve.xy, curve.psi_rad, heading_curvature(curve.s_m, curve.psi_rad), config)
    reason = validate(arcs, problem, config)
    return (None, f"its arc-rounded polyline is invalid too: {reason}") if reason else (arcs, "")


