"""Path metrics of section 4.1."""

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.geometry import path_length_m
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.metrics import curvature_change_rate, min_clearance_m
from workbench.core.trajectory import Trajectory


def _grid_with_block():
    occ = np.zeros((50, 50), dtype=bool)
    occ[20:30, 20:30] = True  # a 1 m block at x, y in [2, 3)
    return OccupancyGrid(occ, 0.1)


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
