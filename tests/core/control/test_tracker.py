import math

import numpy as np
import pytest
from unicycle_sim import constant_speed_line, simulate

from workbench.config import Config, with_value
from workbench.core.control.base import tracking_error
from workbench.core.control.error_model import error_model
from workbench.core.control.references import builtin_reference
from workbench.core.control.registry import make_controller
from workbench.core.control.tracker import AdaptiveTracker
from workbench.core.types import RobotState
from workbench.errors import InputError


def test_error_state_signs():
    ref = constant_speed_line()
    err = tracking_error(ref, RobotState(0.0, 2.0, 0.1, 0.2, 1.0, 0.0))
    assert err.e_y == pytest.approx(0.1)  # left of the reference
    assert err.e_psi == pytest.approx(0.2)
    assert err.e_v == pytest.approx(0.2)
    assert err.x_ref == pytest.approx(2.0)


def test_error_model_matches_linearised_unicycle():
    A, B = error_model(1.0, 0.5, 0.02, 0.1)
    assert A[0, 1] == pytest.approx(0.02) and A[1, 2] == pytest.approx(-0.01)
    assert B[1, 0] == pytest.approx(0.02) and 0 < B[2, 1] < 1


def test_projection_keeps_gains_inside_omega():
    cfg = with_value(with_value(Config(), "fuzzy.scheduling", True), "fuzzy.lambda_y", 5.0)
    cfg = with_value(cfg, "fuzzy.lambda_psi", 5.0)
    cfg = with_value(cfg, "fuzzy.lambda_v", 5.0)
    ctrl = AdaptiveTracker(cfg)
    ref = constant_speed_line()
    state = ctrl.initial_state(ref)
    rng = np.random.default_rng(1)
    lo, hi = np.array(ctrl.k_lo), np.array(ctrl.k_hi)
    for k in range(400):  # wild, jumping errors in both directions
        rs = RobotState(k * 0.02, 0.02 * k, rng.uniform(-1, 1), rng.uniform(-1.5, 1.5), rng.uniform(0, 1.2), 0.0)
        _, state = ctrl.step(state, rs, ref)
        g = np.array(state.gains)
        assert np.all(g >= lo - 1e-12) and np.all(g <= hi + 1e-12)


def test_gains_outside_bounds_rejected():
    with pytest.raises(InputError, match="k_y"):
        AdaptiveTracker(with_value(Config(), "tracker.k_y", 5.0))


@pytest.mark.parametrize("name", ["adaptive", "fixed"])
def test_error_converges_and_v_does_not_grow(name):
    cfg = Config()
    ref = constant_speed_line()
    run = simulate(make_controller(name, cfg), ref, cfg, 20.0, start=(0.0, 0.3, -0.2), v0=0.8)
    assert abs(run["e_y"][-1]) < 0.005 and abs(run["e_psi"][-1]) < 0.005
    V = run["V"]
    after = V[int(len(V) * 0.3):]  # past the transient (6 s)
    assert np.all(np.diff(after) <= 1e-9 + 1e-3 * after[0])
    assert after[-1] < 1e-3 * V[0]


def test_tracks_builtin_curve_closely():
    cfg = Config()
    ref = builtin_reference("curve", cfg)
    run = simulate(make_controller("adaptive", cfg), ref, cfg, ref.duration_s)
    assert np.max(np.abs(run["e_y"])) < 0.05


def test_observer_converges_to_constant_disturbance():
    # no dead zone: the estimate compensates all of it (the zone's own test is below)
    cfg = with_value(Config(), "tracker.observer_deadzone_sigma", 0.0)
    ref = constant_speed_line(40.0)
    T = 1.0 / cfg.sim.control_hz
    yaw_d, drift = 0.2, 0.05
    ad = simulate(make_controller("adaptive", cfg), ref, cfg, 40.0, v0=0.8, yaw_disturbance_radps=yaw_d,
                  lateral_drift_mps=drift)
    fx = simulate(make_controller("fixed", cfg), ref, cfg, 40.0, v0=0.8, yaw_disturbance_radps=yaw_d,
                  lateral_drift_mps=drift)
    assert ad["d_hat_psi"][-1] == pytest.approx(yaw_d * T, rel=0.1)
    assert ad["d_hat_y"][-1] == pytest.approx(drift * T, rel=0.15)
    assert abs(ad["e_y"][-1]) < 0.01
    assert abs(fx["e_y"][-1]) > 5 * abs(ad["e_y"][-1])  # the fixed law keeps an offset


