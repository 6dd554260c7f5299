"""The Fig. 4 supervisor: triggers, eq. 12, yielding to movers, and recovery in unknown-intrusion."""

import math

import numpy as np

from workbench.config import Config
from workbench.core.maps.fields import Mover, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.navigation.supervisor import detect_trigger, joint_cost
from workbench.core.trajectory import Trajectory
from workbench.core.types import RobotState
from workbench.sim.episode import Episode

CFG = Config()


def _line(x0=1.0, x1=9.0, y=2.5, v=1.0, n=161):
    x = np.linspace(x0, x1, n)
    t = (x - x0) / v
    return Trajectory(t, x, np.full(n, y), np.zeros(n), np.full(n, v), np.zeros(n))


def _fields(occupied=None):
    occ = np.zeros((50, 100), bool) if occupied is None else occupied
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


def _robot(x=1.0, y=2.5, v=1.0):
    return RobotState(0.0, x, y, 0.0, v, 0.0)


def _trigger(fields, movers=(), e_y=0.0, ref=None):
    ref = ref or _line()
    planned = _fields().clearance_at(ref.xy)
    return detect_trigger(ref, ref.arc_m, 0, planned, _robot(), fields, movers, e_y, 0.0, CFG)


def test_no_trigger_on_a_clear_path():
    assert _trigger(_fields()) is None


def test_obstacle_ahead_within_the_lookahead_triggers_and_beyond_does_not():
    near = np.zeros((50, 100), bool)
    near[23:27, 40:44] = True  # x = 4.0 .. 4.4, on the line, 3 m ahead
    trig = _trigger(_fields(near))
    assert trig.kind == "obstacle_ahead" and trig.first_index > 0
    far = np.zeros((50, 100), bool)
    far[23:27, 80:84] = True  # 7 m ahead: beyond the 4 m lookahead
    assert _trigger(_fields(far)) is None


def test_a_narrowing_gap_triggers():
    occ = np.zeros((50, 100), bool)
    occ[29:31, 40:44] = True  # 0.4 m beside the line: passable but narrower than planned
    assert _trigger(_fields(occ)).kind == "gap_narrowing"


def test_a_crossing_mover_triggers_and_one_moving_away_does_not():
    crossing = Mover((3.0, 1.0), (0.0, 0.75), 0.3)  # meets the robot's predicted position at t ~ 2 s
    assert _trigger(_fields(), (crossing,)).kind == "mover_ahead"
    leaving = Mover((3.0, 1.0), (0.0, -0.75), 0.3)
    assert _trigger(_fields(), (leaving,)) is None


def test_a_large_predicted_tracking_error_triggers():
    assert _trigger(_fields(), e_y=0.5).kind == "tracking_error"


def test_joint_cost_prefers_the_smooth_candidate_and_rejects_a_colliding_one():
    fields = _fields()
    straight = _line()
    x = np.linspace(1.0, 9.0, 161)
    y = 2.5 + 0.4 * np.sin(x * 2.0)
    psi = np.arctan2(np.gradient(y), np.gradient(x))
    wavy = Trajectory(straight.t_s, x, y, psi, straight.v_mps, np.gradient(psi) / np.hypot(np.gradient(x), np.gradient(y)))
    j_straight = joint_cost(straight, _robot(), fields, (), CFG)
    assert math.isfinite(j_straight)
    assert j_straight < joint_cost(wavy, _robot(), fields, (), CFG)
    blocker = Mover((2.0, 2.5), (0.0, 0.0), 0.3)
    assert joint_cost(straight, _robot(), fields, (blocker,), CFG) == math.inf








def test_supervisor_triggers_and_recovers_in_unknown_intrusion():
    result = Episode("unknown-intrusion", "ipc", CFG, seed=0, display=False).run_to_end()
    kinds = [e[1] for e in result.events]
    assert "world" in kinds and "trigger" in kinds and "recovery" in kinds
    t_world = next(e[0] for e in result.events if e[1] == "world")
    trigger = next(e for e in result.events if e[1] == "trigger")
    assert trigger[2].startswith(("obstacle_ahead", "gap_narrowing")) and trigger[0] >= t_world
    assert any(e[1] == "replan_end" and "ok" in e[2] for e in result.events if e[0] >= t_world)
    assert result.success and not result.collided
    assert result.metrics["recoveries"] >= 1 and result.metrics["recovery_time_s"] < 5.0


def test_yield_by_timing_reaches_the_crossing_after_the_mover_has_left_it():
    from workbench.core.footprint import robot_radius_m
    from workbench.core.navigation.supervisor import yield_by_timing

    ref = _line(x0=1.0, x1=15.0, v=1.0, n=281)
    crossing = Mover((6.0, 0.5), (0.0, 0.6), 0.3)  # crosses the line y = 2.5 at x = 6 around t = 3.3 s
    slow = yield_by_timing(ref, ref.arc_m, 0, _robot(v=1.0), (crossing,), CFG)
    assert slow is not None
    np.testing.assert_array_equal(slow.xy, ref.xy)
    # Along the slowed reference the robot never comes within the mover_ahead reach of the mover.
    reach = robot_radius_m(CFG) + CFG.supervisor.mover_safety_m + crossing.radius_m
    t = np.arange(0.0, 12.0, 0.05)
    rx = np.interp(slow.t_s[0] + t, slow.t_s, slow.x_m)
    mx, my = 6.0, 0.5 + 0.6 * t
    assert np.all(np.hypot(rx - mx, 2.5 - my) >= reach - 0.05)
    approach = (slow.x_m > 2.0) & (slow.x_m < 4.0)
    assert 0.05 < slow.v_mps[approach].min() < 0.8  # it slows down without stopping


def test_yield_by_timing_gives_up_on_a_mover_coming_along_the_path():
    from workbench.core.navigation.supervisor import yield_by_timing

    ref = _line(x0=1.0, x1=15.0, v=1.0, n=281)
    head_on = Mover((9.0, 2.5), (-0.5, 0.0), 0.3)
    assert yield_by_timing(ref, ref.arc_m, 0, _robot(v=1.0), (head_on,), CFG) is None

