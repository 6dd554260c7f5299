"""Exact footprint validation with python-fcl: the robot's oriented rectangle vs the map.

The inflated grid is what planners search on; this is the exactness layer used once
per trajectory. Static obstacles become few boxes (runs of occupied cells merged into
rectangles), held by one broad-phase manager per grid that all its checkers share, built
the first time a pose needs fcl::

    checker = FootprintChecker(grid, config.robot, clearance_m=fields.clearance_m)
    hits = checker.collides(traj.xy, traj.psi_rad)      # (N,) bool
    gap_m = checker.min_distance(traj.xy, traj.psi_rad)  # <= 0 when touching

Poses far from every obstacle (EDT clearance beyond the footprint's circumradius plus
the grid's rounding) cannot collide and skip fcl; only the rest are queried.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import fcl
import numpy as np
from scipy import ndimage

from workbench.config import Config, RobotConfig
from workbench.core.geometry import ranks_in_groups
from workbench.core.maps.grid import OccupancyGrid, merged_boxes
from workbench.core.maps.owned_cache import owned_cache


def disc_cover(length_m: float, width_m: float, discs: int = 3) -> tuple[np.ndarray, float]:
    """Discs covering a length x width rectangle: centre offsets along its axis and one radius.

    The rectangle is cut into ``discs`` equal pieces along its length, each covered by
    the disc through its corners; ``discs`` is odd so one disc sits on the centre::

        offsets_m, radius_m = disc_cover(0.82, 0.58)   # [-0.273, 0, 0.273], 0.32
    """
    discs = discs | 1
    piece = length_m / discs
    offsets = (np.arange(discs) - 0.5 * (discs - 1)) * piece
    return offsets, float(np.hypot(0.5 * piece, 0.5 * width_m))


def rectangle_box_gap(dx, dy, box_half_x, box_half_y, cos_psi, sin_psi, half_length_m: float, half_width_m: float):
    """The separating-axis gap of an oriented rectangle and axis-aligned boxes (arrays
    broadcast together): the largest separation along the world's two axes and the
    rectangle's two; negative where they overlap, by how deep along the shallowest axis.

    The rectangle is centred on the origin at heading psi with the given half sizes;
    each box is centred at (dx, dy) with half sizes (box_half_x, box_half_y).
    """
    ac, as_ = np.abs(cos_psi), np.abs(sin_psi)
    ex = half_length_m * ac + half_width_m * as_  # the rectangle's axis-aligned half extents
    ey = half_length_m * as_ + half_width_m * ac
    return np.maximum.reduce([
        np.abs(dx) - box_half_x - ex,                                                # the world x axis
        np.abs(dy) - box_half_y - ey,                                                # the world y axis
        np.abs(dx * cos_psi + dy * sin_psi) - half_length_m - (box_half_x * ac + box_half_y * as_),  # the length axis
        np.abs(dy * cos_psi - dx * sin_psi) - half_width_m - (box_half_x * as_ + box_half_y * ac),   # the width axis
    ])


# Poses whose rectangle is within this of touching a box, either side, are left to fcl.
SAT_BAND_M = 1e-6
# Side of the squares the broad phase files the obstacle boxes in: about the footprint's
# reach, so a pose looks in a few squares and meets few boxes beyond those it touches.
BUCKET_M = 1.0


def _transform(x: float, y: float, psi: float) -> fcl.Transform:
    c, s = np.cos(psi), np.sin(psi)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return fcl.Transform(rot, np.array([x, y, 0.0]))


class FootprintChecker:
    """Oriented-rectangle collision and distance queries against one grid's obstacles."""

    def __init__(self, grid: OccupancyGrid, robot: RobotConfig | None = None, clearance_m: np.ndarray | None = None):
        robot = robot or RobotConfig()
        self.grid = grid
        self.length_m = float(robot.length_m)
        self.width_m = float(robot.width_m)
        self.circumradius_m = 0.5 * float(np.hypot(self.length_m, self.width_m))
        res = grid.resolution_m
        if clearance_m is None:
            clearance_m = (
                ndimage.distance_transform_edt(~grid.occupied) * res if grid.occupied.any() else np.full(grid.shape, np.inf)
            )
        self._clearance = clearance_m
        # A pose's true distance to the nearest occupied cell is at least the EDT value of
        # its cell minus one cell diagonal (pose off its cell centre, obstacle cell extent).
        self._rounding_m = float(np.sqrt(2.0) * res)
        self._robot = fcl.CollisionObject(fcl.Box(self.length_m, self.width_m, 1.0), fcl.Transform())

    @property
    def boxes(self) -> np.ndarray:
        """The grid's occupied cells as merged boxes (row0, row1, col0, col1)."""
        return _obstacles(self.grid).boxes

    @property
    def manager(self):
        """The broad-phase manager of the grid's obstacles, shared by every checker of the grid
        and built on the first pose that needs fcl (most plans need none)."""
        return _obstacles(self.grid).manager

    def _centre_gap_m(self, xy: np.ndarray) -> np.ndarray:
        """Lower bound of the distance from each pose centre to any obstacle or the map edge."""
        edt = self.grid.lookup(self._clearance, xy, outside=0.0) - self._rounding_m
        return np.minimum(edt, self.grid.edge_distance(xy))

    def _may_touch(self, xy: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """False where the pose certainly clears every obstacle (a conservative pre-filter).

        If every disc of the footprint's cover (:func:`disc_cover`) is farther from all
        obstacles than its radius, so is the rectangle. Most poses near walls (a path
        0.5 m off them) are decided here, the rest go to fcl.
        """
        offsets, radius = disc_cover(self.length_m, self.width_m)
        heading = np.column_stack([np.cos(psi), np.sin(psi)])
        centres = xy[:, None, :] + offsets[None, :, None] * heading[:, None, :]
        gap = self._centre_gap_m(centres.reshape(-1, 2)).reshape(len(xy), len(offsets))
        return (gap <= radius).any(axis=1)

    def collides(self, xy, psi) -> np.ndarray:
        """(N,) True where the footprint at pose (x, y, psi) overlaps an obstacle or leaves the map."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        psi = np.broadcast_to(np.asarray(psi, dtype=float), (len(xy),))
        out = np.zeros(len(xy), dtype=bool)
        near = np.flatnonzero(self._centre_gap_m(xy) <= self.circumradius_m)
        if len(near):
            near = near[self._may_touch(xy[near], psi[near])]
        if len(near):
            verdict = self._box_verdict(xy[near], psi[near])
            out[near[verdict > 0]] = True
            near = near[verdict == 0]
        manager = self.manager if len(near) else None
        for i in near:
            self._robot.setTransform(_transform(xy[i, 0], xy[i, 1], psi[i]))
            data = fcl.CollisionData()
            manager.collide(self._robot, data, fcl.defaultCollisionCallback)
            out[i] = data.result.is_collision
        return out

    def _box_verdict(self, xy: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """(N,) int8 per pose: -1 clear of every box, +1 overlapping one, 0 undecided (fcl decides).

        The separating-axis test of the oriented rectangle against each box whose
        axis-aligned bounds meet the rectangle's, in one numpy pass over the pairs (the
        exact geometry fcl's box-box test computes). Only a pose whose nearest pair
        lies within ``SAT_BAND_M`` of touching, on either side, is left to fcl, so a
        verdict never depends on a rounding difference between the two.
        """
        obstacles = _obstacles(self.grid)
        centres, sizes = obstacles.centres_sizes
        half = 0.5 * sizes
        a, b = 0.5 * self.length_m, 0.5 * self.width_m
        c, s = np.cos(psi), np.sin(psi)
        ac, as_ = np.abs(c), np.abs(s)
        ex, ey = a * ac + b * as_, a * as_ + b * ac  # the rectangle's axis-aligned half extents
        pose, box = obstacles.pairs_near(xy, ex + SAT_BAND_M, ey + SAT_BAND_M)
        hx, hy = half[box, 0], half[box, 1]
        ddx, ddy = centres[box, 0] - xy[pose, 0], centres[box, 1] - xy[pose, 1]
        meet = (np.abs(ddx) <= ex[pose] + hx + SAT_BAND_M) & (np.abs(ddy) <= ey[pose] + hy + SAT_BAND_M)
        pose, box, hx, hy, ddx, ddy = pose[meet], box[meet], hx[meet], hy[meet], ddx[meet], ddy[meet]
        gap = rectangle_box_gap(ddx, ddy, hx, hy, c[pose], s[pose], a, b)
        nearest = np.full(len(xy), np.inf)
        np.minimum.at(nearest, pose, gap)
        verdict = np.where(nearest < -SAT_BAND_M, 1, np.where(nearest <= SAT_BAND_M, 0, -1)).astype(np.int8)
        return verdict

    def distance_m(self, x: float, y: float, psi: float) -> float:
        """Distance from the footprint at one pose to the nearest obstacle (0 when touching)."""
        self._robot.setTransform(_transform(x, y, psi))
        data = fcl.CollisionData()
        self.manager.collide(self._robot, data, fcl.defaultCollisionCallback)
        if data.result.is_collision:
            return 0.0
        ddata = fcl.DistanceData()
        self.manager.distance(self._robot, ddata, fcl.defaultDistanceCallback)
        return max(float(ddata.result.min_distance), 0.0)

    def min_distance(self, xy, psi) -> float:
        """Smallest footprint-to-obstacle distance over the poses (0 when any pose touches).

        Only poses whose lower bound could beat the best upper bound are queried.
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        psi = np.broadcast_to(np.asarray(psi, dtype=float), (len(xy),))
        if len(xy) == 0:
            return float("nan")
        gap = self._centre_gap_m(xy)
        lower = gap - self.circumradius_m
        upper = gap + 2 * self._rounding_m - 0.5 * self.width_m
        candidates = np.flatnonzero(lower <= upper.min())
        best = np.inf
        for i in candidates[np.argsort(lower[candidates])]:
            if lower[i] >= best:
                break
            best = min(best, self.distance_m(xy[i, 0], xy[i, 1], psi[i]))
        return float(best)




def _box(centre, size) -> fcl.CollisionObject:
    return fcl.CollisionObject(fcl.Box(float(size[0]), float(size[1]), 1.0), _transform(centre[0], centre[1], 0.0))


class _Obstacles:
    """A grid's obstacles for fcl: merged boxes plus the map edge as four walls.

    Independent of the robot, so the checkers of one grid (the exact footprint and the
    grown ones) share it; each part is built on first use.
    """

    def __init__(self, grid: OccupancyGrid):
        self.grid = grid

    @functools.cached_property
    def boxes(self) -> np.ndarray:
        return merged_boxes(self.grid.occupied)

    @functools.cached_property
    def centres_sizes(self) -> tuple[np.ndarray, np.ndarray]:
        """(B, 2) centres and (B, 2) sizes in metres of the boxes, the map-edge walls last."""
        grid = self.grid
        res = grid.resolution_m
        ox, oy = grid.origin_xy
        b = self.boxes.astype(float)
        sizes = [np.column_stack([(b[:, 3] - b[:, 2]) * res, (b[:, 1] - b[:, 0]) * res])]
        centres = [np.column_stack([ox + 0.5 * (b[:, 2] + b[:, 3]) * res, oy + 0.5 * (b[:, 0] + b[:, 1]) * res])]
        # The map edge is a wall: a footprint leaving the map collides.
        xmin, ymin, xmax, ymax = grid.bounds_m
        t = 1.0
        wx, wy = xmax - xmin + 2 * t, ymax - ymin + 2 * t
        centres.append(np.array([[(xmin + xmax) / 2, ymin - t / 2], [(xmin + xmax) / 2, ymax + t / 2],
                                 [xmin - t / 2, (ymin + ymax) / 2], [xmax + t / 2, (ymin + ymax) / 2]]))
        sizes.append(np.array([[wx, t], [wx, t], [t, wy], [t, wy]]))
        return np.vstack(centres), np.vstack(sizes)

    @functools.cached_property
    def _buckets(self) -> tuple[np.ndarray, np.ndarray]:
        """The boxes (walls apart) filed by the ``BUCKET_M`` squares of the map their extent
        overlaps: (box of each entry, in bucket order; first entry of each bucket and one
        past the last). A box spanning several buckets is in each."""
        centres, sizes = self.centres_sizes
        inner = len(centres) - 4
        nx, ny = self._bucket_counts
        box, bucket = self._buckets_spanned(centres[:inner] - 0.5 * sizes[:inner], centres[:inner] + 0.5 * sizes[:inner])
        order = np.argsort(bucket, kind="stable")
        return box[order], np.searchsorted(bucket[order], np.arange(nx * ny + 1))

    @functools.cached_property
    def _bucket_counts(self) -> tuple[int, int]:
        xmin, ymin, xmax, ymax = self.grid.bounds_m
        return max(int(math.ceil((xmax - xmin) / BUCKET_M)), 1), max(int(math.ceil((ymax - ymin) / BUCKET_M)), 1)

    def _buckets_spanned(self, lo_xy: np.ndarray, hi_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(owner, bucket) pairs: every bucket that the box from ``lo_xy[i]`` to ``hi_xy[i]``
        overlaps, for each box i."""
        nx, _ = self._bucket_counts
        first, last = self._bucket_of(lo_xy), self._bucket_of(hi_xy)
        span = last - first + 1
        count = span[:, 0] * span[:, 1]
        owner = np.repeat(np.arange(len(lo_xy)), count)
        k = ranks_in_groups(count)
        return owner, (first[owner, 1] + k // span[owner, 0]) * nx + first[owner, 0] + k % span[owner, 0]

    def _bucket_of(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) bucket column and row of points, clipped to the map's buckets."""
        nx, ny = self._bucket_counts
        xmin, ymin, _, _ = self.grid.bounds_m
        ij = np.floor((xy - np.array([xmin, ymin])) / BUCKET_M).astype(np.int64)
        return np.clip(ij, 0, np.array([nx - 1, ny - 1]))

    def pairs_near(self, xy: np.ndarray, reach_x: np.ndarray, reach_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pose, box) index pairs of every box filed in a bucket that the pose's box of half
        sides ``reach_x``, ``reach_y`` overlaps, plus the four walls for every pose: a superset
        of the boxes a footprint reaching that far can meet (a pair may repeat)."""
        entries, start = self._buckets
        reach = np.column_stack([reach_x, reach_y]) + 1e-9  # never lose a box that only touches
        pose_b, bucket = self._buckets_spanned(xy - reach, xy + reach)
        counts = start[bucket + 1] - start[bucket]
        pose = np.repeat(pose_b, counts)
        box = entries[np.repeat(start[bucket], counts) + ranks_in_groups(counts)]
        walls = len(self.centres_sizes[0]) - 4 + np.arange(4)
        return np.concatenate([pose, np.repeat(np.arange(len(xy)), 4)]), np.concatenate([box, np.tile(walls, len(xy))])

    @functools.cached_property
    def manager(self):
        centres, sizes = self.centres_sizes
        objects = [_box(c, sz) for c, sz in zip(centres.tolist(), sizes.tolist())]
        self._objects = objects  # fcl keeps raw pointers: hold the Python objects alive
        manager = fcl.DynamicAABBTreeCollisionManager()
        manager.registerObjects(objects)
        manager.setup()
        return manager


def _obstacles(grid: OccupancyGrid) -> _Obstacles:
    cache = owned_cache(grid)
    if "fcl_obstacles" not in cache:
        cache["fcl_obstacles"] = _Obstacles(grid)
    return cache["fcl_obstacles"]


def checker_for(grid: OccupancyGrid, robot: RobotConfig, clearance_m: np.ndarray | None = None,
                margin_m: float = 0.0) -> FootprintChecker:
    """The FootprintChecker of ``grid`` for this robot, built once and reused while the grid lives.

    ``margin_m`` > 0 checks a footprint grown by that much on every side: a pose it
    calls collision-free keeps at least that gap to every obstacle.
    """
    per_grid = owned_cache(grid).setdefault("footprint", {})
    key = (robot.length_m, robot.width_m, margin_m)
    if key not in per_grid:
        grown = dataclasses.replace(robot, length_m=robot.length_m + 2 * margin_m, width_m=robot.width_m + 2 * margin_m)
        per_grid[key] = FootprintChecker(grid, grown, clearance_m)
    return per_grid[key]


def robot_radius_m(config: Config) -> float:
    """Circumscribed radius of the footprint: a mover closer than this plus a margin may touch it."""
    return 0.5 * math.hypot(config.robot.length_m, config.robot.width_m)


def spot_cells(fields, where, ends_xy, config: Config) -> tuple[np.ndarray, np.ndarray] | None:
    """The cells of the disc the robot's footprint sweeps around ``where`` (any heading),
    to block a spot the robot cannot drive through for planning only; None when the spot
    is so near one of ``ends_xy`` (start, goal) that blocking it would block that end."""
    robot_r = robot_radius_m(config)
    keep_free = robot_r + fields.inflation_radius_m + fields.grid.resolution_m
    ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
    if np.min(np.hypot(*(ends - np.asarray(where, dtype=float)).T)) < keep_free:
        return None
    return fields.grid.cells_around(where, robot_r)
