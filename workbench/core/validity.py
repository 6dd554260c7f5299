"""Is this state, this motion, this polyline, this footprint pose free? One answer for everyone.

In OMPL's manner the planners, the smoother, the pipeline's validation and the
supervisor ask one object per fields, never the rasters themselves::

    free = validity_checker(fields)                  # built once per fields, then cached
    free.state_free(x, y)                            # one point, no array overhead
    free.points_free(xy)                             # (...) bool for points (..., 2)
    free.segments_free(a_xy, b_xy)                   # (k,) bool, motion a[i] -> b[i]
    free.polyline_free(xy)                           # bool, every segment free

    body = validity_checker(fields, config.robot)    # motions and poses check the rectangle
    body.poses_free(xy, psi)                         # fast, EDT disc cover
    body.poses_free_exact(xy, psi)                   # exact, python-fcl

The rules:

- a point is free when it lies on the map outside the inflated obstacles;
- a motion is free when samples at most half a cell apart along it are all free;
- with a robot, a pose is free when the discs covering its oriented rectangle
  (:func:`workbench.core.footprint.disc_cover`) are clear, i.e. the EDT at each disc
  centre is at least the disc radius plus half a cell diagonal, and a motion is driven
  with its heading along it (the disc centres sweep the segment extended by the outer
  offset); that margin exceeds the inflation radius, so the centre's own check is
  implied. The cover is nearly conservative (the look-up rounding, half a cell
  diagonal, is not covered: a full diagonal made Hybrid A* and RRT* lose most
  passages ipc uses), and the exact check catches the rare pose that touches;
- the exact check is :class:`workbench.core.footprint.FootprintChecker` (python-fcl
  boxes), the primitive the final validation and the smoother's repairs use.
"""

from __future__ import annotations

import functools

import numpy as np

from workbench.config import RobotConfig
from workbench.core.footprint import FootprintChecker, checker_for, disc_cover
from workbench.core.geometry import segment_samples
from workbench.core.maps.fields import StaticFields
from workbench.core.maps.owned_cache import owned_cache
from workbench.core.raster import Raster


