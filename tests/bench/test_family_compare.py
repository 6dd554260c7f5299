import subprocess
import sys

import pytest

from workbench.bench.executors import Backend
from workbench.bench.family_compare import compare_on_family, report
from workbench.core.control.registry import controller_names


def test_held_out_rows_and_report_cover_every_controller():
    rows, bounds = compare_on_family(Backend(), [4], 1, with_bound=True)
    assert {r["controller"] for r in rows} == set(controller_names())
    assert all(r["overshoot_m"] >= 0 and r["family_seed"] == 4 for r in rows)
    assert bounds[4] > 0
    fixed = next(r for r in rows if r["controller"] == "fixed")
    # the optimum (perfect knowledge, no noise) leaves less than the fixed law does
    assert bounds[4] / fixed["duration_s"] < fixed["mean_tracking_error_m"]
    text = report(rows, bounds)
    assert "| fixed | " in text and "| 1.000 |" in text and "optimum m" in text


@pytest.mark.parametrize("args", [["--family-seeds", "5-1"], ["--family-seeds", "x"], ["--family-seeds", "1", "--seeds", "0"],
                                  ["--family-seeds", "1", "--tuned", "/no/such/dir"], ["--references", "jump", "--tuned", "/no/such/dir"]])
def test_bad_options_exit_2_with_one_line(args):
    p = subprocess.run([sys.executable, "-m", "workbench.bench.controller_compare", *args], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.startswith("error: ") and p.stderr.count("\n") == 1
