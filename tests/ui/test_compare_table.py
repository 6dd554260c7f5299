"""The compare panel's pure parts: the table, its best marks, the CSV, the pace note, the trails."""

import csv
import io
import math

import numpy as np

from workbench.config import Config
from workbench.sim.commands import make_frame
from workbench.sim.compare import combine_frames
from workbench.ui.compare import Trails, best_marks, comparison_csv, comparison_markdown, comparison_rows, pace_text


def _lane(t, status, mean, clear, holds=0, replans=1, pose=(1.0, 1.0, 0.0)):
    events = tuple((0.0, "replan_end", "global ok") for _ in range(replans))
    return make_frame(t_s=t, status=status, pose_xyp=pose, robot=Config().robot, start_xy=(0, 0), goal_xy=(5, 5),
                      metrics={"mean_tracking_error_m": mean, "max_lateral_error_m": 2 * mean, "recovery_time_s": 0.0,
                               "min_clearance_m": clear, "monitor_holds": holds}, events=events)


def test_rows_mark_the_best_of_each_column():
    frame = combine_frames(("ipc", "rrtstar-pid", "dwa-fixed"), (
        _lane(8.0, "goal", 0.02, 0.30), _lane(9.0, "running", 0.01, 0.40, holds=2, replans=3),
        _lane(6.0, "collided", math.nan, 0.0)))
    rows = comparison_rows(frame)
    assert [r["replans"] for r in rows] == [1, 3, 1] and rows[1]["monitor_holds"] == 2
    best = best_marks(rows)
    assert best["status"] == {0} and best["time_s"] == {0}  # the fastest to reach its goal, not the first to stop
    assert best["mean_tracking_error_m"] == {1} and best["min_clearance_m"] == {1}
    assert best["replans"] == {0, 2} and best["recovery_time_s"] == {0, 1, 2}
    text = comparison_markdown(rows)
    assert "**0.010**" in text and "| Status | **goal** | running | collided |" in text
    parsed = list(csv.DictReader(io.StringIO(comparison_csv(rows))))
    assert [r["method"] for r in parsed] == ["ipc", "rrtstar-pid", "dwa-fixed"]
    assert parsed[2]["mean_tracking_error_m"] == ""  # no number: an empty cell
    assert "mean_tracking_error_m" in parsed[1]["best_in"].split() and "status" in parsed[0]["best_in"].split()


def test_no_best_time_while_no_method_has_arrived():
    rows = comparison_rows(combine_frames(("ipc", "dwa-fixed"), (_lane(3.0, "running", 0.1, 0.2),
                                                                  _lane(3.0, "running", 0.2, 0.1))))
    assert best_marks(rows)["time_s"] == set()


def test_the_page_says_when_sim_time_falls_behind():
    assert "cannot keep up" in pace_text(0.6, 1.0, running=True)
    assert "cannot keep up" not in pace_text(0.97, 1.0, running=True)
    assert pace_text(0.0, 1.0, running=False) == ""  # paused or over: nothing to say


def test_trails_keep_a_point_per_step_and_restart_on_a_reset():
    trails = Trails()
    for k in range(20):
        x = 1.0 + 0.01 * k
        trails.add(combine_frames(("a", "b"), (_lane(0.02 * k, "running", 0, 1, pose=(x, 1.0, 0.0)),
                                               _lane(0.02 * k, "running", 0, 1, pose=(1.0, 1.0, 0.0)))))
    assert len(trails.array(0)) == 4 and len(trails.array(1)) == 1
    trails.add(combine_frames(("a", "b"), (_lane(0.0, "running", 0, 1), _lane(0.0, "running", 0, 1))))
    assert np.array_equal(trails.array(0), [[1.0, 1.0]])