def test_reference_replacement_is_absorbed():
    cfg = Config()
    old = constant_speed_line()
    new = constant_speed_line(y0=0.4)
    runs = {n: simulate(make_controller(n, cfg), old, cfg, 20.0, v0=0.8, replace_at_s=5.0, replacement=new)
            for n in ("adaptive", "fixed")}
    ad = runs["adaptive"]
    assert ad["jumps"][-1] == 1
    k = int(5.0 * cfg.sim.control_hz)
    assert abs(ad["d_hat_y"][k]) < 1e-3  # the jump did not go into the disturbance estimate
    assert abs(ad["jump_offset_y"][k] + 0.4) < 0.02
    assert abs(ad["y"][-1] - 0.4) < 0.01  # it ends on the new reference
    # handed over as a feedforward lane change: onto the new reference sooner, without overshoot
    area = {n: np.abs(r["y"][k:] - 0.4).sum() for n, r in runs.items()}
    assert area["adaptive"] < area["fixed"]
    assert ad["y"].max() - 0.4 < 0.02
    assert np.max(np.abs(np.diff(ad["w_cmd"]))) <= cfg.robot.alpha_max_radps2 / cfg.sim.control_hz + 1e-9


def test_relaxing_scheduler_settles_below_nominal_and_v_vanishes():
    # the scheduler's own dynamics, in the whole band (the default certificate leaves the
    # default gains no room: gain_certificate.py)
    cfg = with_value(with_value(Config(), "fuzzy.relax_in_steady_state", True), "fuzzy.certified_band", False)
    cfg = with_value(cfg, "fuzzy.scheduling", True)
    ctrl = make_controller("adaptive", cfg)
    run = simulate(ctrl, constant_speed_line(), cfg, 20.0, start=(0.0, 0.2, 0.0), v0=0.8)
    k_nom, k_lo = cfg.tracker.k_y, cfg.tracker.k_y_range[0]
    assert k_lo <= run["k_y"][-1] < k_nom  # no error left: the gains relax (noise rejection)
    assert run["k_y"][-1] == pytest.approx(ctrl.k_ideal[0], abs=1e-3)
    assert np.max(run["k_y"]) > k_nom  # the transient raised them above the PSO value
    assert run["V"][-1] < 1e-3 * run["V"][0]  # K_tilde is measured from the relaxed fixed point
    off = make_controller("adaptive", with_value(cfg, "fuzzy.relax_in_steady_state", False))
    assert off.k_ideal == off.k_nom


@pytest.mark.parametrize("band", [0.3, 10.0])
def test_projection_set_is_omega_cut_to_the_band_around_the_pso_gains(band):
    cfg = with_value(Config(), "fuzzy.band", band)
    ctrl = AdaptiveTracker(cfg)
    tr = cfg.tracker
    for i, (k, rng_) in enumerate(((tr.k_y, tr.k_y_range), (tr.k_psi, tr.k_psi_range), (tr.k_v, tr.k_v_range))):
        # the certificate (gain_certificate.py) may shrink the band further, never widen it
        assert ctrl.k_lo[i] >= max(rng_[0], k * (1 - band)) - 1e-12
        assert ctrl.k_hi[i] <= min(rng_[1], k * (1 + band)) + 1e-12
        uncertified = AdaptiveTracker(with_value(cfg, "fuzzy.certified_band", False))
        assert uncertified.k_lo[i] == pytest.approx(max(rng_[0], k * (1 - band)))
        assert uncertified.k_hi[i] == pytest.approx(min(rng_[1], k * (1 + band)))
        assert rng_[0] <= ctrl.k_lo[i] <= k <= ctrl.k_hi[i] <= rng_[1]


