"""A route the robot's exact rectangle can drive, searched on a lattice of its poses.

    route = lattice_route(fields, start_xy, goal_xy, robot)   # (K, 2) polyline, or None

The planners search for the robot's centre on the inflated grid, a disc model: it lets the
centre through junctions where the 0.82 x 0.58 m rectangle cannot turn, and on some maps
every route it finds has such a junction. This search is the rectangle's own: a pose is a
cell centre and one of 16 headings, those of the grid vectors (1, 0), (2, 1), (1, 1),
(1, 2), ... (so a step along the heading lands on a cell centre again). A pose is free when
its centre is off the inflated grid and the rectangle there meets no occupied cell nor
leaves the map (the separating-axis test against each cell's square, exact at cell
centres). The robot moves by

- a step along its heading to the next lattice point, where both end poses are free (a
  rectangle moved along its own axis by less than its length sweeps only the union of
  its two end poses; a knight's step also needs the centres it passes off the inflated
  grid), costing its length;
- a turn in place to a neighbouring heading, where the rectangle swept over the turn
  meets no occupied cell, costing ``TURN_COST_M_PER_RAD`` per radian.

Forward only, as every reference is. Dijkstra (scipy) over the free poses from every free
heading at the start's cell to any at the goal's gives the route: the start, the cell
centres where the heading changes, the goal. Its corners are turns in place, so the
smoothing stage's arc fillets (``fillets.py``) are valid on it by construction; the
pipeline validates the result as any other. On a 600 x 600-cell map the graph has about
3 million poses and 9 million moves, takes about a second to build and search and some
350 MB while it does; it is not kept, as the search runs only where a plan has failed
otherwise or kept a far longer route for want of a drivable shorter one. The lattice is
coarser than the continuum: where it has no route, one between its poses may still exist.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from workbench.core.footprint import rectangle_box_gap

# The 16 headings: grid vectors (columns, rows) in counter-clockwise order.
STEPS = ((1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
         (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1))
HEADINGS_RAD = np.array([math.atan2(dy, dx) for dx, dy in STEPS])
# A turn in place costs as much as driving this far per radian: turns are not free, and a
# quarter turn weighs about a robot length.
TURN_COST_M_PER_RAD = 0.5
# Headings the rectangle is tested at across one turn between neighbouring headings.
_TURN_SAMPLES = 25


def _cells_met(angles, half_length_m: float, half_width_m: float, res: float, reach: int):
    """(rows, cols) offsets of the cells whose square meets the rectangle centred on a cell
    centre at any of ``angles`` (separating axes: the world's two and the rectangle's two)."""
    d = np.arange(-reach, reach + 1)
    rows, cols = np.meshgrid(d, d, indexing="ij")
    x, y, h = cols * res, rows * res, 0.5 * res
    met = np.zeros(rows.shape, dtype=bool)
    for psi in angles:
        gap = rectangle_box_gap(x, y, h, h, math.cos(psi), math.sin(psi), half_length_m, half_width_m)
        met |= gap < 1e-9  # touching counts as meeting
    return rows[met], cols[met]


def _free_where(occupied_padded: np.ndarray, offsets, reach: int, shape) -> np.ndarray:
    """(H, W) True where no cell at the given offsets from the cell is occupied."""
    h, w = shape
    hit = np.zeros(shape, dtype=bool)
    for dr, dc in zip(*offsets):
        hit |= occupied_padded[reach + dr:reach + dr + h, reach + dc:reach + dc + w]
    return ~hit


class PoseLattice:
    """The free poses of one map for one robot and the moves between them (see the module notes)."""

    def __init__(self, fields, robot):
        grid = fields.grid
        res = grid.resolution_m
        shape = grid.shape
        h, w = shape
        a, b = 0.5 * robot.length_m, 0.5 * robot.width_m
        reach = int(math.ceil(math.hypot(a, b) / res)) + 1
        walled = np.pad(grid.occupied, reach, constant_values=True)  # the map's edge is a wall
        centre_free = ~fields.inflated
        k = len(STEPS)
        pose = np.empty((k, h, w), dtype=bool)
        turn = np.empty((k, h, w), dtype=bool)  # from heading i to i + 1
        for i in range(k):
            pose[i] = centre_free & _free_where(walled, _cells_met([HEADINGS_RAD[i]], a, b, res, reach), reach, shape)
            sweep = HEADINGS_RAD[i] + np.linspace(0.0, self._turn_rad(i), _TURN_SAMPLES)
            turn[i] = centre_free & _free_where(walled, _cells_met(sweep, a, b, res, reach), reach, shape)
        node = np.full((k, h, w), -1, dtype=np.int32)
        flat = np.flatnonzero(pose)
        node.reshape(-1)[flat] = np.arange(len(flat), dtype=np.int32)
        src, dst, cost = [], [], []
        for i, (dc, dr) in enumerate(STEPS):
            rows, cols = np.nonzero(pose[i])
            r2, c2 = rows + dr, cols + dc
            ok = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w)
            rows, cols, r2, c2 = rows[ok], cols[ok], r2[ok], c2[ok]
            ok = pose[i, r2, c2]
            if abs(dr) + abs(dc) == 3:  # a knight's step passes the centres of the two cells beside it
                half_r, half_c = (dr // 2, 0) if abs(dr) == 2 else (0, dc // 2)
                ok &= centre_free[rows + half_r, cols + half_c] & centre_free[r2 - half_r, c2 - half_c]
            src.append(node[i, rows[ok], cols[ok]])
            dst.append(node[i, r2[ok], c2[ok]])
            cost.append(np.full(int(ok.sum()), res * math.hypot(dr, dc)))
            j = (i + 1) % k
            rows, cols = np.nonzero(turn[i] & pose[i] & pose[j])
            both = (node[i, rows, cols], node[j, rows, cols])
            for a_, b_ in (both, both[::-1]):
                src.append(a_)
                dst.append(b_)
                cost.append(np.full(len(rows), TURN_COST_M_PER_RAD * abs(self._turn_rad(i))))
        self.graph = csr_matrix((np.concatenate(cost), (np.concatenate(src), np.concatenate(dst))),
                                shape=(len(flat), len(flat)))
        self.node = node
        self.flat = flat
        self.grid = grid

    @staticmethod
    def _turn_rad(i: int) -> float:
        j = (i + 1) % len(STEPS)
        return float((HEADINGS_RAD[j] - HEADINGS_RAD[i] + math.pi) % (2.0 * math.pi) - math.pi)

    def route(self, start_xy, goal_xy) -> np.ndarray | None:
        """The polyline start, heading changes, goal of the cheapest lattice route; None if none."""
        (sc, sr), (gc, gr) = self.grid.world_to_cell(np.array([start_xy, goal_xy], dtype=float))
        starts = self.node[:, sr, sc]
        starts = starts[starts >= 0]
        goals = self.node[:, gr, gc]
        goals = goals[goals >= 0]
        if len(starts) == 0 or len(goals) == 0:
            return None
        dist, pred, _ = dijkstra(self.graph, indices=starts, min_only=True, return_predecessors=True)
        end = int(goals[np.argmin(dist[goals])])
        if not np.isfinite(dist[end]):
            return None
        chain = [end]
        while pred[chain[-1]] >= 0:
            chain.append(int(pred[chain[-1]]))
        heading, rows, cols = np.unravel_index(self.flat[np.array(chain[::-1])], self.node.shape)
        # keep the cells where the heading changes: the corners, turned in place
        corners = np.flatnonzero(np.diff(heading) != 0)
        ox, oy = self.grid.origin_xy
        res = self.grid.resolution_m
        pts = np.column_stack([ox + (cols[corners] + 0.5) * res, oy + (rows[corners] + 0.5) * res])
        route = np.vstack([np.asarray(start_xy, dtype=float), pts, np.asarray(goal_xy, dtype=float)])
        step = np.hypot(*np.diff(route, axis=0).T)
        return route[np.concatenate([[True], step > 1e-9])]


def lattice_route(fields, start_xy, goal_xy, robot) -> np.ndarray | None:
    """The lattice route of the module notes from ``start_xy`` to ``goal_xy``; None if the lattice has none."""
    return PoseLattice(fields, robot).route(start_xy, goal_xy)
