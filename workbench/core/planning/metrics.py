"""Path metrics of the planning experiment (paper 4.1), defined once, and edge helpers.

Every planner's result goes through these functions, so the benchmark compares like
with like::

    length_m = path_length_m(traj.xy)
    clear_m = min_clearance_m(traj.xy, fields)        # to real obstacles, not inflated
    rate = curvature_change_rate(traj)                 # mean |d kappa| per metre
    free = segments_free(fields.inflated, fields.grid, a_xy, b_xy)   # (k,) bool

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

from workbench.core.maps.grid import OccupancyGrid


def path_length_m(path_xy) -> float:
    """Sum of segment lengths of an (N, 2) polyline; 0 for fewer than two points."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def densify(path_xy, spacing_m: float) -> np.ndarray:
    """The polyline resampled so that consecutive points are at most ``spacing_m`` apart.

    Keeps every original vertex (so corners are not cut)::

        dense = densify([[0, 0], [1, 0]], 0.25)   # 5 points
    """
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    seg = np.diff(p, axis=0)
    n = np.maximum(np.ceil(np.hypot(*seg.T) / spacing_m).astype(int), 1)
    idx = np.repeat(np.arange(len(seg)), n)
    frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    pts = p[idx] + frac[:, None] * seg[idx]
    return np.vstack([pts, p[-1:]])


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


# --- vectorized edge sampling against rasters ----------------------------------------


class RasterSampler:
    """Fast look-ups of one raster at world points; off-map points read ``outside``.

    The raster is padded by one cell of ``outside`` so an index clip replaces the bounds
    test (this is the inner loop of every sampling planner)::

        cost = RasterSampler(grid, density, outside=np.inf)
        values = cost(points_xy)            # (..., 2) -> (...)
    """

    def __init__(self, grid: OccupancyGrid, raster: np.ndarray, outside):
        self.res = float(grid.resolution_m)
        self.ox, self.oy = grid.origin_xy
        self.w, self.h = grid.width, grid.height
        padded = np.full((self.h + 2, self.w + 2), outside, dtype=np.result_type(raster.dtype, np.asarray(outside).dtype))
        padded[1:-1, 1:-1] = raster
        self.flat = padded.ravel()
        self.stride = self.w + 2
        self.origin = np.array([self.ox, self.oy])
        self.inv_res = 1.0 / self.res

    def __call__(self, xy) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        ix = np.floor((xy[..., 0] - self.ox) / self.res)
        iy = np.floor((xy[..., 1] - self.oy) / self.res)
        ix = np.clip(ix, -1, self.w).astype(np.int64) + 1
        iy = np.clip(iy, -1, self.h).astype(np.int64) + 1
        return self.flat[iy * self.stride + ix]


def edge_samples(a_xy, b_xy, spacing_m: float):
    """Points along k segments a->b, each sampled at most ``spacing_m`` apart (ends included).

    Returns (points (M, 2), edge index of each point (M,), start offset of each edge (k,),
    samples per edge (k,)). Segments of different lengths get different sample counts,
    so the result is exact at the requested spacing without padding.
    """
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
    d = b - a
    n = np.ceil(np.hypot(d[:, 0], d[:, 1]) / spacing_m).astype(np.int64) + 1
    n = np.maximum(n, 2)
    offsets = np.cumsum(n) - n
    idx = np.repeat(np.arange(len(a)), n)
    local = np.arange(int(n.sum())) - offsets[idx]
    frac = local / (n[idx] - 1)
    pts = a[idx] + frac[:, None] * d[idx]
    return pts, idx, offsets, n


def segments_free(inflated: np.ndarray, grid: OccupancyGrid, a_xy, b_xy) -> np.ndarray:
    """(k,) True where segment a->b stays off inflated cells and on the map (half-cell sampling)."""
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    pts, _, offsets, _ = edge_samples(a, b_xy, 0.5 * grid.resolution_m)
    blocked = RasterSampler(grid, inflated, outside=True)(pts)
    return np.add.reduceat(blocked.astype(np.int64), offsets) == 0


def polyline_free(inflated: np.ndarray, grid: OccupancyGrid, path_xy) -> bool:
    """True when every segment of the polyline is free (see :func:`segments_free`)."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) == 1:
        return bool(RasterSampler(grid, inflated, outside=True)(p).sum() == 0)
    return bool(np.all(segments_free(inflated, grid, p[:-1], p[1:])))


def points_free(inflated: np.ndarray, grid: OccupancyGrid, xy) -> np.ndarray:
    """(N,) True where points lie on the map and off the inflated obstacles."""
    return ~RasterSampler(grid, inflated, outside=True)(xy).astype(bool)
