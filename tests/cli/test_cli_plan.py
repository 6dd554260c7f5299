"""`workbench plan`: JSON output, exit codes, bad input."""

import json

import numpy as np
import pytest

import workbench.cli as cli
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.maps.mapio import save_map


@pytest.fixture
def small_map(tmp_path):
    grid = random_density_map(0.15, 4, size_m=(15.0, 15.0), start_xy=(1.5, 1.5), goal_xy=(13.5, 13.5))
    path = tmp_path / "m.yaml"
    save_map(grid, path)
    return path


def test_plan_prints_the_json_object(small_map, capsys):
    code = cli.main(["plan", "--map", str(small_map), "--start", "1.5", "1.5", "--goal", "13.5", "13.5", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] is True
    for key in ("planning_time_s", "path_length_m", "min_clearance_m", "curvature_change_rate"):
        assert isinstance(out[key], float)
    wp = np.array(out["waypoints"])
    assert np.allclose(wp[0], [1.5, 1.5]) and np.allclose(wp[-1], [13.5, 13.5])
    assert np.all(np.hypot(*np.diff(wp, axis=0).T) <= 0.25 + 0.06)
    stages = out["stats"]["stage_times_s"]
    assert {"cost_field", "smoothing", "validation", "braking"} <= set(stages)
    assert all(t >= 0 for t in stages.values())
    assert sum(stages.values()) <= out["planning_time_s"] + 1e-6


def test_a_planner_without_stages_of_its_own_is_one_stage(small_map, capsys):
    cli.main(["plan", "--map", str(small_map), "--start", "1.5", "1.5", "--goal", "13.5", "13.5", "--planner", "astar", "--json"])
    stages = json.loads(capsys.readouterr().out)["stats"]["stage_times_s"]
    assert list(stages) == ["planner", "smoothing", "validation", "braking"]


def test_unreachable_goal_is_exit_1_with_one_line(tmp_path, capsys):
    occ = np.zeros((100, 100), dtype=bool)
    occ[:, 50:53] = True
    path = tmp_path / "wall.yaml"
    save_map(OccupancyGrid(occ, 0.1), path)
    code = cli.main(["plan", "--map", str(path), "--start", "2", "5", "--goal", "8", "5"])
    err = capsys.readouterr().err
    assert code == 1 and "not reachable" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("start, goal, words", [
    (["-5", "1"], ["13.5", "13.5"], "start"),
    (["1.5", "1.5"], ["nan", "3"], "goal"),
])
def test_bad_endpoints_are_exit_2(small_map, capsys, start, goal, words):
    code = cli.main(["plan", "--map", str(small_map), "--start", *start, "--goal", *goal])
    assert code == 2 and words in capsys.readouterr().err


def test_missing_map_is_exit_2(tmp_path, capsys):
    code = cli.main(["plan", "--map", str(tmp_path / "none.yaml"), "--start", "1", "1", "--goal", "2", "2"])
    assert code == 2 and "none.yaml" in capsys.readouterr().err
