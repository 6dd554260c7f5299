import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from small_maps import rect_problem

from workbench.config import Config, with_value
from workbench.core.maps.fields import Mover
from workbench.core.planning.local_planner import plan_local, unicycle_rollouts

CFG = Config()
# Two boxes and a wall segment on a 15 x 15 m map.
PROBLEM = rect_problem([(5.0, 5.0, 6.0, 9.0), (8.0, 2.0, 11.0, 3.0), (9.0, 7.0, 9.5, 12.0)])
FIELDS = PROBLEM.fields


def _independent_clearance(pose, v, w, movers=(), horizon=2.0):
    """Clearance of one rollout recomputed on a very fine time grid (robot centre to obstacles/movers)."""
    t = np.linspace(0.0, horizon, 2001)
    poses = unicycle_rollouts(pose, np.array([v]), np.array([w]), t)[0]
    c = FIELDS.grid.lookup(FIELDS.clearance_m, poses[:, :2], outside=0.0)
    for m in movers:
        mx = m.position_xy[0] + m.velocity_xy[0] * t
        my = m.position_xy[1] + m.velocity_xy[1] * t
        c = np.minimum(c, np.hypot(poses[:, 0] - mx, poses[:, 1] - my) - m.radius_m)
    return float(c.min())


def test_shapes_window_and_rollout_geometry():
    lp = plan_local((3.0, 3.0, 0.4), 0.6, 0.2, FIELDS, CFG, target_xy=(13.0, 13.0))
    steps = int(round(CFG.local_planner.horizon_s / CFG.local_planner.rollout_dt_s))
    k = CFG.local_planner.v_samples * CFG.local_planner.w_samples
    assert lp.rollouts.shape == (k, steps + 1, 3) and lp.scores.shape == (k,) and lp.valid.shape == (k,)
    assert np.allclose(lp.rollouts[:, 0], (3.0, 3.0, 0.4))
    r = CFG.robot
    v, w = lp.samples_vw.T
    assert v.min() == pytest.approx(0.6 - r.a_max_mps2 * 0.05) and v.max() == pytest.approx(0.6 + r.a_max_mps2 * 0.05)
    assert w.min() == pytest.approx(0.2 - r.alpha_max_radps2 * 0.05) and w.max() == pytest.approx(0.2 + r.alpha_max_radps2 * 0.05)
    # Constant (v, w): every step advances the same arc length and turns by the same angle.
    step = np.hypot(*np.diff(lp.rollouts[:, :, :2], axis=1).transpose(2, 0, 1))
    assert np.allclose(step, (v * lp.dt_s)[:, None] * np.sinc(w * lp.dt_s / 2 / np.pi)[:, None])
    assert lp.best >= 0 and lp.valid[lp.best]
    assert (lp.command.v_mps, lp.command.w_radps) == tuple(lp.samples_vw[lp.best])


def test_window_is_clipped_to_the_limits():
    lp = plan_local((3.0, 3.0, 0.0), 0.0, 1.5, FIELDS, CFG, target_xy=(13.0, 13.0))
    v, w = lp.samples_vw.T
    assert v.min() == 0.0 and w.max() == pytest.approx(CFG.robot.w_max_radps)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(0.5, 14.5), y=st.floats(0.5, 14.5), psi=st.floats(-math.pi, math.pi),
       v=st.floats(0.0, 1.2), w=st.floats(-1.5, 1.5), with_mover=st.booleans(),
       mx=st.floats(0.0, 15.0), my=st.floats(0.0, 15.0), mvx=st.floats(-0.8, 0.8), mvy=st.floats(-0.8, 0.8))
