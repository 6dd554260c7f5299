"""Path metrics and the vectorized edge helpers."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.metrics import (
    RasterSampler,
    curvature_change_rate,
    densify,
    min_clearance_m,
    path_length_m,
    points_free,
    polyline_free,
    segments_free,
)
from workbench.core.trajectory import Trajectory


def _grid_with_block():
    occ = np.zeros((50, 50), dtype=bool)
    occ[20:30, 20:30] = True  # a 1 m block at x, y in [2, 3)
    return OccupancyGrid(occ, 0.1)


def test_path_length_of_known_polyline():
    assert path_length_m([[0, 0], [3, 4], [3, 10]]) == pytest.approx(11.0)
    assert path_length_m([[1, 1]]) == 0.0


@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=2, max_size=8), st.floats(0.05, 2.0))
@settings(max_examples=50, deadline=None)
def test_densify_keeps_vertices_length_and_spacing(points, spacing):
    p = np.array(points)
    d = densify(p, spacing)
    assert path_length_m(d) == pytest.approx(path_length_m(p), abs=1e-9)
    assert np.all(np.hypot(*np.diff(d, axis=0).T) <= spacing + 1e-9)
    for v in p:
        assert np.min(np.hypot(*(d - v).T)) < 1e-9


def test_min_clearance_is_distance_to_real_obstacle_cells():
    grid = _grid_with_block()
    fields = static_fields(grid, Config())
    # A horizontal line at y = 1.05 (cell row 10) runs 1.0 m below the block's first row
    # (row 20) and 1.1 m from the map's bottom edge (which counts as a wall).
    c = min_clearance_m([[1.5, 1.05], [3.5, 1.05]], fields)
    assert c == pytest.approx(1.0, abs=1e-9)
    assert min_clearance_m([[2.5, 2.5], [4.5, 4.5]], fields) == 0.0  # starts inside the block


def test_curvature_change_rate_zero_on_a_circle_and_positive_on_a_change():
    s = np.linspace(0, 2, 41)
    circle = Trajectory(s + 1e-3 * np.arange(41), np.cos(s), np.sin(s), s + np.pi / 2, np.ones(41), np.ones(41))
    assert curvature_change_rate(circle) == pytest.approx(0.0)
    kappa = np.where(s < 1, 0.0, 1.0)
    jump = Trajectory(s + 1e-3 * np.arange(41), np.cos(s), np.sin(s), s, np.ones(41), kappa)
    assert curvature_change_rate(jump) == pytest.approx(1.0 / path_length_m(jump.xy))


def test_segments_free_detects_a_block_and_the_map_edge():
    grid = _grid_with_block()
    free = segments_free(grid.occupied, grid, [[0.5, 2.5], [0.5, 0.5], [1.0, 1.0]], [[4.5, 2.5], [4.5, 0.5], [6.0, 1.0]])
    assert free.tolist() == [False, True, False]
    assert polyline_free(grid.occupied, grid, [[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]])
    assert not polyline_free(grid.occupied, grid, [[0.5, 0.5], [4.5, 4.5]])
    assert points_free(grid.occupied, grid, [[2.5, 2.5], [0.5, 0.5], [-1, 0]]).tolist() == [False, True, False]


def test_raster_sampler_matches_grid_lookup():
    grid = _grid_with_block()
    raster = np.arange(grid.occupied.size, dtype=float).reshape(grid.shape)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 6, size=(200, 2))
    expected = grid.lookup(raster, pts, outside=-1.0)
    assert np.array_equal(RasterSampler(grid, raster, outside=-1.0)(pts), expected)
