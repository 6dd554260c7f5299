"""Path metrics of the planning experiment (paper 4.1), defined once.

Every planner's result goes through these functions, so the benchmark compares like
with like::

    length_m = path_length_m(traj.xy)                  # workbench.core.geometry
    clear_m = min_clearance_m(traj.xy, fields)        # to real obstacles, not inflated
    rate = curvature_change_rate(traj)                 # mean |d kappa| per metre
    widest_m = widest_clearance_m(fields, start, goal) # the most any path's clearance can be

Definitions:

- path length: sum of the Euclidean lengths of consecutive points (m).
- minimum clearance: smallest distance from a point of the path (sampled at most half a
  cell apart) to the nearest occupied cell of the *uninflated* map, read from the EDT
  (``StaticFields.clearance_m``: distance between cell centres, capped far from
  obstacles). Points off the map count as clearance 0.
- widest clearance: the largest minimum clearance any path from start to goal can have
  (the maximin over chains of 8-neighbour cells; the samples of a path half a cell apart
  lie in such a chain, so no path's minimum clearance exceeds it). It says what a
  clearance target is measured against: a map whose widest route is 0.4 m allows no
  path 0.5 m clear.
- curvature change rate: the total variation of curvature along the smoothed path
  divided by its length, i.e. the mean of |d kappa / d s| (1/m per m).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from workbench.core.geometry import densify, path_length_m

_EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)


def min_clearance_m(path_xy, fields) -> float:
    """Smallest EDT clearance (to real obstacles) along the path, sampled at half a cell."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return float("nan")
    dense = densify(p, 0.5 * fields.grid.resolution_m)
    return float(np.min(fields.grid.lookup(fields.clearance_m, dense, outside=0.0)))


def widest_clearance_m(fields, start_xy, goal_xy) -> float:
    """The largest c such that start and goal are joined by a chain of 8-neighbour cells
    whose EDT clearance is at least c (0 when either is off the map).

    A binary search over the clearances that occur, one labelling per step: about a dozen
    linear passes, not a search per threshold."""
    grid = fields.grid
    ends = np.asarray([start_xy, goal_xy], dtype=float)
    if not np.all(np.isfinite(ends)) or not np.all(grid.in_bounds(ends)):
        return 0.0
    (sc, sr), (gc, gr) = grid.world_to_cell(ends)
    clearance = fields.clearance_m
    ceiling = min(clearance[sr, sc], clearance[gr, gc])
    levels = np.unique(clearance)
    levels = levels[levels <= ceiling]
    lo, hi = 0, len(levels) - 1  # levels[lo] always joins them (the lowest keeps every cell)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        labels, _ = ndimage.label(clearance >= levels[mid], structure=_EIGHT_CONNECTED)
        if labels[sr, sc] == labels[gr, gc]:
            lo = mid
        else:
            hi = mid - 1
    return float(levels[lo])


def curvature_change_rate(traj) -> float:
    """Mean |d kappa / d s| along a Trajectory (total variation of kappa per metre)."""
    xy = traj.xy
    length = path_length_m(xy)
    if length <= 0:
        return 0.0
    return float(np.abs(np.diff(traj.kappa_1pm)).sum() / length)
