"""OccupancyGrid: a boolean occupancy raster with world <-> cell transforms.

Convention: ``occupied[iy, ix]``; row 0 is the row of smallest y (the map origin), so
cell (iy, ix) covers world x in [ox + ix*res, ox + (ix+1)*res) and likewise for y.
ROS images store the top row first; :mod:`workbench.core.maps.mapio` flips on read/write.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from workbench.errors import InputError
from workbench.limits import check_raster


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    occupied: np.ndarray  # (H, W) bool
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.size == 0:
            raise InputError(f"occupancy grid must be a non-empty 2-D array, got shape {occ.shape}")
        if not np.isfinite(self.resolution_m) or self.resolution_m <= 0:
            raise InputError(f"map resolution must be positive, got {self.resolution_m}")
        if not all(np.isfinite(self.origin_xy)):
            raise InputError(f"map origin must be finite, got {self.origin_xy}")
        # The last guard: readers and generators check the same limits before they allocate.
        check_raster(occ.shape[1], occ.shape[0], self.resolution_m, "map")
        occ = occ.astype(bool, copy=True)
        occ.setflags(write=False)
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "origin_xy", (float(self.origin_xy[0]), float(self.origin_xy[1])))

    # --- shape ---------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @property
    def height(self) -> int:
        return self.occupied.shape[0]

    @property
    def width(self) -> int:
        return self.occupied.shape[1]

    @property
    def size_m(self) -> tuple[float, float]:
        """(width, height) in metres."""
        return self.width * self.resolution_m, self.height * self.resolution_m

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in world metres."""
        ox, oy = self.origin_xy
        w, h = self.size_m
        return ox, oy, ox + w, oy + h

    # --- transforms ----------------------------------------------------------------
    def world_to_cell(self, xy) -> np.ndarray:
        """Integer (ix, iy) of the cells holding world points ``xy`` (..., 2); may be off-map."""
        xy = np.asarray(xy, dtype=float)
        o = np.asarray(self.origin_xy)
        return np.floor((xy - o) / self.resolution_m).astype(np.int64)

    def cell_to_world(self, ixy) -> np.ndarray:
        """World coordinates of the centres of cells (ix, iy) (..., 2)."""
        ixy = np.asarray(ixy, dtype=float)
        return np.asarray(self.origin_xy) + (ixy + 0.5) * self.resolution_m

    def in_bounds(self, xy) -> np.ndarray:
        # Compared as floats: a point 1e300 m away must not overflow the integer cast.
        ij = np.floor((np.asarray(xy, dtype=float) - np.asarray(self.origin_xy)) / self.resolution_m)
        return (ij[..., 0] >= 0) & (ij[..., 0] < self.width) & (ij[..., 1] >= 0) & (ij[..., 1] < self.height)

    def edge_distance(self, xy) -> np.ndarray:
        """Distance from points (..., 2) to the map's edge, negative off the map."""
        xy = np.asarray(xy, dtype=float)
        xmin, ymin, xmax, ymax = self.bounds_m
        return np.minimum.reduce([xy[..., 0] - xmin, xmax - xy[..., 0], xy[..., 1] - ymin, ymax - xy[..., 1]])

    def lookup(self, raster: np.ndarray, xy, outside=np.nan) -> np.ndarray:
        """Values of a raster of this grid's shape at world points; ``outside`` off the map."""
        ij = self.world_to_cell(xy)
        ix, iy = ij[..., 0], ij[..., 1]
        inside = (ix >= 0) & (ix < self.width) & (iy >= 0) & (iy < self.height)
        out = np.full(ix.shape, outside, dtype=np.result_type(raster.dtype, np.asarray(outside).dtype))
        out[inside] = raster[iy[inside], ix[inside]]
        return out

    def is_occupied(self, xy) -> np.ndarray:
        """True where the world points lie on an occupied cell or off the map."""
        return self.lookup(self.occupied, xy, outside=True).astype(bool)

    def cells_around(self, xy, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the on-map cells whose centres lie within ``radius_m`` of the
        centre of the cell holding the world point ``xy``."""
        n = int(np.ceil(radius_m / self.resolution_m))
        dr, dc = np.mgrid[-n:n + 1, -n:n + 1]
        inside = np.hypot(dr, dc) * self.resolution_m <= radius_m
        col, row = self.world_to_cell(np.asarray(xy, dtype=float))
        rows, cols = row + dr[inside], col + dc[inside]
        on_map = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
        return rows[on_map], cols[on_map]

    # --- derived grids ---------------------------------------------------------------
    def with_cells(self, rows: np.ndarray, cols: np.ndarray, value: bool) -> OccupancyGrid:
        """A copy with the given cells set to ``value`` (painting, erasing)."""
        occ = self.occupied.copy()
        occ[rows, cols] = value
        return OccupancyGrid(occ, self.resolution_m, self.origin_xy)

    def inflated(self, radius_m: float) -> OccupancyGrid:
        """Obstacles grown by ``radius_m`` (a cell is blocked if its centre is within it)."""
        return OccupancyGrid(inflate(self.occupied, radius_m, self.resolution_m), self.resolution_m, self.origin_xy)


def merged_boxes(occupied: np.ndarray) -> np.ndarray:
    """Occupied cells as axis-aligned rectangles (row0, row1, col0, col1), ends exclusive.

    Horizontal runs of each row are merged with identical runs of the rows above, so a
    solid rectangle of cells becomes one box. Fully vectorized.
    """
    occ = np.asarray(occupied, dtype=bool)
    h, w = occ.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = occ
    step = np.diff(padded, axis=1)
    r_start, c_start = np.nonzero(step == 1)
    _, c_end = np.nonzero(step == -1)
    # Both come out in row-major order, so the k-th start pairs with the k-th end.
    if len(r_start) == 0:
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((r_start, c_end, c_start))
    rows, c0, c1 = r_start[order], c_start[order], c_end[order]
    new = np.ones(len(rows), dtype=bool)
    new[1:] = (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1]) | (rows[1:] != rows[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.append(first[1:] - 1, len(rows) - 1)
    return np.column_stack([rows[first], rows[last] + 1, c0[first], c1[first]]).astype(np.int64)


def disk(radius_cells: float) -> np.ndarray:
    r = int(np.floor(radius_cells))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return xx * xx + yy * yy <= radius_cells * radius_cells


def square_maximum(values: np.ndarray, radius_cells: int) -> np.ndarray:
    """The largest value of each cell's (2r+1) x (2r+1) square, cells past the edge never
    winning: ``ndimage.maximum_filter(values, size=2r+1)`` (for a maximum, its default and
    "nearest" edge modes only repeat values already in the square), a boolean mask's
    square dilation. By shifted maxima that double the covered run, log2(2r+1) per axis,
    each one pass over contiguous rows (the columns' pass runs on the transpose): five
    times faster for the 3 m band of a 600 x 600 map, twice for a float ridge."""
    r = int(radius_cells)
    down = _column_maximum(np.asarray(values), r)
    return np.ascontiguousarray(_column_maximum(np.ascontiguousarray(down.T), r).T)


def _column_maximum(values: np.ndarray, r: int) -> np.ndarray:
    """``values`` maximized over rows i - r .. i + r: padded by r rows of the lowest value
    on both sides, then maximized forward over runs of 2r + 1 rows (a run of w, maximized
    with itself shifted by w, covers 2w; the last shift tops it up to the length), which
    leaves padded row i covering rows i - r .. i + r of ``values``."""
    if r <= 0:
        return values.copy()
    lowest = False if values.dtype == bool else np.iinfo(values.dtype).min if values.dtype.kind in "iu" else -np.inf
    run = np.pad(values, [(r, r), (0, 0)], constant_values=lowest)
    length, covered = 2 * r + 1, 1
    while covered < length:
        step = min(covered, length - covered)
        np.maximum(run[:-step], run[step:], out=run[:-step])
        covered += step
    return run[: values.shape[0]]


def inflate(occupied: np.ndarray, radius_m: float, resolution_m: float) -> np.ndarray:
    """Boolean dilation by a disk of ``radius_m`` (distance between cell centres)."""
    if radius_m <= 0:
        return occupied.copy()
    # A distance transform is exact for any radius and costs the same as a large disk dilation.
    dist = ndimage.distance_transform_edt(~occupied) * resolution_m
    return dist <= radius_m + 1e-9
