"""Path metrics of the planning experiment (paper 4.1), defined once.

Every planner's result goes through these functions, so the benchmark compares like
with like::

    length_m = path_length_m(traj.xy)                  # workbench.core.geometry
    clear_m = min_clearance_m(traj.xy, fields)        # to real obstacles, not inflated
    rate = curvature_change_rate(traj)                 # mean |d kappa| per metre

Definitions:

- path length: sum of the Euclidean lengths of consecutive points (m).
- minimum clearance: smallest distance from a point of the path (sampled at most half a
  cell apart) to the nearest occupied cell of the *uninflated* map, read from the EDT
  (``StaticFields.clearance_m``: distance between cell centres, capped far from
  obstacles). Points off the map count as clearance 0.
- curvature change rate: the total variation of curvature along the smoothed path
  divided by its length, i.e. the mean of |d kappa / d s| (1/m per m).
"""

from __future__ import annotations

import numpy as np

from workbench.core.geometry import densify, path_length_m


def min_clearance_m(path_xy, fields) -> float:
    """Smallest EDT clearance (to real obstacles) along the path, sampled at half a cell."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return float("nan")
    dense = densify(p, 0.5 * fields.grid.resolution_m)
    return float(np.min(fields.grid.lookup(fields.clearance_m, dense, outside=0.0)))


def curvature_change_rate(traj) -> float:
    """Mean |d kappa / d s| along a Trajectory (total variation of kappa per metre)."""
    xy = traj.xy
    length = path_length_m(xy)
    if length <= 0:
        return 0.0
    return float(np.abs(np.diff(traj.kappa_1pm)).sum() / length)
