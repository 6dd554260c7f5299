"""Fast look-ups of one raster of a grid at world points: the inner loop of every planner.

The raster is padded by a ring of ``outside`` so that an index clip replaces the bounds
test; NaN and infinite coordinates land on the ring as well::

    cost = Raster(grid, density, outside=np.inf)
    values = cost(points_xy)                        # (..., 2) world points -> (...)
    cells = cost.cells(a_xy)                        # the same points in cell units
    values = cost.at_cells(cells + t * step_cells)  # on-map cell coordinates, no clip

    near = Raster(grid, ok, outside=False, reach_m=1.0)
    values = near.near(x, y)                        # points at most 1 m off the map, no clip
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.maps.grid import OccupancyGrid


class Raster:
    """One (H, W) raster of ``grid`` read at world points; off-map points read ``outside``.

    ``reach_m`` widens the ring so that :meth:`near` may read points up to that far off
    the map without a clip.
    """

    def __init__(self, grid: OccupancyGrid, values: np.ndarray, outside, reach_m: float = 0.0):
        self.resolution_m = float(grid.resolution_m)
        self.inv_res = 1.0 / self.resolution_m
        self.origin = np.array(grid.origin_xy, dtype=float)
        self._ox, self._oy = grid.origin_xy
        self._w, self._h = grid.width, grid.height
        pad = 1 + math.ceil(reach_m * self.inv_res)
        padded = np.full((self._h + 2 * pad, self._w + 2 * pad), outside,
                         dtype=np.result_type(values.dtype, np.asarray(outside).dtype))
        padded[pad:-pad, pad:-pad] = values
        self._flat = padded.ravel()
        self._stride = self._w + 2 * pad
        self._pad = pad
        # Cell coordinates of the padded raster, offset folded in: the world points to
        # read in ``near`` are all at least a cell inside the ring, so truncation floors.
        self._col0 = pad - self._ox * self.inv_res
        self._row0 = pad - self._oy * self.inv_res

    def __call__(self, xy) -> np.ndarray:
        """Values at world points (..., 2): the cell holding each point, ``outside`` off the map."""
        xy = np.asarray(xy, dtype=float)
        ix = np.floor((xy[..., 0] - self._ox) / self.resolution_m)
        iy = np.floor((xy[..., 1] - self._oy) / self.resolution_m)
        # fmax/fmin (unlike clip) send NaN to the border ring too.
        ix = np.fmin(np.fmax(ix, -1), self._w).astype(np.int64) + self._pad
        iy = np.fmin(np.fmax(iy, -1), self._h).astype(np.int64) + self._pad
        return self._flat[iy * self._stride + ix]

    def cells(self, xy) -> np.ndarray:
        """World points (..., 2) in cell units from the map origin (cell (i, j) spans [i, i+1) x [j, j+1))."""
        return (np.asarray(xy, dtype=float) - self.origin) * self.inv_res

    def at_cells(self, cells) -> np.ndarray:
        """Values at cell coordinates (..., 2) that lie on the map (unchecked: no clip).

        For batches known to be on the map (tree nodes and their short edges), where
        the integer cast is the floor and the clip of ``__call__`` would be wasted.
        """
        ij = np.asarray(cells).astype(np.int64)
        return self.at_cell_indices(ij[..., 0], ij[..., 1])

    def at_cell_indices(self, col: np.ndarray, row: np.ndarray) -> np.ndarray:
        """Values at integer cells (col, row arrays of one shape) on the map (unchecked):
        :meth:`at_cells` with the floor already taken."""
        return self._flat[row * self._stride + col + self._pad * (self._stride + 1)]

    def near(self, x, y) -> np.ndarray:
        """Values at world points (x, y arrays of one shape) at most ``reach_m`` off the map
        (unchecked: no clip), the inner loop of lattice planners."""
        ix = (x * self.inv_res + self._col0).astype(np.int64)
        iy = (y * self.inv_res + self._row0).astype(np.int64)
        return self._flat[iy * self._stride + ix]
