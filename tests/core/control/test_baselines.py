import numpy as np
import pytest
from unicycle_sim import constant_speed_line, simulate

from workbench.config import Config, with_value
from workbench.core.control.references import builtin_reference
from workbench.core.control.registry import make_controller
from workbench.errors import InputError


def test_mpc_respects_input_and_rate_bounds():
    cfg = Config()
    ref = builtin_reference("curve", cfg)
    ctrl = make_controller("mpc", cfg)
    # start off the path, turned away: the QP has to work against its bounds
    run = simulate(ctrl, ref, cfg, 8.0, start=(0.0, 0.5, -0.6))
    T = 1.0 / cfg.sim.control_hz
    rb = cfg.robot
    assert np.all(run["v_cmd"] >= 0) and np.all(run["v_cmd"] <= rb.v_max_mps + 1e-9)
    assert np.all(np.abs(run["w_cmd"]) <= rb.w_max_radps + 1e-9)
    assert np.max(np.abs(np.diff(run["w_cmd"]))) <= rb.alpha_max_radps2 * T + 1e-9
    assert np.max(np.abs(np.diff(run["v_cmd"]))) <= rb.a_max_mps2 * T + 1e-9
    assert np.mean(run["qp_ok"]) > 0.95  # the QP is solved, not just clipped afterwards
    assert np.abs(run["e_y"][-50:]).max() < 0.05


def test_mpc_qp_solution_within_bounds_before_clipping():
    cfg = Config()
    ctrl = make_controller("mpc", cfg)
    ref = constant_speed_line()
    simulate(ctrl, ref, cfg, 3.0, start=(0.0, 0.4, 0.0), v0=0.8)
    x = ctrl.solver.solve(raise_error=False).x
    u = x[ctrl.n_x:].reshape(-1, 2)
    assert np.all(np.abs(u[:, 0]) <= cfg.robot.w_max_radps + 1e-2)


def test_pid_tracks_line_and_curve():
    cfg = Config()
    run = simulate(make_controller("pid", cfg), constant_speed_line(), cfg, 20.0, start=(0.0, 0.3, 0.0), v0=0.8)
    assert abs(run["e_y"][-1]) < 0.03 and np.max(run["e_y"][len(run["e_y"]) // 2 :]) < 0.06
    ref = builtin_reference("s-curve", cfg)
    run = simulate(make_controller("pid", cfg), ref, cfg, ref.duration_s)
    assert np.max(np.abs(run["e_y"])) < 0.5


def test_pid_integral_removes_constant_yaw_disturbance_and_is_clamped():
    cfg = Config()
    run = simulate(make_controller("pid", cfg), constant_speed_line(40.0), cfg, 40.0, v0=0.8,
                   yaw_disturbance_radps=0.2)
    assert abs(run["e_y"][-1]) < 0.02
    assert np.all(np.abs(cfg.pid.ki_y * run["i_y"]) <= cfg.pid.integral_limit + 1e-12)


def test_pid_gain_outside_range_rejected():
    with pytest.raises(InputError, match="pid.kp_y"):
        make_controller("pid", with_value(Config(), "pid.kp_y", 9.0))


def test_fixed_gain_is_adaptive_law_without_scheduler_and_observer():
    cfg = Config()
    run = simulate(make_controller("fixed", cfg), constant_speed_line(), cfg, 5.0, start=(0.0, 0.2, 0.0), v0=0.8)
    assert np.all(run["k_y"] == cfg.tracker.k_y) and np.all(run["d_hat_psi"] == 0)


def test_unknown_controller():
    with pytest.raises(InputError, match="unknown controller"):
        make_controller("lqr", Config())
