"""First use from the command line: start/goal options, refused values, a cut-off goal."""

import json
from pathlib import Path

import pytest

import workbench.cli as cli

MAPS = Path(__file__).resolve().parents[2] / "maps"


@pytest.mark.parametrize("argv, message", [
    (["run", "--scenario", str(MAPS / "warehouse.yaml"), "--start", "0.1", "0.1"], "error: --start (0.1, 0.1) is inside an obstacle"),
    (["run", "--scenario", "known-static", "--goal", "20", "5"], "error: --goal (20, 5) is off the map [0, 14] x [0, 10] m"),
    (["serve", "--map", str(MAPS / "office.yaml"), "--goal", "0", "0"], "error: --goal (0, 0) is inside an obstacle"),
    (["serve", "--speed", "50"], "error: --speed must be in 0.25..10, got 50"),
    (["serve", "--speed", "0.1"], "error: --speed must be in 0.25..10, got 0.1"),
])
def test_bad_values_are_refused_before_anything_runs(argv, message, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err == message


def test_run_takes_start_and_goal_from_the_command_line(capsys):
    code = cli.main(["run", "--scenario", "known-static", "--start", "2", "5", "--goal", "6", "5", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] is True
    assert out["runtime_s"] < 15.0  # 4 m, not the scenario's own 11.6 m


def test_a_cut_off_goal_fails_at_once_with_the_reason(capsys):
    code = cli.main(["run", "--scenario", "random-nav", "--density", "0.35", "--seed", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["success"] is False
    assert out["reason"].startswith("no path to the goal") and out["runtime_s"] == 0.0
