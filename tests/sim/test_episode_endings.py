"""How a run ends: a goal proven cut off ends it at once; a finished run restarts on a
planning change instead of planning from the goal to itself."""

import numpy as np

from workbench.bench.navigation import navigation_trial
from workbench.config import Config, to_toml
from workbench.sim.commands import PaintCells, SetParam
from workbench.sim.episode import Episode
from workbench.sim.scenario import load_scenario

# random-nav at 35 % with seed 2: start and goal lie in different free regions.
CUT_OFF = dict(density=0.35, seed=2)


def test_an_unreachable_goal_ends_the_run_at_once():
    sc = load_scenario("random-nav", **CUT_OFF)
    ep = Episode(sc, "ipc", Config(), seed=2, display=False)
    result = ep.run_to_end()
    assert not result.success and not result.collided
    assert result.reason.startswith("no path to the goal")
    assert ep.plant.time_s == 0.0  # not a single period simulated
    assert result.events[-1][1] == "no_path"


def test_a_wall_painted_across_the_way_ends_the_run_and_erasing_it_starts_again():
    ep = Episode("known-static", "ipc", Config(), display=False)
    for _ in range(5):
        ep.tick()
    grid = ep.grid
    col = int(np.floor((10.0 - grid.origin_xy[0]) / grid.resolution_m))  # across the hall, ahead of the robot
    rows = np.arange(grid.height)
    cols = np.concatenate([np.full(grid.height, c) for c in range(col, col + 3)])
    ep.submit(PaintCells(tuple(np.tile(rows, 3)), tuple(cols), occupied=True))
    ep.tick()
    assert ep.status == "failed" and ep.reason.startswith("no path to the goal")
    ep.submit(PaintCells(tuple(np.tile(rows, 3)), tuple(cols), occupied=False))
    ep.tick()
    assert ep.status == "running" and ep.plant.time_s < 0.1  # erased: the run starts again


def test_a_planning_change_after_the_goal_restarts_the_run():
    ep = Episode("known-static", "ipc", Config(), display=False)
    assert ep.run_to_end().success
    ep.submit(SetParam("global_planner.eta", 0.5))
    ep.apply_commands()
    frame = ep.frame()
    assert frame.status == "running" and frame.t_s == 0.0
    assert len(frame.raw_path_xy) > 2 and len(frame.tree_edges) > 0  # a whole new plan from the start


def test_bench_navigation_records_a_cut_off_map_as_unsolvable_and_moves_on():
    spec = {"method": "ipc", "density_pct": 35.0, "seed": CUT_OFF["seed"], "config_toml": to_toml(Config())}
    row = navigation_trial(spec)
    assert row["solvable"] is False and row["success"] is False
    assert row["reason"].startswith("no path to the goal") and row["runtime_s"] == 0.0