class ValidityChecker:
    """Validity of points, motions, polylines and robot poses on one fields object.

    Without ``robot`` the robot is its centre point; with it, motions and poses keep the
    oriented rectangle clear as well (see the module docstring). Build it once per
    fields (:func:`validity_checker` caches it): the padded rasters cost a copy of the map.
    """

    def __init__(self, fields: StaticFields, robot: RobotConfig | None = None):
        self.fields = fields
        self.grid = fields.grid
        self.robot = robot
        self.spacing_m = 0.5 * fields.grid.resolution_m
        self._cover_rasters: dict[float, Raster] = {}
        if robot is None:
            self.cover_offsets_m = np.zeros(1)
        else:
            self.cover_offsets_m, self.disc_radius_m = disc_cover(robot.length_m, robot.width_m)
            self.need_m = self.disc_radius_m + 0.5 * np.sqrt(2.0) * fields.grid.resolution_m

    # --- rasters, padded once ----------------------------------------------------------
    @functools.cached_property
    def _blocked(self) -> Raster:
        return Raster(self.grid, self.fields.inflated, outside=True)

    @functools.cached_property
    def _clearance(self) -> Raster:
        return Raster(self.grid, self.fields.clearance_m, outside=0.0)

    def cover_raster(self, reach_m: float = 0.0) -> Raster:
        """True where a cover disc centred in the cell is clear (without a robot: the cell is
        not inflated), the raster :meth:`centres_clear` reads.

        With ``reach_m``, :meth:`Raster.near` reads it unchecked at points up to that far
        off the map (the rotated check points of a lattice planner's motion primitives)::

            clear = body.cover_raster(reach_m=1.0)
            ok = clear.near(xs, ys)
        """
        raster = self._cover_rasters.get(reach_m)
        if raster is None:
            ok = ~self.fields.inflated if self.robot is None else self.fields.clearance_m >= self.need_m
            raster = self._cover_rasters[reach_m] = Raster(self.grid, ok, outside=False, reach_m=reach_m)
        return raster

    @functools.cached_property
    def exact(self) -> FootprintChecker:
        """The python-fcl checker of the robot's exact rectangle on this grid."""
        if self.robot is None:
            raise ValueError("the exact footprint check needs the robot: validity_checker(fields, robot)")
        return checker_for(self.grid, self.robot, self.fields.clearance_m)

    # --- states -------------------------------------------------------------------------
    def state_free(self, x: float, y: float) -> bool:
        """One point, without array overhead (the per-sample pre-check of tree planners)."""
        grid = self.grid
        fx = (x - grid.origin_xy[0]) / grid.resolution_m
        fy = (y - grid.origin_xy[1]) / grid.resolution_m
        # Written so that NaN fails the test; on the map the integer cast is the floor.
        if not (0.0 <= fx < grid.width and 0.0 <= fy < grid.height):
            return False
        return not self.fields.inflated[int(fy), int(fx)]

    def points_free(self, xy) -> np.ndarray:
        """(...) bool: points (..., 2) on the map and off the inflated obstacles (the centre only)."""
        return ~self._blocked(xy)

    def clearance_m(self, xy) -> np.ndarray:
        """(...) EDT clearance (to real obstacles, between cell centres) at points (..., 2); 0 off the map."""
        return self._clearance(xy)

    # --- poses: the robot's body ------------------------------------------------------------
    def cover_centres(self, xy, psi) -> np.ndarray:
        """(..., D, 2): the cover's disc centres at poses (xy (..., 2), psi (...)); D = 1 (the
        point itself) without a robot. Look them up with :meth:`centres_clear`."""
        xy = np.asarray(xy, dtype=float)
        psi = np.asarray(psi, dtype=float)
        u = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
        return xy[..., None, :] + self.cover_offsets_m[:, None] * u[..., None, :]

    def centres_clear(self, centres) -> np.ndarray:
        """(...) bool: cover disc centres (..., 2) clear (without a robot: points free)."""
        return self.cover_raster()(centres)

    def poses_free(self, xy, psi) -> np.ndarray:
        """(...) bool: the footprint at poses (xy (..., 2), psi (...)) clear by the disc cover
        (without a robot: the centre free)."""
        return self.centres_clear(self.cover_centres(xy, psi)).all(axis=-1)

    def poses_free_exact(self, xy, psi) -> np.ndarray:
        """(N,) bool: the exact rectangle at poses (xy (N, 2), psi (N,)) touches no obstacle
        and stays on the map (python-fcl)."""
        return ~self.exact.collides(xy, psi)

    # --- motions ------------------------------------------------------------------------
    def segments_free(self, a_xy, b_xy) -> np.ndarray:
        """(k,) bool: motion a[i] -> b[i] free at half-cell sampling, all in one look-up.

        ``b_xy`` may be one point for all. With a robot the heading is along the motion,
        so every disc centre lies on the segment's line and the centres sweep the segment
        extended by the outer offset at both ends.
        """
        a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
        b = np.broadcast_to(np.asarray(b_xy, dtype=float).reshape(-1, 2), a.shape)
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        if self.robot is None:
            pts, _, first, _ = segment_samples(a, b, self.spacing_m)
            blocked = self._blocked(pts)
        else:
            d = b - a
            length = np.hypot(d[:, 0], d[:, 1])
            u = d / np.maximum(length, 1e-12)[:, None]
            ext = self.cover_offsets_m.max()
            pts, _, first, _ = segment_samples(a - ext * u, b + ext * u, self.spacing_m)
            blocked = ~self.cover_raster()(pts)
        return np.add.reduceat(blocked.astype(np.int64), first) == 0

    def polyline_free(self, xy) -> bool:
        """True when every segment of the polyline (N, 2) is free (one point: that point)."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(p) == 1:
            return bool(self.points_free(p).all())
        return bool(self.segments_free(p[:-1], p[1:]).all())




def validity_checker(fields: StaticFields, robot: RobotConfig | None = None) -> ValidityChecker:
    """The ValidityChecker of ``fields`` (for ``robot``), built once while the fields live::

        validity_checker(problem.fields).segments_free(a, b)
    """
    per_fields = owned_cache(fields).setdefault("validity", {})
    key = None if robot is None else (robot.length_m, robot.width_m)
    checker = per_fields.get(key)
    if checker is None:
        checker = per_fields[key] = ValidityChecker(fields, robot)
    return checker
