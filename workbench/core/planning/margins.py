"""Side margins of a reference: move it toward the middle of the free space where it passes walls closely.

A planner's path may run along a wall at the inflation radius (0.35 m from the centre,
1-6 cm between the robot's side and the wall) although the passage is wider, and a
replan from a pose that a push left near a wall starts and stays there. A lateral
force pulse slides the robot several centimetres, so such references end in contact.
This is eq. 8's occupancy risk O (and eq. 10's clearance term) taken down to the
reference: every point whose clearance is below ``global_planner.preferred_clearance_m``
moves along its normal toward more clearance, by at most ``supervisor.centre_search_m``
and only through free space connected to it (never across an obstacle into another
passage). The shift grows smoothly from zero at the robot over
``supervisor.centre_ramp_m`` (the robot cannot move sideways at once) and back to zero
at the goal, and is low-pass filtered along the path so the curvature stays small::

    pts = centred_waypoints(traj, fields, config)   # None: nothing to move
    if pts is not None:
        candidate = smooth_path(pts, fields, config, v_start_mps=v0, footprint=checker)

Distances are to the obstacle cells' surfaces (``surface_distance``), not between cell
centres: the clearance field cannot see a shift smaller than a cell, and in a corridor
two cells wide that is the whole margin.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from workbench.config import Config
from workbench.core.maps.fields import StaticFields, grid_nearest_cells
from workbench.core.trajectory import Trajectory

# Spacing of the waypoints handed back for smoothing: fine enough to follow the
# reference's own curves, coarse enough that the B-spline does not trace cell noise.
WAYPOINT_SPACING_M = 0.25
# Lateral offsets tried per point.
_OFFSET_STEP_M = 0.02
# Std-dev of the low-pass filter over the shifts, along the path.
_SMOOTHING_M = 0.5
# Tie-break toward small shifts: clearance gained per metre of shift that is not worth it.
_SHIFT_COST = 0.05
# Shifts smaller than this are not worth a new reference.
_MIN_USEFUL_SHIFT_M = 0.015
# The last metres before the goal keep the goal exactly.
_END_RAMP_M = 0.5


# Row and column offsets of a cell's 3 x 3 neighbourhood.
_NEIGHBOUR_ROWS, _NEIGHBOUR_COLS = (a.ravel() for a in np.mgrid[-1:2, -1:2])


def _nearest_occupied(fields: StaticFields) -> np.ndarray | None:
    """(2, H, W) row and column of each cell's nearest occupied cell (None: no obstacle):
    the one ``static_fields`` computed, else the grid's own, computed once per grid."""
    if fields.nearest_occupied_cell is not None:
        return fields.nearest_occupied_cell
    return grid_nearest_cells(fields.grid)


def surface_distance(fields: StaticFields, xy: np.ndarray) -> np.ndarray:
    """Distance from world points to the nearest obstacle cell's surface or the map edge.

    The clearance field measures between cell centres, so it cannot tell two points of
    the same cell apart, and in a corridor two cells wide that is the whole margin.
    Here the nearest occupied cells of the point's cell and its 8 neighbours (the EDT's
    feature transform) are measured as squares from the point itself.
    """
    g = fields.grid
    res = g.resolution_m
    xy = np.asarray(xy, dtype=float)
    flat = xy.reshape(-1, 2)
    best = g.edge_distance(flat)
    feature = _nearest_occupied(fields)
    if feature is not None and len(flat):
        # All 9 neighbour cells at once, (N, 9); the minimum does not depend on their order.
        cell = g.world_to_cell(flat)
        r = np.clip(cell[:, 1, None] + _NEIGHBOUR_ROWS, 0, g.height - 1)
        c = np.clip(cell[:, 0, None] + _NEIGHBOUR_COLS, 0, g.width - 1)
        at = r * g.width + c
        cx = g.origin_xy[0] + (feature[1].ravel()[at] + 0.5) * res
        cy = g.origin_xy[1] + (feature[0].ravel()[at] + 0.5) * res
        dx = np.maximum(np.abs(flat[:, 0, None] - cx) - 0.5 * res, 0.0)
        dy = np.maximum(np.abs(flat[:, 1, None] - cy) - 0.5 * res, 0.0)
        best = np.minimum(best, np.hypot(dx, dy).min(axis=1))
    return np.maximum(best, 0.0).reshape(xy.shape[:-1])


