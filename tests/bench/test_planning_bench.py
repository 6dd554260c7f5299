import csv

import pytest

from workbench.bench.args import parse_densities
from workbench.cli import main
from workbench.errors import InputError


def test_parse_densities():
    assert parse_densities("15, 25") == [15.0, 25.0]
    for bad in ("", "abc", "0", "70", "nan"):
        with pytest.raises(InputError, match="--densities"):
            parse_densities(bad)


def test_one_map_writes_csv_table_and_plot(tmp_path, capsys):
    out = tmp_path / "bench"
    code = main(["bench", "planning", "--densities", "15", "--trials", "1", "--planners", "ipc,astar", "--out", str(out)])
    assert code == 0
    rows = list(csv.DictReader((out / "planning_trials.csv").open()))
    assert [r["planner"] for r in rows] == ["ipc", "astar"]
    assert all(r["density_pct"] == "15" for r in rows)
    ipc = rows[0]
    assert float(ipc["fields_time_s"]) > 0 and float(ipc["planner_time_s"]) <= float(ipc["planning_time_s"])
    for stage in ("cost_field", "smoothing", "validation", "braking"):
        assert float(ipc[f"stage_time_{stage}_s"]) >= 0
    assert float(rows[1]["stage_time_planner_s"]) >= 0
    if ipc["success"] == "True":
        assert float(ipc["length_ratio"]) >= 0.999  # never shorter than the any-angle reference
        assert float(ipc["min_clearance_m"]) <= float(ipc["widest_clearance_m"])  # no path beats the widest route
    assert (out / "planning_success.png").stat().st_size > 0
    assert (out / "planning_stages.png").stat().st_size > 0
    summary = (out / "planning_summary.md").read_text()
    assert "### density 15%" in summary and "min clearance / widest, mean" in summary
    assert "| ipc |" in capsys.readouterr().out


def test_unknown_planner_is_bad_input(tmp_path, capsys):
    assert main(["bench", "planning", "--planners", "ipc,rrt-connect", "--out", str(tmp_path)]) == 2
    assert "rrt-connect" in capsys.readouterr().err


def test_map_files_are_planned_with_their_own_start_and_goal(tmp_path):
    from workbench.core.maps.mapgen import random_density_map
    from workbench.core.maps.mapio import read_ros_endpoints, save_map

    grid = random_density_map(0.15, 4, size_m=(15.0, 15.0), start_xy=(1.5, 1.5), goal_xy=(13.5, 13.5))
    path = tmp_path / "small.yaml"
    save_map(grid, path, endpoints={"start": (1.5, 1.5), "goal": (13.5, 13.5)})
    assert read_ros_endpoints(path) == {"start": (1.5, 1.5), "goal": (13.5, 13.5)}
    out = tmp_path / "bench"
    assert main(["bench", "planning", "--maps", str(path), "--planners", "astar", "--out", str(out)]) == 0
    (row,) = list(csv.DictReader((out / "planning_trials.csv").open()))
    assert row["map"] == "small.yaml" and row["success"] == "True"
    assert float(row["density_pct"]) == round(100 * grid.occupied.mean(), 1)
    assert "### small.yaml" in (out / "planning_summary.md").read_text()


def test_a_packed_map_travels_whole():
    from workbench.bench.planning import pack_grid, unpack_grid
    from workbench.core.maps.mapgen import random_density_map

    grid = random_density_map(0.3, 2, size_m=(7.3, 4.1), resolution_m=0.05, start_xy=None, goal_xy=None)
    back = unpack_grid(pack_grid(grid))
    assert back.shape == grid.shape and (back.occupied == grid.occupied).all()
    assert back.resolution_m == grid.resolution_m and back.origin_xy == grid.origin_xy


def test_random_maps_of_another_size_and_resolution(tmp_path):
    out = tmp_path / "bench"
    code = main(["bench", "planning", "--map-size", "8,16", "--resolution", "0.05", "--densities", "15", "--trials", "1",
                 "--planners", "astar", "--out", str(out)])
    assert code == 0
    (row,) = list(csv.DictReader((out / "planning_trials.csv").open()))
    assert row["map"] == "" and row["solvable"] in ("True", "False")


