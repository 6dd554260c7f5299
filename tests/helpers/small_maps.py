"""Small maps (15 m x 15 m at 0.1 m) shared by the baseline planner tests."""

from __future__ import annotations

import numpy as np

from workbench.config import Config, with_value
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning.planners.base import PlanProblem

START = (1.5, 1.5)
GOAL = (13.5, 13.0)


def make_config(**values) -> Config:
    """Defaults with ``values`` ({"section.key": value}) set."""
    cfg = Config()
    for key, value in values.items():
        cfg = with_value(cfg, key, value)
    return cfg


def random_problem(seed: int, density: float = 0.2, cfg: Config | None = None) -> PlanProblem:
    cfg = cfg or Config()
    grid = random_density_map(density, seed=seed, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    return PlanProblem(static_fields(grid, cfg), START, GOAL)


def rect_problem(rects, start=START, goal=GOAL, size_m=15.0, cfg: Config | None = None, **kw) -> PlanProblem:
    """A map with axis-aligned obstacles given as (xmin, ymin, xmax, ymax) in metres."""
    cfg = cfg or Config()
    n = int(round(size_m / 0.1))
    occ = np.zeros((n, n), bool)
    for x0, y0, x1, y1 in rects:
        occ[int(round(y0 / 0.1)) : int(round(y1 / 0.1)), int(round(x0 / 0.1)) : int(round(x1 / 0.1))] = True
    grid = OccupancyGrid(occ, 0.1)
    return PlanProblem(static_fields(grid, cfg), start, goal, **kw)


def solvable(problem: PlanProblem) -> bool:
    from workbench.core.planning.planners.astar import grid_path

    return grid_path(problem)[0] is not None
