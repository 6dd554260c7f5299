"""Path metrics of section 4.1."""

import numpy as np
import pytest

from tests.helpers.small_maps import random_problem, rect_problem
from workbench.config import Config
from workbench.core.geometry import path_length_m
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.metrics import curvature_change_rate, min_clearance_m, widest_clearance_m
from workbench.core.planning.pipeline import solve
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


def test_widest_clearance_is_the_bottleneck_of_the_widest_route_not_of_the_shortest():
    # A wall across the map at x in [5, 6) with a 1.0 m gap at y in [7, 8) (the short way)
    # and a 3 m opening at the top, y in [12, 15) (the wide way round).
    problem = rect_problem([(5.0, 0.0, 6.0, 7.0), (5.0, 8.0, 6.0, 12.0)], start=(2.0, 7.5), goal=(9.0, 7.5))
    fields = problem.fields
    widest = widest_clearance_m(fields, problem.start_xy, problem.goal_xy)
    # The opening's middle cell column is 1.5 m from the wall's top and from the map's top
    # edge (a wall): cell centres, so 1.45-1.5 m; the gap's best is 0.5 m.
    assert 1.4 <= widest <= 1.5
    assert widest > fields.clearance_m[75, 55]  # the gap's middle cell
    # Cut the wide way: the bottleneck is the gap's.
    narrow = rect_problem([(5.0, 0.0, 6.0, 7.0), (5.0, 8.0, 6.0, 15.0)], start=(2.0, 7.5), goal=(9.0, 7.5))
    assert widest_clearance_m(narrow.fields, narrow.start_xy, narrow.goal_xy) == pytest.approx(0.5, abs=0.051)
    assert widest_clearance_m(fields, (-1.0, 7.5), problem.goal_xy) == 0.0  # off the map


@pytest.mark.parametrize("seed", [1, 2, 3])  # solvable maps (seed 0's goal is cut off)
def test_no_plan_keeps_more_clearance_than_the_widest_route_allows(seed):
    problem = random_problem(seed, density=0.25)
    widest = widest_clearance_m(problem.fields, problem.start_xy, problem.goal_xy)
    ipc = solve(problem, "ipc", Config(), np.random.default_rng(seed))
    assert ipc.success
    assert ipc.stats["min_clearance_m"] <= widest + 1e-12
    theta = solve(problem, "theta-star", Config(), np.random.default_rng(seed))
    assert not theta.success or theta.stats["min_clearance_m"] <= widest + 1e-12
