import numpy as np
import pytest

from workbench.core.control.handover import (
    Handover,
    heading_return,
    heading_return_duration_s,
    lane_change,
    lane_change_length_m,
    plan_handover,
)
from workbench.core.trajectory import Trajectory

W_CAP, ALPHA_CAP = 1.05, 2.1


def _line(v: float = 1.0, length_m: float = 12.0) -> Trajectory:
    """A constant-speed straight line along x sampled every 2 cm."""
    s = np.arange(0.0, length_m, 0.02)
    zeros = np.zeros_like(s)
    return Trajectory(s / v, s, zeros, zeros, np.full_like(s, v), zeros)


def test_lane_change_runs_from_offset_to_zero_along_the_arc_within_the_limits():
    v = 1.0
    L = lane_change_length_m(-0.4, v, W_CAP, ALPHA_CAP)
    s = np.linspace(0.0, L, 2001)
    plan = np.array([lane_change(-0.4, si, L, v) for si in s])
    assert plan[0, 0] == pytest.approx(-0.4) and abs(plan[-1, 0]) < 1e-9
    assert np.all(np.diff(plan[:, 0]) >= -1e-12)  # moves monotonically onto the new line
    assert np.all(plan[:, 1] >= 0.0)  # heads left (towards it) all the way
    # its heading is the slope of its lateral motion along the arc: de_y/ds = tan(e_psi)
    np.testing.assert_allclose(np.gradient(plan[:, 0], s), np.tan(plan[:, 1]), atol=2e-3)
    # its yaw rate and yaw acceleration at speed v stay within the caps; the sizing is
    # small-angle, so the acceleration may exceed its cap by the factor 1 + tan^2 of the steepest heading
    t = s / v
    assert np.max(np.abs(plan[:, 2])) <= W_CAP * 1.001
    steepest = np.max(np.abs(np.tan(plan[:, 1])))
    assert np.max(np.abs(np.gradient(plan[:, 2], t))) <= ALPHA_CAP * (1.0 + steepest**2)
    # the same offset at a smaller share of the limits takes longer
    assert lane_change_length_m(-0.4, v, 0.5 * W_CAP, 0.5 * ALPHA_CAP) > L
    assert lane_change(-0.4, L + 0.1, L, v) == (0.0, 0.0, 0.0)


def test_a_lane_change_is_geometry_its_heading_does_not_depend_on_the_speed():
    L = lane_change_length_m(0.3, 1.0, W_CAP, ALPHA_CAP)
    for s in (0.1 * L, 0.4 * L, 0.8 * L):
        slow, fast = lane_change(0.3, s, L, 0.2), lane_change(0.3, s, L, 1.0)
        assert slow[:2] == fast[:2]  # e_y and e_psi at a point of the arc
        assert slow[2] == pytest.approx(0.2 * fast[2])  # the yaw rate scales with the speed
    # at a stop it waits: no progress along the arc, no yaw rate
    ho = Handover(0.3, 0.0, 0.0, 0.0, L, 0.0).advanced(1.0, 0.0)
    assert ho.travelled_m == 0.0 and ho.plan(0.0, 0.0) == (0.3, 0.0, 0.0) and ho.running


def test_heading_return_turns_from_offset_to_zero_within_the_limits():
    v, h = 0.6, -0.4
    D = heading_return_duration_s(h, W_CAP, ALPHA_CAP)
    t = np.linspace(0.0, D, 2001)
    plan = np.array([heading_return(h, tt, D, v) for tt in t])
    assert plan[0, 1] == pytest.approx(h) and abs(plan[-1, 1]) < 1e-9 and abs(plan[-1, 0]) < 1e-9
    assert np.all(np.diff(plan[:, 1]) >= -1e-12)  # turns monotonically back onto the reference heading
    # its e_y is the sideways drift that heading still causes (small-angle): de_y/dt = v e_psi
    np.testing.assert_allclose(np.gradient(plan[:, 0], t), v * plan[:, 1], atol=2e-3)
    # the turn's yaw rate and yaw acceleration stay within the caps
    assert np.max(np.abs(plan[:, 2])) <= W_CAP * 1.001
    assert np.max(np.abs(np.gradient(plan[:, 2], t))) <= ALPHA_CAP * 1.001


def test_a_planned_hand_over_starts_at_the_error_and_ends_on_the_line_with_the_reference_heading():
    ref = _line()
    ho = plan_handover(0.25, -0.3, ref, 0, 1.0, W_CAP, ALPHA_CAP)
    assert ho.plan(0.0, 1.0)[:2] == pytest.approx((0.25, -0.3))  # the feedback sees no error at the start
    T = 0.01
    while ho.running:
        ho = ho.advanced(T, 1.0)
    assert ho.plan(0.0, 1.0) == (0.0, 0.0, 0.0)
    # a heading towards the line shortens the lane change: the turn's drift takes part of the offset
    towards = plan_handover(0.25, -0.3, ref, 0, 1.0, W_CAP, ALPHA_CAP)
    away = plan_handover(0.25, 0.3, ref, 0, 1.0, W_CAP, ALPHA_CAP)
    assert abs(towards.offset_m) < 0.25 < abs(away.offset_m)
    assert towards.length_m < away.length_m


def test_a_jump_at_a_stop_is_sized_for_the_speed_the_reference_picks_up_on_the_way():
    # the reference speeds up from 0.2 to 1 m/s in the first metre: a lane change sized at
    # 0.2 m/s would ask for 5 times its yaw rate when the speed has come
    s = np.arange(0.0, 10.0, 0.02)
    v = np.clip(0.2 + 0.8 * s, 0.2, 1.0)
    t = np.concatenate([[0.0], np.cumsum(np.diff(s) / v[1:])])
    ref = Trajectory(t, s, np.zeros_like(s), np.zeros_like(s), v, np.zeros_like(s))
    ho = plan_handover(0.4, 0.0, ref, 0, 0.2, W_CAP, ALPHA_CAP)
    assert ho.length_m == pytest.approx(lane_change_length_m(0.4, 1.0, W_CAP, ALPHA_CAP))