def _disc_distance(points: np.ndarray, discs: np.ndarray) -> np.ndarray:
    """Distance from points (..., 2) to the nearest of the discs (K, 3: x, y, radius), negative inside."""
    d = np.hypot(points[..., 0, None] - discs[:, 0], points[..., 1, None] - discs[:, 1]) - discs[:, 2]
    return d.min(axis=-1)


def _disc_radius(robot) -> float:
    """Radius of each of the three discs that cover the robot's rectangle (see footprint_gap)."""
    return float(np.hypot(robot.length_m / 6.0, 0.5 * robot.width_m))


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def footprint_gap(fields: StaticFields, xy: np.ndarray, psi: np.ndarray, config: Config,
                  discs: np.ndarray | None = None) -> np.ndarray:
    """Lower bound of the gap between the robot's rectangle at poses (xy, psi) and the obstacles.

    The rectangle is covered by three discs along its heading (at -1/3, 0 and +1/3 of the
    length, each covering its third): the gap is the smallest disc-centre surface distance
    minus the disc radius. Beside a parallel wall it reads about 3 cm low, at a corner
    the front or rear is where it matters, which a centre clearance misses. ``discs``
    (K, 3) rows of x, y, radius are further obstacles (movers where they are predicted).
    """
    centres = _disc_centres(xy, psi, config)
    d = surface_distance(fields, centres)
    if discs is not None and len(discs):
        d = np.minimum(d, np.maximum(_disc_distance(centres, discs), 0.0))
    return d.min(axis=0) - _disc_radius(config.robot)


def footprint_gap_below(fields: StaticFields, xy: np.ndarray, psi: np.ndarray, config: Config,
                        floor: np.ndarray) -> np.ndarray:
    """``footprint_gap(fields, xy, psi, config) < floor`` for (N,) poses, the exact surface
    distances computed only for the poses the clearance field cannot decide.

    A disc centre's ``surface_distance`` lies within [c - sqrt(2) res, c + sqrt(2)/2 res] of
    its cell's clearance c (the nearest occupied cell seen from the cell centre, measured
    as a square from a point up to half a cell diagonal away), the map edge taken exactly;
    the upper bound holds only below the clearance field's cap. A pose whose bounds fall on
    one side of its floor, by more than rounding, is decided by them."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    centres = _disc_centres(xy, psi, config)
    res = fields.grid.resolution_m
    edge = fields.grid.edge_distance(centres)
    clearance = fields.clearance_at(centres)
    uncapped = clearance < fields.clearance_m.max()
    radius = _disc_radius(config.robot)
    lower = np.minimum(edge, clearance - np.sqrt(2.0) * res).min(axis=0) - radius
    upper = np.where(uncapped, np.maximum(np.minimum(edge, clearance + 0.5 * np.sqrt(2.0) * res), 0.0), np.inf).min(axis=0) - radius
    below = upper < floor - 1e-9
    unsure = ~below & (lower <= floor + 1e-9)
    below[unsure] = footprint_gap(fields, xy[unsure], np.asarray(psi)[unsure], config) < floor[unsure]
    return below


def _disc_centres(xy, psi, config: Config) -> np.ndarray:
    """(3, ..., 2) centres of the three discs covering the robot's rectangle at poses (xy, psi)."""
    xy = np.asarray(xy, dtype=float)
    heading = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    third = config.robot.length_m / 3.0
    return xy[None] + np.array([-1.0, 0.0, 1.0]).reshape((3,) + (1,) * max(xy.ndim, heading.ndim)) * third * heading[None]


def _target_gap_m(fields: StaticFields, config: Config) -> float:
    """The preferred clearance (centre to cell centre) as a footprint gap of the disc model."""
    return config.global_planner.preferred_clearance_m - 0.5 * fields.grid.resolution_m - _disc_radius(config.robot)


