"""What a replan on an unchanged map reuses (fields, cost density, the coarse guide's graph):
the same plans as without the caches, recomputed when a value they read changes, and
gone with their grid."""

import gc
import weakref

import numpy as np

from workbench.config import Config, with_value
from workbench.core.maps.fields import Mover, risk_field, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning.pipeline import solve
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.planners.cost import cost_density, cost_of
from workbench.core.planning.planners.guides import coarse_guide

CFG = Config()
START, GOAL = (1.5, 1.5), (13.5, 13.5)


def _grid(seed: int = 4, density: float = 0.2) -> OccupancyGrid:
    return random_density_map(density, seed, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)


def _copy(grid: OccupancyGrid) -> OccupancyGrid:
    return OccupancyGrid(grid.occupied.copy(), grid.resolution_m, grid.origin_xy)


def _plan(grid, config=CFG, seed=3, start=START, goal=GOAL):
    return solve(PlanProblem(static_fields(grid, config), start, goal), "ipc", config, np.random.default_rng(seed))


def _same(a, b) -> bool:
    return np.array_equal(a.path_xy, b.path_xy) and np.array_equal(a.trajectory.as_array(), b.trajectory.as_array())


def test_fields_are_computed_once_per_grid_and_the_values_they_read():
    grid = _grid()
    fields = static_fields(grid, CFG)
    assert static_fields(grid, CFG) is fields
    # lambda1 weighs O and S but does not shape them: the same fields.
    assert static_fields(grid, with_value(CFG, "risk.lambda1", 3.0)) is fields
    wider = static_fields(grid, with_value(CFG, "map.inflation_radius_m", 0.6))
    assert wider is not fields and wider.inflated.sum() > fields.inflated.sum()
    assert wider.nearest_occupied_cell is fields.nearest_occupied_cell  # one feature transform per grid
    assert not fields.clearance_m.flags.writeable  # shared by every plan: nobody may edit them


def test_a_replan_gives_the_plan_of_a_fresh_map():
    grid = _grid()
    for seed, (start, goal) in ((3, (START, GOAL)), (5, (GOAL, START)), (3, (START, GOAL))):
        cached = _plan(grid, seed=seed, start=start, goal=goal)
        fresh = _plan(_copy(grid), seed=seed, start=start, goal=goal)
        assert cached.success and _same(cached, fresh)


def test_a_changed_value_the_density_reads_is_not_served_stale():
    grid = _grid()
    fields = static_fields(grid, CFG)
    density, _, _ = cost_of(PlanProblem(fields, START, GOAL), CFG)
    assert cost_of(PlanProblem(fields, START, GOAL), CFG)[0] is density
    for path, value in (("global_planner.zeta", 2.0), ("risk.lambda1", 20.0), ("global_planner.margin_penalty", 9.0)):
        cfg = with_value(CFG, path, value)
        changed, _, _ = cost_of(PlanProblem(fields, START, GOAL), cfg)
        expected = cost_density(fields, risk_field(fields, [], cfg.risk), cfg.global_planner)
        assert np.array_equal(changed, expected) and not np.array_equal(changed, density)
        assert _same(_plan(grid, cfg), _plan(_copy(grid), cfg))


def test_movers_risk_is_never_cached():
    fields = static_fields(_grid(), CFG)
    mover = Mover(position_xy=(7.0, 7.0), velocity_xy=(0.5, 0.0))
    with_mover = PlanProblem(fields, START, GOAL, movers=(mover,))
    density, _, _ = cost_of(with_mover, CFG)
    static, _, _ = cost_of(PlanProblem(fields, START, GOAL), CFG)
    assert not np.array_equal(density, static)
    assert cost_of(with_mover, CFG)[0] is not density
    expected = cost_density(fields, risk_field(fields, [mover], CFG.risk), CFG.global_planner)
    assert np.array_equal(density, expected)


def test_the_caches_go_with_their_grid():
    alive = []
    for seed in range(3):
        grid = _grid(seed)
        result = _plan(grid)
        fields = static_fields(grid, CFG)
        density, edge_cost, _ = cost_of(PlanProblem(fields, START, GOAL), CFG)
        alive += [weakref.ref(grid), weakref.ref(fields), weakref.ref(density), weakref.ref(edge_cost)]
        del grid, fields, density, edge_cost, result
    gc.collect()
    assert [ref() for ref in alive] == [None] * len(alive)


def test_the_kept_guide_graph_gives_the_guide_of_a_fresh_one():
    fields = static_fields(_grid(), CFG)
    density, _, graphs = cost_of(PlanProblem(fields, START, GOAL), CFG)
    rng = np.random.default_rng(0)
    free = np.argwhere(~fields.inflated)
    # Random free cell centres and points just off them: some coarse cells' centres are
    # blocked while the point in them is free (the graph is rebuilt), most are not.
    picks = free[rng.choice(len(free), size=(24, 2))]
    for cell_m, pooled in ((CFG.global_planner.guide_cell_m, False), (CFG.global_planner.guide_cell_m, True),
                           (fields.grid.resolution_m, False)):
        for (s_row, s_col), (g_row, g_col) in picks:
            start = fields.grid.origin_xy[0] + (s_col + 0.5) * fields.grid.resolution_m, \
                fields.grid.origin_xy[1] + (s_row + 0.5) * fields.grid.resolution_m
            goal = fields.grid.origin_xy[0] + (g_col + 0.5) * fields.grid.resolution_m, \
                fields.grid.origin_xy[1] + (g_row + 0.5) * fields.grid.resolution_m
            kept = coarse_guide(fields, density, start, goal, cell_m, pooled, graphs=graphs)
            fresh = coarse_guide(fields, density, start, goal, cell_m, pooled)
            assert (kept is None and fresh is None) or np.array_equal(kept, fresh)
    assert len([key for key in graphs if key != "labels"]) == 3


def test_a_replan_through_a_narrow_door_gives_the_plan_of_a_fresh_map():
    # The 0.8 m door is narrower than a coarse cell: the corridor guide, and the labels of
    # the free space it is kept with, are what the replans reuse.
    occ = np.zeros((60, 100), dtype=bool)
    occ[:, 48:52] = True
    occ[32:40, 48:52] = False
    grid = OccupancyGrid(occ, 0.1)
    start, goal = (2.0, 3.0), (8.0, 3.0)
    for seed in (0, 1, 0):
        cached = _plan(grid, seed=seed, start=start, goal=goal)
        fresh = _plan(_copy(grid), seed=seed, start=start, goal=goal)
        assert cached.success and cached.stats["guide"] == "corridor" and _same(cached, fresh)
    _, _, graphs = cost_of(PlanProblem(static_fields(grid, CFG), start, goal), CFG)
    assert "labels" in graphs
