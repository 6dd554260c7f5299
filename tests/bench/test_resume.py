"""Long runs survive interruption: a sweep resumes from its .partial.csv, the PSO from its checkpoint."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from workbench.bench.runner import partial_path, read_partial, run_trials
from workbench.bench.tuning import tune_controller
from workbench.cli import main
from workbench.config import Config
from workbench.errors import InputError

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Enough trials that the interrupt, sent once two are saved, lands before the sweep ends on a busy machine.
SWEEP = ["bench", "planning", "--densities", "25", "--trials", "8", "--planners", "ipc"]


def read_rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_an_interrupted_sweep_resumes_to_the_rows_of_an_uninterrupted_one(tmp_path):
    assert main([*SWEEP, "--out", str(tmp_path / "whole")]) == 0
    whole = read_rows(tmp_path / "whole" / "planning_trials.csv")

    out = tmp_path / "cut"
    partial = partial_path(out / "planning_trials.csv")
    code = "from workbench.cli import main; raise SystemExit(main())"
    run = subprocess.Popen([sys.executable, "-c", code, *SWEEP, "--out", str(out)], cwd=REPO_ROOT,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while len(read_partial(partial)) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    run.send_signal(signal.SIGINT)  # Ctrl-C
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130 and "--resume" in err
    assert not (out / "planning_trials.csv").exists()  # nothing half-written
    kept = read_partial(partial)
    assert 2 <= len(kept) < 8

    assert main([*SWEEP, "--out", str(out), "--resume"]) == 0
    resumed = read_rows(out / "planning_trials.csv")
    untimed = [{k: v for k, v in r.items() if not (k.endswith("time_s") or k.startswith("stage_time_"))} for r in resumed]
    assert untimed == [{k: v for k, v in r.items() if not (k.endswith("time_s") or k.startswith("stage_time_"))} for r in whole]
    kept_times = {f"{rows[0]['planning_time_s']:.6g}" for rows in kept.values()}
    assert kept_times <= {r["planning_time_s"] for r in resumed}  # the saved trials were reused, not rerun
    assert not partial.exists()


def boom(spec):
    if spec["x"] == 2:
        raise ValueError("no such map")
    return {"x": spec["x"], "success": True}


def test_a_trial_that_raises_is_a_failed_row_and_the_partial_file_keeps_every_trial(tmp_path):
    partial = tmp_path / "t.partial.csv"
    rows = run_trials(boom, [{"x": i} for i in range(4)], partial=partial)
    assert rows[2] == {"success": False, "error": "ValueError: no such map"}
    assert [r.get("x") for r in rows] == [0, 1, None, 3]
    assert len(read_partial(partial)) == 4
    with partial.open("a") as f:
        f.write('abc,"{""x"": 1')  # a line cut short by a kill is ignored
    assert run_trials(boom, [{"x": i} for i in range(4)], partial=partial, resume=True) == rows


class Stop(Exception):
    pass


def test_an_interrupted_pso_resumes_to_the_same_result(tmp_path):
    kw = dict(particles=2, iterations=3, seed=4, progress=False)
    whole = tune_controller("fixed", Config(), **kw)

    checkpoint = tmp_path / "tuned_checkpoint.json"
    per_iteration = 2 * 4  # particles x references

    def stop_in_iteration_2(done, total, best):
        if done == 2 * per_iteration + 3:
            raise Stop

    with pytest.raises(Stop):
        tune_controller("fixed", Config(), checkpoint=checkpoint, on_progress=stop_in_iteration_2, **kw)
    assert json.loads(checkpoint.read_text())["swarm"]["iteration"] == 1

    resumed = tune_controller("fixed", Config(), checkpoint=checkpoint, resume=checkpoint, **kw)
    np.testing.assert_array_equal(resumed.best_position, whole.best_position)
    np.testing.assert_array_equal(resumed.history_best, whole.history_best)
    np.testing.assert_array_equal(resumed.history_mean, whole.history_mean)
    assert resumed.default_cost == whole.default_cost and resumed.evaluations == whole.evaluations

    with pytest.raises(InputError, match="different tuning job .*particles"):
        tune_controller("fixed", Config(), checkpoint=None, resume=checkpoint, **{**kw, "particles": 3})


def test_tune_resume_rejects_a_file_that_is_no_checkpoint(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    assert main(["tune", "--controller", "fixed", "--out", str(tmp_path / "t.toml"), "--resume", str(bad)]) == 2
    assert "not a PSO checkpoint" in capsys.readouterr().err