@pytest.mark.parametrize("option", [["--map-size", "1,60"], ["--map-size", "sixty"], ["--resolution", "0"],
                                    ["--maps", "no/such.yaml"]])
def test_bad_map_options_are_bad_input(tmp_path, capsys, option):
    assert main(["bench", "planning", *option, "--trials", "1", "--out", str(tmp_path / "b")]) == 2
    assert "error:" in capsys.readouterr().err


def test_the_ratio_table_sets_ipc_against_both_the_others_whole_pipeline_and_its_planner_alone():
    from workbench.bench.planning import ratio_table

    def row(planner, seed, whole, alone, length):
        return {"planner": planner, "density_pct": 25.0, "map_seed": seed, "success": True,
                "planning_time_s": whole, "planner_time_s": alone, "path_length_m": length}

    rows = [row("ipc", 1, 0.3, 0.2, 90.0), row("ompl-bitstar", 1, 0.6, 0.1, 100.0),
            row("ipc", 2, 0.3, 0.2, 90.0), row("ompl-bitstar", 2, 0.6, 0.1, 100.0)]
    table = ratio_table(rows, ["ipc", "ompl-bitstar"], [25.0])
    assert "median time ratio (ipc whole / other's planner alone)" in table
    assert "| 25.000 | ompl-bitstar | 2 | 0.500 | 3.000 | 0.900 |" in table


def test_the_stage_table_gives_each_stage_its_median_and_counts_a_stage_a_plan_skipped_as_zero():
    from workbench.bench.planning import stage_medians, stage_table

    def row(name, success, whole, **stages):
        return {"planner": name, "density_pct": 25.0, "map_seed": 1, "success": success, "planning_time_s": whole,
                **{f"stage_time_{k}_s": v for k, v in stages.items()}}

    rows = [row("ipc", True, 0.30, guide=0.05, tree=0.10), row("ipc", True, 0.40, guide=0.07, tree=0.20, reroute=0.03),
            row("ipc", True, 0.50, guide=0.09, tree=0.30), row("ipc", False, 9.0, guide=9.0, tree=9.0),
            row("ompl-bitstar", True, 0.2, planner=0.1, smoothing=0.1)]
    medians = stage_medians(rows, "ipc", 25.0)
    assert list(medians) == ["guide", "tree", "reroute"]  # in the order the stages ran
    assert medians["guide"] == 0.07 and medians["tree"] == 0.2
    assert medians["reroute"] == 0.0  # one plan of three rerouted: the median plan did not
    table = stage_table(rows, ["ipc", "ompl-bitstar"], [25.0])
    assert "| density % | planner | plans | guide ms | tree ms | reroute ms | planner ms | smoothing ms | whole pipeline ms |" in table
    assert "| 25.000 | ipc | 3 | 70.000 | 200.000 | 0.000 |  |  | 400.000 |" in table
    assert "| 25.000 | ompl-bitstar | 1 |  |  |  | 100.000 | 100.000 | 200.000 |" in table


def test_an_ompl_planner_without_ompl_is_bad_input_before_the_sweep(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "ompl", None)  # as if the bindings were not installed
    out = tmp_path / "b"
    assert main(["bench", "planning", "--densities", "15", "--trials", "1", "--planners", "ipc,ompl-bitstar",
                 "--out", str(out)]) == 2
    assert "OMPL is not installed" in capsys.readouterr().err
    assert not out.exists()


def test_a_trial_that_raised_is_counted_as_failed_in_the_tables():
    from workbench.bench.planning import failed_plan_rows, summarize

    spec = {"planners": ["ipc", "rrtstar"], "density": 25, "map_seed": 7}
    text = summarize(failed_plan_rows(spec, "RuntimeError: boom"), ["ipc", "rrtstar"], [25])
    assert "density 25% (1 maps, 0 solvable)" in text and "| ipc | 0.000 |" in text
