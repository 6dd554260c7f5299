"""A start and a goal for a map that brings none: the two free cells farthest apart.

    start_xy, goal_xy = farthest_free_pair(fields, body_radius_m=0.55)

Both lie in the largest connected region of the inflated free space (the regions of
:func:`workbench.core.planning.reachability.free_regions`, so the pair is always
reachable) and where the clearance is at least ``body_radius_m``, so the robot can turn
on the spot there whatever its heading. "Farthest" is the geodesic distance: the
length of the shortest 8-connected path through the region (diagonal steps only
where both cells beside them are in the region, as a robot cannot squeeze through a
corner). The diameter is found by repeated sweeps (from any cell to the farthest
one, from there to its farthest, ...), each one breadth-first search over the whole
region at once (scipy.sparse.csgraph), until the distance stops growing: exact on
tree-like free space, and in practice on maps of rooms and corridors, at the cost of a
few searches instead of one per cell.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from workbench.core.maps.fields import StaticFields
from workbench.core.planning.reachability import free_regions
from workbench.errors import InputError

_MAX_SWEEPS = 4


def _region_graph(region: np.ndarray) -> tuple[coo_matrix, np.ndarray]:
    """The region's cells as graph nodes (row-major) with 4- and 8-neighbour edges in cells."""
    index = np.full(region.shape, -1, dtype=np.int64)
    cells = np.flatnonzero(region)
    index.flat[cells] = np.arange(len(cells))
    rows, cols, weights = [], [], []

    def link(a: np.ndarray, b: np.ndarray, ok: np.ndarray, w: float) -> None:
        rows.append(a[ok])
        cols.append(b[ok])
        weights.append(np.full(int(ok.sum()), w))

    right = region[:, :-1] & region[:, 1:]
    link(index[:, :-1], index[:, 1:], right, 1.0)
    up = region[:-1, :] & region[1:, :]
    link(index[:-1, :], index[1:, :], up, 1.0)
    # A diagonal step needs both cells beside it free (no cutting a wall's corner).
    square = region[:-1, :-1] & region[:-1, 1:] & region[1:, :-1] & region[1:, 1:]
    link(index[:-1, :-1], index[1:, 1:], square, np.sqrt(2.0))
    link(index[:-1, 1:], index[1:, :-1], square, np.sqrt(2.0))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    n = len(cells)
    return coo_matrix((w, (r, c)), shape=(n, n)).tocsr(), cells


def farthest_free_pair(fields: StaticFields, body_radius_m: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(start_xy, goal_xy): cell centres in the largest inflated-free region, clearance >=
    ``body_radius_m`` (or the region's best clearance if no cell has that much),
    geodesically farthest apart. InputError if the map has no free cell for the robot."""
    labels, n = free_regions(fields)
    if n == 0:
        raise InputError("the map has no free space for the robot (every cell is within the inflation radius of an obstacle)")
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    region = labels == int(np.argmax(sizes))
    graph, cells = _region_graph(region)
    clearance = fields.clearance_m.ravel()[cells]
    roomy = clearance >= min(body_radius_m, float(clearance.max()))
    a = int(np.flatnonzero(roomy)[np.argmax(clearance[roomy])])  # any roomy cell will do as the first sweep's source
    best = (a, a, -1.0)
    for _ in range(_MAX_SWEEPS):
        dist = dijkstra(graph, directed=False, indices=a)
        dist = np.where(roomy & np.isfinite(dist), dist, -1.0)
        b = int(np.argmax(dist))
        if dist[b] <= best[2]:
            break
        best = (a, b, float(dist[b]))
        a = b
    start_cell, goal_cell = cells[best[0]], cells[best[1]]
    grid = fields.grid
    out = []
    for flat in (start_cell, goal_cell):
        iy, ix = np.unravel_index(flat, grid.shape)
        x, y = grid.cell_to_world((int(ix), int(iy)))
        out.append((round(float(x), 3), round(float(y), 3)))
    return out[0], out[1]
