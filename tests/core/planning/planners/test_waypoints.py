import numpy as np
from small_maps import random_problem

from workbench.config import Config
from workbench.core.geometry import densify
from workbench.core.planning.planners.astar import plan_astar
from workbench.core.planning.planners.waypoints import sparse_waypoints
from workbench.core.validity import validity_checker


def test_sparse_waypoints_stay_free_and_keep_the_ends():
    problem = random_problem(1, 0.2)
    free = validity_checker(problem.fields)
    # A dense free trace: a densely sampled valid polyline from the grid planner.
    dense = densify(plan_astar(problem, Config(), None).path_xy, 0.05)
    assert free.polyline_free(dense)
    sparse = sparse_waypoints(free, dense, 0.6)
    assert len(sparse) < len(dense) / 5
    assert np.allclose(sparse[0], dense[0]) and np.allclose(sparse[-1], dense[-1])
    assert free.polyline_free(sparse)