def test_never_picks_an_unsafe_rollout_when_a_safe_one_exists(x, y, psi, v, w, with_mover, mx, my, mvx, mvy):
    movers = (Mover((mx, my), (mvx, mvy), 0.3),) if with_mover else ()
    pose = (x, y, psi)
    lp = plan_local(pose, v, w, FIELDS, CFG, target_xy=(13.0, 13.0), movers=movers)
    safety = CFG.local_planner.min_safety_m
    if not lp.recovering:
        assert np.array_equal(lp.valid, lp.clearance_m >= safety)
    fine = np.array([_independent_clearance(pose, a, b, movers) for a, b in lp.samples_vw])
    if np.any(fine >= safety + 0.01):
        assert lp.best >= 0
        assert lp.clearance_m[lp.best] >= safety
        # Half-cell sampling in the planner vs a 1 mm grid here: within a cell's reach.
        assert fine[lp.best] >= safety - 0.1
    if lp.best < 0:
        assert not lp.valid.any()
        assert lp.command.v_mps == pytest.approx(lp.samples_vw[:, 0].min())  # brakes


def test_a_mover_ahead_rejects_the_straight_rollouts():
    pose = (2.0, 12.0, 0.0)
    free = plan_local(pose, 1.0, 0.0, FIELDS, CFG, target_xy=(14.0, 12.0))
    assert free.valid.all()
    mover = Mover((3.6, 12.0), (0.0, 0.0), 0.3)
    lp = plan_local(pose, 1.0, 0.0, FIELDS, CFG, target_xy=(14.0, 12.0), movers=(mover,))
    assert not lp.valid.all()
    straight = np.isclose(lp.samples_vw[:, 1], 0.0) & (lp.samples_vw[:, 0] > 0.9)
    assert not lp.valid[straight].any()
    if lp.best >= 0:
        assert lp.clearance_m[lp.best] >= CFG.local_planner.min_safety_m


def test_nothing_valid_gives_a_braking_fallback():
    # Driving fast straight at a wall 1 m ahead: no rollout of the window can stay 0.45 m away.
    pose = (4.0, 7.0, 0.0)
    lp = plan_local(pose, 1.2, 0.0, FIELDS, CFG, target_xy=(13.0, 7.0))
    assert lp.best == -1 and not lp.valid.any() and np.all(np.isneginf(lp.scores))
    assert lp.command.v_mps == pytest.approx(1.2 - CFG.robot.a_max_mps2 * 0.05)


def test_recovery_inside_the_safety_distance_moves_away():
    pose = (4.65, 7.0, math.pi)  # facing away from the box at x = 5, 0.4 m from its cells
    now = float(FIELDS.grid.lookup(FIELDS.clearance_m, np.array([pose[:2]]))[0])
    assert now < CFG.local_planner.min_safety_m
    lp = plan_local(pose, 0.3, 0.0, FIELDS, CFG, target_xy=(1.0, 7.0))
    assert lp.recovering and lp.best >= 0
    assert lp.clearance_m[lp.best] >= now - 1e-12


def test_reference_term_pulls_towards_the_reference():
    cfg = with_value(with_value(Config(), "local_planner.a", 0.0), "local_planner.d", 2.0)
    ref = np.column_stack([np.linspace(0, 15, 300), np.full(300, 13.5)])  # a line 1.5 m to the left
    lp = plan_local((1.0, 12.0, 0.0), 0.8, 0.0, FIELDS, cfg, target_xy=(14.0, 12.0), reference_xy=ref)
    assert lp.command.w_radps > 0
    # Without a reference (d has nothing to act on) the choice is made by H, V, D alone.
    lp0 = plan_local((1.0, 12.0, 0.0), 0.8, 0.0, FIELDS, cfg, target_xy=(14.0, 12.0))
    assert "T" not in lp0.terms and "T" in lp.terms


def test_target_defaults_to_a_lookahead_point_on_the_reference_and_is_deterministic():
    ref = np.column_stack([np.linspace(1, 14, 200), np.linspace(12, 14, 200)])
    a = plan_local((1.0, 12.0, 0.0), 0.5, 0.0, FIELDS, CFG, reference_xy=ref)
    b = plan_local((1.0, 12.0, 0.0), 0.5, 0.0, FIELDS, CFG, reference_xy=ref)
    assert a.best == b.best and np.array_equal(a.scores, b.scores)
    with pytest.raises(ValueError):
        plan_local((1.0, 12.0, 0.0), 0.5, 0.0, FIELDS, CFG)
