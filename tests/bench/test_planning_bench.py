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
    assert (out / "planning_success.png").stat().st_size > 0
    assert "### density 15%" in (out / "planning_summary.md").read_text()
    assert "| ipc |" in capsys.readouterr().out


def test_unknown_planner_is_bad_input(tmp_path, capsys):
    assert main(["bench", "planning", "--planners", "ipc,rrt-connect", "--out", str(tmp_path)]) == 2
    assert "rrt-connect" in capsys.readouterr().err
