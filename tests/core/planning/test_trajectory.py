"""B-spline smoothing, corner repair and the velocity profile."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.metrics import min_clearance_m
from workbench.core.planning.smoothing import smooth_path, velocity_profile
from workbench.core.trajectory import Trajectory
from workbench.core.validity import validity_checker

CFG = Config()


def _fields(occ):
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


def _check_limits(traj: Trajectory, cfg=CFG):
    r, sm = cfg.robot, cfg.smoothing
    ds = np.hypot(np.diff(traj.x_m), np.diff(traj.y_m))
    assert np.all(ds <= sm.sample_spacing_m * 1.01)
    assert np.all(np.diff(traj.t_s) > 0)
    assert np.all(traj.v_mps <= r.v_max_mps + 1e-9)
    assert np.all(np.abs(traj.v_mps * traj.kappa_1pm) <= r.w_max_radps + 1e-6)
    assert np.all(traj.v_mps**2 * np.abs(traj.kappa_1pm) <= sm.a_lat_max_mps2 + 1e-6)
    accel = np.abs(np.diff(traj.v_mps)) / np.diff(traj.t_s)
    assert np.all(accel <= r.a_max_mps2 * (1 + 1e-6))


def test_straight_line_starts_and_stops_exactly_at_the_ends():
    f = _fields(np.zeros((60, 100), dtype=bool))
    traj = smooth_path([[1, 1], [9, 5]], f, CFG)
    assert np.allclose(traj.xy[0], [1, 1]) and np.allclose(traj.xy[-1], [9, 5])
    assert traj.v_mps[0] == 0 and traj.v_mps[-1] == 0
    assert np.allclose(traj.kappa_1pm, 0, atol=1e-9)
    assert traj.length_m == pytest.approx(np.hypot(8, 4), rel=1e-6)
    assert traj.v_mps.max() == pytest.approx(CFG.robot.v_max_mps)
    _check_limits(traj)


@given(st.lists(st.tuples(st.floats(0.5, 9.5), st.floats(0.5, 9.5)), min_size=2, max_size=7))
@settings(max_examples=40, deadline=None)
def test_any_polyline_on_an_empty_map_gives_a_limited_reference(points):
    f = _fields(np.zeros((100, 100), dtype=bool))
    traj = smooth_path(points, f, CFG)
    p = np.array(points)
    assert np.allclose(traj.xy[0], p[0]) and np.allclose(traj.xy[-1], p[-1])
    _check_limits(traj)


def test_corner_around_an_obstacle_is_repaired():
    occ = np.zeros((100, 100), dtype=bool)
    occ[:60, 40:] = True  # a block to the lower right; the path turns around its corner
    f = _fields(occ)
    # The corner vertex (3.45, 6.45) clears the block corner (4.0, 6.0) by ~0.71 m.
    path = [[1.0, 1.0], [3.45, 6.45], [9.0, 8.0]]
    assert validity_checker(f).polyline_free(path)
    traj = smooth_path(path, f, CFG)
    assert validity_checker(f).points_free(traj.xy).all()
    assert min_clearance_m(traj.xy, f) >= min(CFG.smoothing.keep_clearance_m, min_clearance_m(path, f)) - 0.15
    _check_limits(traj)


def test_velocity_profile_respects_curvature_and_both_ends():
    s = np.linspace(0, 10, 201)
    kappa = np.where((s > 4) & (s < 6), 2.0, 0.0)
    v = velocity_profile(s, kappa, CFG.robot, 0.8, v_start_mps=0.5)
    assert v[0] == pytest.approx(0.5) and v[-1] == 0
    turn = (s > 4) & (s < 6)
    assert np.all(v[turn] <= min(CFG.robot.w_max_radps / 2.0, np.sqrt(0.8 / 2.0)) + 1e-9)
    assert v.max() == pytest.approx(CFG.robot.v_max_mps)


def test_start_equal_to_goal_gives_a_standstill():
    f = _fields(np.zeros((20, 20), dtype=bool))
    traj = smooth_path([[1, 1], [1, 1]], f, CFG)
    assert len(traj) == 2 and np.all(traj.v_mps == 0)


def test_corner_at_the_exit_of_a_narrow_passage_is_moved_until_the_footprint_clears():
    """The contact of 25% map 25000: a 0.8 m passage that opens to the east at its top.

    Turning at the given corner swings the 0.82 m x 0.58 m rectangle into the passage
    walls however tight the B-spline corner is made; the corner must move to where the
    robot has room to turn.
    """
    from workbench.core.footprint import FootprintChecker
    from workbench.core.planning import smoothing as T

    occ = np.zeros((100, 160), dtype=bool)
    occ[20:83, 57:77] = True  # left block x 5.7-7.7 m, y 2.0-8.3 m
    occ[39:57, 85:107] = True  # right block x 8.5-10.7 m, y 3.9-5.7 m
    f = static_fields(OccupancyGrid(occ, 0.1), CFG)
    checker = FootprintChecker(f.grid, CFG.robot, f.clearance_m)
    path = np.array([[8.1, 1.0], [8.1, 5.9], [9.5, 6.6], [14.0, 6.9]])
    assert validity_checker(f).polyline_free(path)
    # Corner tightening alone (the spline repair) still touches ...
    _, xy, psi, _ = T._fit_curve(T.clean_polyline(path), f, CFG, checker)
    assert checker.collides(xy, psi).any()
    # ... the full repair does not, and stays off the inflated grid from start to goal.
    traj = smooth_path(path, f, CFG, footprint=checker)
    assert not checker.collides(traj.xy, traj.psi_rad).any()
    assert validity_checker(f).points_free(traj.xy).all()
    assert np.allclose(traj.xy[0], path[0]) and np.allclose(traj.xy[-1], path[-1])
    _check_limits(traj)


def test_velocity_profile_keeps_turn_rate_headroom_and_slows_where_curvature_changes_fast():
    s = np.linspace(0, 10, 201)
    kappa = np.where((s > 4) & (s < 6), 1.0, 0.0)
    v = velocity_profile(s, kappa, CFG.robot, 10.0, turn_rate_share=0.8)
    turn = (s > 4.2) & (s < 5.8)
    assert np.all(v[turn] * 1.0 <= 0.8 * CFG.robot.w_max_radps + 1e-9)
    # A step of curvature asks v^2 dkappa/ds of the turn rate; the share of alpha_max caps it.
    plain = velocity_profile(s, kappa, CFG.robot, 10.0)
    capped = velocity_profile(s, kappa, CFG.robot, 10.0, turn_accel_share=0.5)
    step = np.abs(s - 4.0) < 0.1
    assert capped[step].max() < plain[step].max()
    assert np.all(capped <= plain + 1e-12)


def test_retimed_keeps_the_path_and_caps_the_speed():
    from workbench.core.planning.smoothing import retimed

    f = _fields(np.zeros((40, 120), dtype=bool))
    traj = smooth_path([[0.5, 2.0], [11.0, 2.0]], f, CFG)
    cap = np.where(traj.x_m < 6.0, 0.3, np.inf)
    slow = retimed(traj, CFG, cap, v_start_mps=0.0)
    np.testing.assert_array_equal(slow.xy, traj.xy)
    assert np.all(slow.v_mps[traj.x_m < 6.0] <= 0.3 + 1e-12)
    assert slow.v_mps.max() == pytest.approx(CFG.robot.v_max_mps)
    assert slow.duration_s > traj.duration_s


def test_dense_waypoints_of_a_gentle_arc_give_its_curvature_at_every_sample():
    # Waypoints every 0.25 m on a circle of radius 5 m (what the side-margin pass hands
    # over): each small bend is rounded over a centimetre or two, between two samples.
    # The reference's curvature must still carry the whole turn at every sample, or the
    # feedforward misses it and the robot runs a steady lateral lag.
    radius = 5.0
    ang = np.arange(0.0, 1.2, 0.25 / radius)
    pts = np.column_stack([1.0 + radius * np.sin(ang), 1.0 + radius * (1.0 - np.cos(ang))])
    traj = smooth_path(pts, _fields(np.zeros((100, 100), dtype=bool)), CFG)
    per_bend = np.convolve(traj.kappa_1pm, np.ones(5) / 5, mode="valid")[20:-20]  # 5 samples = 0.25 m
    assert np.allclose(per_bend, 1.0 / radius, rtol=0.1)
    turn = np.sum(0.5 * (traj.kappa_1pm[1:] + traj.kappa_1pm[:-1]) * np.diff(traj.arc_m))
    assert turn == pytest.approx(np.unwrap(traj.psi_rad)[-1] - traj.psi_rad[0], abs=0.02)
    _check_limits(traj)
