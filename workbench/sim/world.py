"""The pymunk world built from an OccupancyGrid: merged static boxes, map border, movers.

Occupied cells become axis-aligned boxes: runs of occupied cells in a row are merged,
then runs with the same columns in consecutive rows are merged into one rectangle. The
merge works per tile of ``tile_cells`` x ``tile_cells`` cells, so painting a few cells
removes and re-adds only the boxes of the tiles they touch::

    world = World(grid, config)
    world.static_box_count            # << number of occupied cells
    world.set_cells(rows, cols, True) # rebuilds only the touched tiles
    world.add_mover(MoverSpec.bounce((1, 1), (6, 1), 0.5))
    world.step()                      # one physics step of config.sim.physics_dt_s
    world.collision                   # first robot contact (see workbench.sim.contacts)

The robot (workbench.sim.robot) is added to ``world.space`` by its own constructor.
"""

from __future__ import annotations

import numpy as np
import pymunk
from scipy import ndimage

from workbench.config import Config
from workbench.core.maps.fields import Mover
from workbench.core.maps.grid import OccupancyGrid, merged_boxes
from workbench.errors import InputError
from workbench.sim.contacts import MAP_BORDER, STATIC_OBSTACLE, Collision, ContactMonitor
from workbench.sim.movers import MoverSpec, MovingObstacle

# Contacts are allowed to overlap by this much before pymunk pushes them apart; pymunk's
# default (0.1) is meant for pixels and would be 10 cm here.
COLLISION_SLOP_M = 0.001
BORDER_RADIUS_M = 0.05
SOLVER_ITERATIONS = 10


def open_field_grid(xy: np.ndarray, margin_m: float = 3.0, resolution_m: float = 0.1) -> OccupancyGrid:
    """An obstacle-free grid holding the points ``xy`` (N, 2) with ``margin_m`` all round."""
    xy = np.asarray(xy, dtype=float)
    lo = xy.min(axis=0) - margin_m
    hi = xy.max(axis=0) + margin_m
    shape = np.ceil((hi - lo) / resolution_m).astype(int)
    return OccupancyGrid(np.zeros((shape[1], shape[0]), dtype=bool), resolution_m, (float(lo[0]), float(lo[1])))


