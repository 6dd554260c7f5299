import math

import numpy as np
import pytest

from workbench.core.planning.planners.cell_graph import STEPS, cell_graph, distances, reweighted, shortest_chain


def test_a_diagonal_needs_both_side_cells_unless_the_open_steps_say_otherwise():
    value = np.ones((3, 3))
    value[0, 1] = value[1, 0] = np.inf  # cells (0, 0) and (1, 1) touch only at a corner
    strict = cell_graph(value, 0.1)
    a, b = strict.node_of[0, 0], strict.node_of[1, 1]
    assert strict.graph[a, b] == 0 and strict.graph[b, a] == 0
    assert shortest_chain(strict, (0, 0), (1, 1)) is None
    opened = np.ones((8, 3, 3), dtype=bool)
    cutting = cell_graph(value, 0.1, opened)
    assert cutting.graph[a, b] == pytest.approx(0.1 * math.sqrt(2))
    assert shortest_chain(cutting, (0, 0), (1, 1)).shape == (0, 2)
    opened[STEPS.index((1, 1)), 0, 0] = opened[STEPS.index((-1, -1)), 1, 1] = False
    assert shortest_chain(cell_graph(value, 0.1, opened), (0, 0), (1, 1)) is None


def test_nodes_are_the_finite_cells_in_row_major_order_and_the_csr_is_canonical():
    rng = np.random.default_rng(3)
    value = np.where(rng.random((30, 40)) < 0.3, np.inf, 1.0 + rng.random((30, 40)))
    cg = cell_graph(value, 0.2)
    rows, cols = np.nonzero(np.isfinite(value))
    assert np.array_equal(cg.rows, rows) and np.array_equal(cg.cols, cols)
    assert np.array_equal(cg.node_of[rows, cols], np.arange(len(rows)))
    assert (cg.node_of[~np.isfinite(value)] == -1).all()
    assert cg.graph.has_canonical_format
    sorted_copy = cg.graph.copy()
    sorted_copy.sort_indices()
    assert np.array_equal(sorted_copy.indices, cg.graph.indices)
    # Symmetric, and each edge weighs the mean of its ends' values times its length.
    assert abs(cg.graph - cg.graph.T).max() == 0
    coo = cg.graph.tocoo()
    ra, ca, rb, cb = rows[coo.row], cols[coo.row], rows[coo.col], cols[coo.col]
    assert (np.abs(ra - rb) <= 1).all() and (np.abs(ca - cb) <= 1).all()
    expected = 0.5 * (value[ra, ca] + value[rb, cb]) * 0.2 * np.hypot(ra - rb, ca - cb)
    assert np.allclose(coo.data, expected, rtol=0, atol=1e-15)


def test_distances_on_an_open_grid_are_octile_and_the_chain_steps_between_neighbours():
    cg = cell_graph(np.ones((20, 30)), 0.5)
    dist = distances(cg, (2, 3))
    r, c = 15, 27
    dy, dx = abs(r - 2), abs(c - 3)
    assert dist[cg.node_of[r, c]] == pytest.approx(0.5 * (max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)))
    chain = shortest_chain(cg, (2, 3), (r, c))
    cells = np.vstack([[2, 3], chain, [r, c]])
    assert np.abs(np.diff(cells, axis=0)).max() == 1


def test_blocked_ends_and_separated_cells_have_no_chain():
    value = np.ones((5, 5))
    value[:, 2] = np.inf
    cg = cell_graph(value, 1.0)
    assert shortest_chain(cg, (0, 0), (0, 4)) is None
    assert shortest_chain(cg, (0, 2), (0, 0)) is None


def test_a_reweighted_graph_is_the_graph_built_afresh():
    rng = np.random.default_rng(5)
    base = np.where(rng.random((25, 25)) < 0.25, np.inf, 1.0 + rng.random((25, 25)))
    cg = cell_graph(base, 0.3)
    value = base.copy()
    cells = [(int(r), int(c)) for r, c in zip(cg.rows[[0, 17, 200]], cg.cols[[0, 17, 200]])]
    for r, c in cells:
        value[r, c] = 9.0 + r
    again = reweighted(cg, value, cells, 0.3)
    fresh = cell_graph(value, 0.3)
    assert np.array_equal(again.graph.indptr, fresh.graph.indptr)
    assert np.array_equal(again.graph.indices, fresh.graph.indices)
    assert np.array_equal(again.graph.data, fresh.graph.data)
    assert not np.array_equal(cg.graph.data, fresh.graph.data)  # the original is untouched
