"""Validity checks of points, segments and polylines against the inflated grid, for the baselines.

Every baseline uses the rule the ipc planner and the final validation use
(:mod:`workbench.core.planning.metrics`): a point is valid when it lies on the map outside the
inflated obstacles; a segment is valid when samples at most half a cell apart along it
are all valid. ``FreeSpace`` builds the padded look-up table once per plan so the hot
loops pay only the index arithmetic::

    free = FreeSpace(problem.fields)
    ok = free.segments(a_xy, b_xy)        # (N,) bool for N segments in one look-up
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.maps.fields import StaticFields
from workbench.core.planning.metrics import RasterSampler, edge_samples


class FreeSpace:
    """Point and segment validity against ``fields.inflated`` (off-map counts as blocked)."""

    def __init__(self, fields: StaticFields):
        self.fields = fields
        self.spacing_m = 0.5 * fields.grid.resolution_m
        self._blocked = RasterSampler(fields.grid, fields.inflated, outside=True)

    def point(self, x: float, y: float) -> bool:
        """One point, without array overhead (the per-sample pre-check of tree planners)."""
        grid = self.fields.grid
        ix = math.floor((x - grid.origin_xy[0]) / grid.resolution_m)
        iy = math.floor((y - grid.origin_xy[1]) / grid.resolution_m)
        if ix < 0 or iy < 0 or ix >= grid.width or iy >= grid.height:
            return False
        return not self.fields.inflated[iy, ix]

    def points(self, xy) -> np.ndarray:
        """(...) bool: points (..., 2) on the map and off the inflated obstacles."""
        return ~self._blocked(xy).astype(bool)

    def segments(self, a_xy, b_xy) -> np.ndarray:
        """(N,) bool: segment a[i] -> b[i] free at half-cell sampling; all in one look-up."""
        a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
        b = np.broadcast_to(np.asarray(b_xy, dtype=float).reshape(-1, 2), a.shape)
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        pts, _, offsets, _ = edge_samples(a, b, self.spacing_m)
        blocked = self._blocked(pts).astype(np.int64)
        return np.add.reduceat(blocked, offsets) == 0

    def polyline(self, xy) -> bool:
        """True when every segment of the polyline (N, 2) is free."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(p) == 1:
            return bool(self.points(p).all())
        return bool(self.segments(p[:-1], p[1:]).all())


class FootprintSpace(FreeSpace):
    """FreeSpace that also keeps the robot's rectangle, heading along the motion, off the real obstacles.

    The shared validation checks the oriented footprint (length x width, python-fcl), so a
    baseline that only kept its centre outside the 0.35 m inflation would hug obstacles
    and fail there; the usual remedy (Dolgov et al. check the vehicle's footprint in
    Hybrid A*) is to check the body. The rectangle is covered by ``n`` discs along its
    axis; a disc is clear when the EDT looked up at its centre exceeds its radius plus half
    a cell diagonal (nearly conservative; see ``need_m``)::

        space = FootprintSpace(fields, config.robot)
        ok = space.poses(xy, psi)              # (N,) oriented rectangles clear
        ok = space.segments(a_xy, b_xy)        # driven along a -> b, heading = direction
    """

    def __init__(self, fields: StaticFields, robot, discs: int = 3):
        super().__init__(fields)
        discs = discs | 1  # odd: one disc sits on the centre, which makes the centre check implicit
        piece = robot.length_m / discs
        self.offsets_m = (np.arange(discs) - 0.5 * (discs - 1)) * piece
        self.disc_radius_m = float(np.hypot(0.5 * piece, 0.5 * robot.width_m))
        # The EDT measures between cell centres; half a cell diagonal of margin covers the
        # obstacle cell's extent. The look-up rounding (the disc centre may sit half a
        # diagonal from its cell's centre) is not covered: a full diagonal made Hybrid A*
        # and RRT* lose most passages ipc uses (25 %: 1/7 instead of 6/7 solvable maps),
        # and the exact fcl validation catches the rare pose that touches (about 1 % of
        # random poses the cover calls clear, at depths below a cell).
        self.need_m = self.disc_radius_m + 0.5 * np.sqrt(2.0) * fields.grid.resolution_m
        self._clear = RasterSampler(fields.grid, fields.clearance_m, outside=0.0)

    def poses(self, xy, psi) -> np.ndarray:
        """(...) bool: the oriented footprint at poses (xy (..., 2), psi (...)) is clear."""
        xy = np.asarray(xy, dtype=float)
        psi = np.asarray(psi, dtype=float)
        u = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
        centres = xy[..., None, :] + self.offsets_m[:, None] * u[..., None, :]
        # EDT >= need_m > inflation radius at the centre disc already implies "not inflated".
        return (self._clear(centres) >= self.need_m).all(axis=-1)

    def segments(self, a_xy, b_xy) -> np.ndarray:
        """(N,) bool: centre path free and footprint clear while driving each segment.

        With the heading along the segment every disc centre lies on the segment's line,
        so the disc centres sweep the segment extended by the outer offset at both ends.
        """
        a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
        b = np.broadcast_to(np.asarray(b_xy, dtype=float).reshape(-1, 2), a.shape)
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        u = d / np.maximum(length, 1e-12)[:, None]
        ext = self.offsets_m.max()
        pts, _, offsets, _ = edge_samples(a - ext * u, b + ext * u, self.spacing_m)
        short = self._clear(pts) < self.need_m
        # The swept line contains the segment, and EDT >= need_m > inflation radius there
        # implies the inflated-grid check (off-map reads 0, so it fails as well).
        return np.add.reduceat(short.astype(np.int64), offsets) == 0


def path_length_m(xy) -> float:
    """Sum of segment lengths of an (N, 2) polyline."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def endpoint_problem(free: FreeSpace, start_xy, goal_xy) -> str:
    """A one-line reason when start or goal is unusable, else ''."""
    ends = np.array([start_xy, goal_xy], dtype=float)
    if not np.all(np.isfinite(ends)):
        return "start or goal is not finite"
    ok = free.points(ends)
    if not ok[0]:
        return "start is off the map or inside an inflated obstacle"
    if not ok[1]:
        return "goal is off the map or inside an inflated obstacle"
    return ""


def sparse_waypoints(free: FreeSpace, dense_xy, spacing_m: float) -> np.ndarray:
    """Every ``spacing_m`` of arc length along a free dense polyline, kept collision-free.

    The shared B-spline smoother expects waypoints with real corners between them, not a
    dense trace (hundreds of tiny corners make its corner pieces very short and sharp).
    Where a chord between kept points would cut into the inflated obstacles, the dense
    point halfway between them is kept as well, until every chord is free (adjacent
    dense points are free by assumption, so this ends), so the result is free whenever
    the input is.
    """
    p = np.asarray(dense_xy, dtype=float).reshape(-1, 2)
    if len(p) <= 2:
        return p
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    marks = np.arange(0.0, arc[-1], spacing_m)
    keep = np.unique(np.append(np.searchsorted(arc, marks), len(p) - 1))
    while True:
        ok = free.segments(p[keep[:-1]], p[keep[1:]]) | (np.diff(keep) <= 1)
        if ok.all():
            return p[keep]
        bad = np.flatnonzero(~ok)
        keep = np.union1d(keep, (keep[bad] + keep[bad + 1]) // 2)