def centred_waypoints(traj: Trajectory, fields: StaticFields, config: Config,
                      discs: np.ndarray | None = None) -> np.ndarray | None:
    """Waypoints of ``traj`` moved toward the preferred clearance, or None if no point moves usefully.

    The first waypoint is the reference's start (the robot) and the last its end.
    ``discs`` (K, 3): movers' discs (x, y, radius) that count as obstacles too.
    """
    sv = config.supervisor
    target = _target_gap_m(fields, config)
    xy, psi, arc = traj.xy, traj.psi_rad, traj.arc_m
    if arc[-1] < 2 * WAYPOINT_SPACING_M or sv.centre_search_m <= 0:
        return None
    idx = np.unique(np.append(np.searchsorted(arc, np.arange(0.0, arc[-1], WAYPOINT_SPACING_M)), len(xy) - 1))
    p, s, heading = xy[idx], arc[idx], psi[idx]
    normal = np.column_stack([-np.sin(heading), np.cos(heading)])
    half = int(round(sv.centre_search_m / _OFFSET_STEP_M))
    offsets = _OFFSET_STEP_M * np.arange(-half, half + 1)
    cand = p[:, None, :] + offsets[None, :, None] * normal[:, None, :]  # (N, J, 2)
    gap = footprint_gap(fields, cand, np.broadcast_to(heading[:, None], cand.shape[:2]), config, discs)
    # Offsets connected to the point itself, walking out from offset 0 each way through
    # places where the robot's width fits (a reference inside the inflation, as in a
    # passage one free cell wide, may still move; it never crosses an obstacle).
    free = surface_distance(fields, cand) > 0.5 * config.robot.width_m
    if discs is not None and len(discs):
        free &= _disc_distance(cand, discs) > 0.5 * config.robot.width_m
    left = np.logical_and.accumulate(free[:, half::-1], axis=1)[:, ::-1]
    right = np.logical_and.accumulate(free[:, half:], axis=1)
    reachable = np.hstack([left[:, :-1], right])
    score = np.where(reachable, np.minimum(gap, target) - _SHIFT_COST * np.abs(offsets), -np.inf)
    best = np.argmax(score, axis=1)
    now = gap[:, half]
    gain = gap[np.arange(len(p)), best] - now
    want = np.where(reachable[:, half] & (now < target) & (gain > 0.0), offsets[best], 0.0)
    # Low-pass along the path, then fade in from the robot and out to the goal.
    shift = ndimage.gaussian_filter1d(want, _SMOOTHING_M / WAYPOINT_SPACING_M, mode="nearest")
    shift *= _smoothstep(s / max(sv.centre_ramp_m, 1e-6)) * _smoothstep((s[-1] - s) / _END_RAMP_M)
    # The filter may carry a neighbour's shift onto a point where it loses clearance
    # (the end of a corridor): halve the shift there until no point is worse off.
    floor = np.minimum(now, target) - 0.005
    for _ in range(6):
        worse = footprint_gap(fields, p + shift[:, None] * normal, heading, config, discs) < floor
        if not worse.any():
            break
        shift[worse] *= 0.5
    else:
        shift[worse] = 0.0
    if np.max(np.abs(shift)) < _MIN_USEFUL_SHIFT_M:
        return None
    out = p + shift[:, None] * normal
    out[0], out[-1] = xy[0], xy[-1]
    return out


def clearance_deficit(traj: Trajectory, fields: StaticFields, config: Config, skip_m: float = 0.0,
                      discs: np.ndarray | None = None) -> tuple[float, float]:
    """(integral of max(preferred gap - footprint gap, 0) ds in m^2, smallest footprint gap)
    of the reference past ``skip_m`` of arc (disc model of ``footprint_gap``)."""
    arc = traj.arc_m
    keep = arc >= skip_m
    if not keep.any():
        return 0.0, float("inf")
    seg = np.hypot(np.diff(traj.x_m), np.diff(traj.y_m))
    gap = footprint_gap(fields, traj.xy[keep], traj.psi_rad[keep], config, discs)
    ds = np.append(seg, 0.0)[keep]
    deficit = np.maximum(_target_gap_m(fields, config) - gap, 0.0)
    return float(np.sum(deficit * ds)), float(gap.min())

