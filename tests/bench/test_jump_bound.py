import numpy as np

from workbench.bench.jump_bound import _drop_collinear, _rollout, optimal_jump_response
from workbench.config import Config
from workbench.core.control.references import builtin_reference
from workbench.sim.metrics import project_on_polyline


def test_dropping_collinear_vertices_keeps_every_distance():
    ref = builtin_reference("jump", Config())
    short = _drop_collinear(ref.xy)
    assert len(short) == 4  # start, the two ends of the step, end
    pts = np.random.default_rng(0).uniform([-1, -1], [13, 1.5], (500, 2))
    np.testing.assert_allclose(project_on_polyline(pts, short).distance_m,
                               project_on_polyline(pts, ref.xy).distance_m, atol=1e-12)


def test_rollout_without_increments_drives_straight_at_the_start_speed():
    xy, w, v = _rollout(np.zeros(100), 50, 1.0, np.array([5.0, 0.0]), 0.0, 0.02, 0.8, 1, free_speed=True)
    np.testing.assert_allclose(xy[:, 1], 0.0)
    np.testing.assert_allclose(np.diff(xy[:, 0]), 0.02)
    assert np.all(w == 0.0) and np.all(v == 1.0)


def test_optimum_obeys_the_command_limits_and_beats_not_turning():
    cfg = Config()
    opt = optimal_jump_response(cfg, horizon_s=1.6)
    period = 1.0 / cfg.sim.control_hz
    assert np.max(np.abs(opt.w_cmd)) <= cfg.robot.w_max_radps + 1e-6
    assert np.max(np.abs(np.diff(np.r_[0.0, opt.w_cmd]))) <= cfg.robot.alpha_max_radps2 * period + 1e-6
    # driving on without turning leaves min(distance past the step, 0.4 m) the whole time
    straight_area = float(np.sum(np.minimum(np.arange(1, 81) * period, 0.4)) * period)
    assert opt.area_m_s < 0.8 * straight_area
    assert opt.error_m[-1] < 0.05
