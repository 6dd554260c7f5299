"""The 8-connected graph of a grid's passable cells, weighted by a per-cell value, and its shortest chains.

    graph = cell_graph(value, cell_m)                   # nodes: the finite cells of value
    cells = shortest_chain(graph, start_cell, goal_cell)  # (K, 2) rows, cols between them, or None

Every grid search of the planners is this graph: A* and Hybrid A*'s heuristic on the
inflated grid (value 1 where free), and the IPC guides on the cost density, coarse or at
full resolution, or masked to a band. An edge between 8-neighbours a and b weighs
0.5 * (value[a] + value[b]) * cell_m * |step|: length where the value is 1, the eq. 10
integral by the trapezoid rule where it is the cost density.

The nodes are the finite cells in row-major order, so a band of a few metres around a
path costs its own cells, not the whole grid's. Each node's neighbours are listed in
increasing id order, so the CSR matrix is built sorted and canonical, without a sort
of an edge list: the same value gives the same matrix, and the same search (the
numbering keeps the cells' row-major order, so scipy's Dijkstra scans the same
neighbours in the same order on any mask).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

# The eight (dy, dx) steps in increasing flat-offset order, and the index of each
# diagonal's two orthogonal side steps.
STEPS = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)
_SIDES = {k: (STEPS.index((dy, 0)), STEPS.index((0, dx))) for k, (dy, dx) in enumerate(STEPS) if dy and dx}
_STEP_LENGTH = np.array([math.hypot(dy, dx) for dy, dx in STEPS])


class CellGraph(NamedTuple):
    """``graph`` over the finite cells of a value grid; node k is cell (rows[k], cols[k]),
    and ``node_of[r, c]`` is the node of a cell (-1: not passable)."""

    graph: csr_matrix
    rows: np.ndarray
    cols: np.ndarray
    node_of: np.ndarray


def cell_graph(value: np.ndarray, cell_m: float, open_steps: np.ndarray | None = None) -> CellGraph:
    """The 8-connected graph of the finite cells of ``value`` (see the module notes).

    A diagonal step needs both side cells passable, unless ``open_steps`` says which
    steps exist: (8, H, W) flags, step k (in ``STEPS`` order) from each cell, which
    replace the side-cell rule (the pooled coarse grid, whose blocks connect where their
    fine cells do). Steps into cells that are not passable never exist.
    """
    h, w = value.shape
    rows, cols = np.divmod(np.flatnonzero(np.isfinite(value)), w)
    n = len(rows)
    stride = w + 2
    ids = np.full((h + 2) * stride, -1, dtype=np.int32)  # a ring of -1: no nodes off the grid
    at = (rows + 1) * stride + cols + 1
    ids[at] = np.arange(n, dtype=np.int32)
    # Node-major (n, 8) arrays: row k lists node k's neighbours in step order, the order
    # of its CSR row, so the masked arrays come out in CSR order without a transpose.
    nbr = ids[at[:, None] + np.array([dy * stride + dx for dy, dx in STEPS])[None, :]]
    has = nbr >= 0
    if open_steps is None:
        for k, (a, b) in _SIDES.items():
            has[:, k] &= has[:, a] & has[:, b]
    else:
        has &= open_steps[:, rows, cols].T
    v = value[rows, cols].astype(np.float64, copy=False)
    # nbr is -1 where there is no neighbour: v[-1] is read there, and masked out below.
    weight = v[nbr]
    np.add(v[:, None], weight, out=weight)
    weight *= 0.5
    weight *= cell_m
    weight *= _STEP_LENGTH
    indptr = np.zeros(n + 1, dtype=np.int32)
    # A node's eight flags are eight bytes of 0 or 1: their bit count is its degree.
    np.cumsum(np.bitwise_count(has.view(np.uint64)[:, 0]), out=indptr[1:])
    graph = csr_matrix((weight[has], nbr[has], indptr), shape=(n, n))
    node_of = ids.reshape(h + 2, stride)[1:-1, 1:-1]
    return CellGraph(graph, rows, cols, node_of)


def reweighted(cg: CellGraph, value: np.ndarray, cells, cell_m: float) -> CellGraph:
    """``cg`` with the edges of ``cells`` ((row, col) pairs, passable in ``cg``) weighted by
    ``value``: the matrix ``cell_graph(value)`` builds where those cells' passability is
    as in ``cg``, for the cost of a copy (each weight by the same expression, a + b == b + a)."""
    graph = cg.graph.copy()
    indptr, indices, data = graph.indptr, graph.indices, graph.data
    for r, c in {(int(r), int(c)) for r, c in cells}:
        x = int(cg.node_of[r, c])
        for k in range(indptr[x], indptr[x + 1]):
            y = int(indices[k])
            ry, cy = int(cg.rows[y]), int(cg.cols[y])
            wt = 0.5 * (value[r, c] + value[ry, cy]) * cell_m * math.hypot(ry - r, cy - c)
            data[k] = wt
            data[indptr[y] + int(np.searchsorted(indices[indptr[y]:indptr[y + 1]], x))] = wt
    return cg._replace(graph=graph)


def distances(cg: CellGraph, cell, return_predecessors: bool = False):
    """Shortest distances from ``cell`` (row, col) to every node (inf where unreachable),
    and with ``return_predecessors`` the predecessor array (negative where none)."""
    return dijkstra(cg.graph, directed=True, indices=int(cg.node_of[cell]), return_predecessors=return_predecessors)


def shortest_chain(cg: CellGraph, start_cell, goal_cell) -> np.ndarray | None:
    """(K, 2) rows and columns of the cells strictly between ``start_cell`` and
    ``goal_cell`` (row, col) on a shortest path, in order; None when either is not
    passable or no path joins them."""
    s, g = int(cg.node_of[start_cell]), int(cg.node_of[goal_cell])
    if s < 0 or g < 0:
        return None
    dist, pred = distances(cg, start_cell, return_predecessors=True)
    if not np.isfinite(dist[g]):
        return None
    chain = [g]
    while chain[-1] != s:
        chain.append(int(pred[chain[-1]]))
    nodes = np.array(chain[::-1][1:-1], dtype=np.int64)
    return np.column_stack([cg.rows[nodes], cg.cols[nodes]])