class World:
    """A pymunk space mirroring an occupancy grid, with movers and a contact monitor."""

    def __init__(self, grid: OccupancyGrid, config: Config, t0_s: float = 0.0, tile_cells: int = 32):
        if tile_cells < 1:
            raise InputError(f"tile_cells must be at least 1, got {tile_cells}")
        self.config = config
        self.resolution_m = grid.resolution_m
        self.origin_xy = grid.origin_xy
        self.tile_cells = int(tile_cells)
        self._occupied = grid.occupied.copy()
        self._clearance_m: np.ndarray | None = None  # EDT for the movers' quick test, lazily
        self.dt_s = float(config.sim.physics_dt_s)
        self.t0_s = float(t0_s)
        self.step_count = 0

        self.space = pymunk.Space()
        self.space.iterations = SOLVER_ITERATIONS
        self.space.collision_slop = COLLISION_SLOP_M
        self.space.gravity = (0.0, 0.0)  # top-down: gravity acts through the traction limits

        self.movers: list[MovingObstacle] = []
        self._mover_of_body: dict[pymunk.Body, int] = {}
        self.contacts = ContactMonitor(
            self.space, clock_s=lambda: self.time_s, mover_index=self._mover_index, on_mover_contact=self._mover_contact
        )

        self._tile_shapes: dict[tuple[int, int], list[pymunk.Shape]] = {}
        h, w = self._occupied.shape
        t = self.tile_cells
        for ty in range(-(-h // t)):
            for tx in range(-(-w // t)):
                self._rebuild_tile(ty, tx)
        self._add_border()

    # --- time --------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Sim time after the physics steps taken so far (integer count x dt, no drift)."""
        return self.t0_s + self.step_count * self.dt_s

    def step(self) -> None:
        """Move the movers, then one pymunk step of ``config.sim.physics_dt_s``."""
        for mover in self.movers:
            mover.step(self.dt_s)
        # Counting first makes a contact found during this step carry the step's end time.
        self.step_count += 1
        self.space.step(self.dt_s)

    # --- static obstacles ----------------------------------------------------------------
    @property
    def grid(self) -> OccupancyGrid:
        """The current occupancy (a copy) as an OccupancyGrid."""
        return OccupancyGrid(self._occupied, self.resolution_m, self.origin_xy)

    @property
    def static_box_count(self) -> int:
        return sum(len(s) for s in self._tile_shapes.values())

    def set_cells(self, rows, cols, occupied: bool) -> int:
        """Set cells (rows[i], cols[i]) to ``occupied`` and rebuild only the touched tiles.

        Returns the number of tiles rebuilt. Cells outside the map are an InputError.
        """
        rows = np.atleast_1d(np.asarray(rows, dtype=np.int64))
        cols = np.atleast_1d(np.asarray(cols, dtype=np.int64))
        if rows.shape != cols.shape:
            raise InputError(f"set_cells: rows and cols differ in shape, {rows.shape} vs {cols.shape}")
        h, w = self._occupied.shape
        if rows.size and (rows.min() < 0 or rows.max() >= h or cols.min() < 0 or cols.max() >= w):
            raise InputError(f"set_cells: a cell lies outside the {h} x {w} map")
        self._occupied[rows, cols] = bool(occupied)
        self._clearance_m = None  # recomputed when a mover next asks
        tiles = np.unique(np.column_stack([rows // self.tile_cells, cols // self.tile_cells]), axis=0)
        for ty, tx in tiles:
            self._rebuild_tile(int(ty), int(tx))
        return len(tiles)

    def _rebuild_tile(self, ty: int, tx: int) -> None:
        old = self._tile_shapes.pop((ty, tx), [])
        if old:
            self.space.remove(*old)
        t = self.tile_cells
        r_off, c_off = ty * t, tx * t
        boxes = merged_boxes(self._occupied[r_off : r_off + t, c_off : c_off + t])
        if len(boxes) == 0:
            return
        res = self.resolution_m
        ox, oy = self.origin_xy
        y0 = oy + (boxes[:, 0] + r_off) * res
        y1 = oy + (boxes[:, 1] + r_off) * res
        x0 = ox + (boxes[:, 2] + c_off) * res
        x1 = ox + (boxes[:, 3] + c_off) * res
        body = self.space.static_body
        shapes = []
        for a, b, c, d in zip(x0.tolist(), y0.tolist(), x1.tolist(), y1.tolist()):
            shape = pymunk.Poly(body, [(a, b), (c, b), (c, d), (a, d)])
            shape.collision_type = STATIC_OBSTACLE
            shape.friction = 0.5
            shapes.append(shape)
        self.space.add(*shapes)
        self._tile_shapes[(ty, tx)] = shapes

    def _add_border(self) -> None:
        """Four segments whose inner faces lie on the map bounds."""
        h, w = self._occupied.shape
        ox, oy = self.origin_xy
        x0, y0 = ox - BORDER_RADIUS_M, oy - BORDER_RADIUS_M
        x1, y1 = ox + w * self.resolution_m + BORDER_RADIUS_M, oy + h * self.resolution_m + BORDER_RADIUS_M
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        body = self.space.static_body
        self.border_shapes = []
        for i in range(4):
            seg = pymunk.Segment(body, corners[i], corners[(i + 1) % 4], BORDER_RADIUS_M)
            seg.collision_type = MAP_BORDER
            seg.friction = 0.5
            self.border_shapes.append(seg)
        self.space.add(*self.border_shapes)

    def is_blocked(self, xy: np.ndarray) -> bool:
        """True if any world point lies on an occupied cell or off the map (mover bounce test)."""
        xy = np.asarray(xy, dtype=float)
        ij = np.floor((xy - self.origin_xy) / self.resolution_m).astype(np.int64)
        h, w = self._occupied.shape
        ix, iy = ij[..., 0], ij[..., 1]
        inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        if not inside.all():
            return True
        return bool(self._occupied[iy, ix].any())

    def is_clear(self, x_m: float, y_m: float, radius_m: float) -> bool:
        """True if a disc of ``radius_m`` at (x, y) certainly touches no occupied cell and
        stays on the map; False means "look closer" (``is_blocked``), not "blocked"."""
        ox, oy = self.origin_xy
        h, w = self._occupied.shape
        res = self.resolution_m
        if not (ox + radius_m < x_m < ox + w * res - radius_m and oy + radius_m < y_m < oy + h * res - radius_m):
            return False
        if self._clearance_m is None:
            if self._occupied.any():
                self._clearance_m = ndimage.distance_transform_edt(~self._occupied) * res
            else:
                self._clearance_m = np.full(self._occupied.shape, np.inf)
        # Centre-to-centre distances: a point and a cell each sit up to res/sqrt(2) off
        # their cell centres, hence the margin of one cell diagonal.
        c = self._clearance_m[int((y_m - oy) / res), int((x_m - ox) / res)]
        return bool(c > radius_m + res * 1.4143)

    # --- movers ----------------------------------------------------------------------------
    def add_mover(self, spec) -> int:
        """Add a moving obstacle (a MoverSpec or a scenario mover); returns its index."""
        mover = MovingObstacle(
            self.space, MoverSpec.coerce(spec), self.is_blocked, check_spacing_m=self.resolution_m, is_clear=self.is_clear
        )
        self.movers.append(mover)
        self._mover_of_body[mover.body] = len(self.movers) - 1
        return len(self.movers) - 1

    def _mover_index(self, body: pymunk.Body) -> int:
        return self._mover_of_body.get(body, -1)

    def _mover_contact(self, index: int, robot_shape: pymunk.Shape) -> None:
        if 0 <= index < len(self.movers):
            self.movers[index].robot_contact(robot_shape)

    def mover_states(self) -> list[Mover]:
        """Movers as the planners see them (``workbench.core.maps.fields.Mover``)."""
        return [m.as_field_mover() for m in self.movers]

    # --- contacts ---------------------------------------------------------------------------
    @property
    def collision(self) -> Collision | None:
        return self.contacts.collision