def test_observer_dead_zone_ignores_noise_sized_estimates_and_still_compensates_a_real_drift():
    cfg = Config()
    ctrl = AdaptiveTracker(cfg)
    d, g = cfg.disturbance, cfg.tracker.observer_gain_y
    assert ctrl.obs_deadzone[0] == pytest.approx(
        cfg.tracker.observer_deadzone_sigma * math.sqrt(2.0) * d.pose_noise_xy_m * math.sqrt(g / (2.0 - g)))
    assert AdaptiveTracker(with_value(cfg, "disturbance.enabled", False)).obs_deadzone == (0.0, 0.0, 0.0)
    ref = constant_speed_line(40.0)
    runs = {n: simulate(make_controller(n, cfg), ref, cfg, 40.0, v0=0.8, lateral_drift_mps=0.08)
            for n in ("adaptive", "fixed")}
    # a drift well beyond the noise's wander is still compensated, in part (the zone is subtracted)
    assert abs(runs["adaptive"]["e_y"][-1]) < 0.8 * abs(runs["fixed"]["e_y"][-1])


def _kink_window(member, run):
    """The periods from 1 s before the robot reaches the kink of ``member`` to 3 s after, and every period's distance to the path."""
    from workbench.sim.metrics import project_on_polyline

    kink = next(j for j in member.jumps if j.kind == "heading")
    proj = project_on_polyline(run.xy, member.trajectory.xy)
    k0 = int(np.argmax(proj.segment >= kink.index))
    return slice(max(k0 - 50, 0), k0 + 150), proj.distance_m


@pytest.mark.parametrize("seed", [1005, 1007])  # training members with a kink of -0.45 and -0.25 rad
def test_a_heading_jump_is_detected_handed_over_and_no_worse_than_fixed_gains(seed):
    from workbench.core.control.reference_family import family_member
    from workbench.sim.tracking import run_tracking

    runs = {}
    for name, flag in (("fixed", True), ("adaptive", True), ("adaptive-off", False)):
        cfg = with_value(Config(), "tracker.heading_jumps", flag)
        member = family_member(seed, cfg)
        runs[name] = run_tracking(member.trajectory, make_controller(name.removesuffix("-off"), cfg), cfg, seed=0)
    at_kink = {n: _kink_window(member, r) for n, r in runs.items()}
    jumps = {n: r.telemetry["jumps"][at_kink[n][0]] for n, r in runs.items()}
    assert jumps["adaptive"][-1] > jumps["adaptive"][0] and jumps["adaptive-off"][-1] == jumps["adaptive-off"][0]
    # absorbed, not estimated: the observer's heading channel stays within its noise-sized dead zone
    cap = AdaptiveTracker(Config()).obs_cap[1]
    assert np.max(np.abs(runs["adaptive"].telemetry["d_hat_psi"][at_kink["adaptive"][0]])) < 0.2 * cap
    # the same gains as fixed: around the kink and over the whole run within 10 % of fixed's error
    area = {n: d[window].sum() for n, (window, d) in at_kink.items()}
    assert area["adaptive"] <= 1.1 * area["fixed"]
    assert at_kink["adaptive"][1].mean() <= 1.1 * at_kink["fixed"][1].mean()


@pytest.mark.parametrize("name", ["straight", "curve", "s-curve", "family:1003", "family:1009"])
def test_heading_jump_detection_never_fires_on_a_smooth_path(name):
    # the built-ins have no jump at all, the two members only sideways ones (and pulses, noise and speed steps)
    from workbench.core.control.reference_names import reference_by_name
    from workbench.sim.tracking import run_tracking

    counts = {}
    for flag in (True, False):
        cfg = with_value(Config(), "tracker.heading_jumps", flag)
        ref = reference_by_name(name, cfg)
        counts[flag] = [run_tracking(ref, make_controller("adaptive", cfg), cfg, seed=s).telemetry["jumps"][-1]
                        for s in range(2)]
    assert counts[True] == counts[False]
