"""Closed-loop episodes: short headless runs reach the goal, are deterministic, apply edits between ticks."""

import numpy as np
import pytest

from workbench.config import Config
from workbench.sim.commands import AddMover, PaintCells, Reset, SetParam, Undo
from workbench.sim.episode import Episode
from workbench.sim.scenario import load_scenario

SHORT = """
name = "short"
time_limit_s = 30.0
[map]
size_m = [8.0, 5.0]
resolution_m = 0.1
rectangles = [[3.5, 0.2, 4.3, 2.0]]
[start]
xy = [1.0, 2.5]
heading_rad = 0.0
[goal]
xy = [7.0, 2.5]
"""


@pytest.fixture
def short_scenario(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text(SHORT)
    return load_scenario(p)


@pytest.mark.parametrize("name", ["known-static", "unknown-intrusion", "dynamic-crossing"])
def test_ipc_reaches_the_goal_in_each_hall_scenario(name):
    result = Episode(name, "ipc", Config(), seed=0, display=False).run_to_end()
    assert result.success, result.reason
    assert not result.collided
    m = result.metrics
    assert 0 <= m["mean_tracking_error_m"] < 0.1
    assert m["min_clearance_m"] > 0.0
    assert result.events[-1][1] == "goal"
    assert m["runtime_s"] < load_scenario(name).time_limit_s


@pytest.mark.parametrize("method", ["rrtstar-pid", "hybrid-astar-mpc", "dwa-fixed"])
def test_baselines_run_on_the_same_scenario(short_scenario, method):
    result = Episode(short_scenario, method, Config(), seed=1, display=False).run_to_end()
    assert result.success, result.reason
    assert np.isfinite(result.metrics["mean_tracking_error_m"])


def test_same_seed_same_run(short_scenario):
    a = Episode(short_scenario, "ipc", Config(), seed=5, display=False).run_to_end()
    b = Episode(short_scenario, "ipc", Config(), seed=5, display=False).run_to_end()
    assert np.array_equal(a.log["x"], b.log["x"]) and np.array_equal(a.log["cmd_w"], b.log["cmd_w"])
    assert [e[:2] for e in a.events] == [e[:2] for e in b.events]  # details carry wall-clock times


def test_a_run_that_cannot_reach_the_goal_ends_with_a_reason(tmp_path):
    walled = SHORT.replace("rectangles = [[3.5, 0.2, 4.3, 2.0]]", "rectangles = [[3.5, 0.0, 4.3, 5.0]]")
    walled = walled.replace("time_limit_s = 30.0", "time_limit_s = 2.0")
    p = tmp_path / "walled.toml"
    p.write_text(walled)
    result = Episode(load_scenario(p), "ipc", Config(), seed=0, display=False).run_to_end()
    assert not result.success and result.reason
    assert result.metrics["runtime_s"] <= 2.0 + 1e-9


def test_edits_are_applied_between_ticks(short_scenario):
    ep = Episode(short_scenario, "ipc", Config(), seed=0)
    ep.tick()
    f0 = ep.frame()
    rows, cols = (45, 45, 46), (60, 61, 60)
    ep.submit(PaintCells(rows, cols, occupied=True))
    assert ep.frame() is f0  # nothing happens before the next tick
    ep.tick()
    f1 = ep.frame()
    assert f1.grid_version > f0.grid_version and f1.field_version > f0.field_version
    assert ep.grid.occupied[45, 60] and ep.fields.grid.occupied[45, 60]
    assert ep.fields.clearance_m[45, 60] == 0.0

    plans = f1.plan_count
    ep.submit(SetParam("risk.lambda1", 2.0))
    ep.tick()
    assert ep.frame().plan_count > plans
    assert ep.config.risk.lambda1 == 2.0

    ep.submit(AddMover((6.0, 4.0), (-0.3, 0.0), 0.25))
    ep.tick()
    assert len(ep.frame().movers_xy) == 1
    assert ep.frame().mover_predictions_xy.shape[0] == 1

    ep.submit(Undo())  # the mover
    ep.submit(Undo())  # the paint
    ep.tick()
    assert not ep.grid.occupied[45, 60]
    assert len(ep.frame().movers_xy) == 0


def test_frame_is_immutable_and_carries_the_reference(short_scenario):
    ep = Episode(short_scenario, "ipc", Config(), seed=0)
    for _ in range(3):
        ep.tick()
    f = ep.frame()
    assert f.status == "running" and f.reference.shape[1] == 6
    assert f.rollouts_xy.ndim == 3 and f.rollouts_xy.shape[0] == 63
    with pytest.raises(ValueError):
        f.reference[0, 0] = 1.0
    ep.submit(Reset())
    ep.tick()
    assert ep.frame().t_s == pytest.approx(0.05)


def test_running_frame_metrics_end_equal_to_the_episode_metrics():
    ep = Episode(load_scenario("unknown-intrusion"), "ipc", Config(), 0)
    result = ep.run_to_end()
    live = ep.frame().metrics
    for key in ("mean_tracking_error_m", "max_lateral_error_m", "recovery_time_s", "min_clearance_m"):
        assert live[key] == pytest.approx(result.metrics[key], abs=1e-9), key


def test_stop_and_go_on_the_spot_counts_as_one_hold(short_scenario):
    from workbench.core.types import RobotState

    ep = Episode(short_scenario, "ipc", Config(), seed=0, display=False)

    def at(t, x, stopped):
        ep.stopped = stopped
        ep._note_hold(RobotState(t, x, 1.0, 0.0, 0.0, 0.0))

    at(1.0, 2.0, True)
    at(1.5, 2.05, False)  # let go, creeps 5 cm ...
    at(2.0, 2.1, True)  # ... and is held again: the same hold
    assert ep._held_since == 1.0
    at(2.5, 2.45, False)  # let go and got away
    assert ep._held_since is None
    at(3.0, 2.5, True)
    assert ep._held_since == 3.0
