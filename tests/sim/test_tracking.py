"""The tracking episode: determinism, completion, collisions, timing checks."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from workbench.config import Config, with_value
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command
from workbench.errors import InputError
from workbench.sim.disturbances import disturbances_off
from workbench.sim.metrics import tracking_metrics
from workbench.sim.movers import MoverSpec
from workbench.sim.tracking import TrackingRun, run_tracking


def straight_reference(length_m=6.0, v_mps=0.8, t0_s=0.0, y_m=0.0, ds_m=0.05):
    s = np.arange(0.0, length_m + 1e-9, ds_m)
    n = len(s)
    return Trajectory(t0_s + s / v_mps, s.copy(), np.full(n, y_m), np.zeros(n), np.full(n, v_mps), np.zeros(n))


@dataclass(frozen=True)
class PursuitState:
    distance_m: float = 0.0
    steps: int = 0

    def telemetry(self):
        return {"e_y": self.distance_m, "steps": float(self.steps)}


class PurePursuit:
    """Tiny test controller: steer onto the reference point a look-ahead distance ahead."""

    def __init__(self, lookahead_m=0.6):
        self.lookahead_m = lookahead_m

    def initial_state(self, reference):
        return PursuitState()

    def step(self, state, robot, reference):
        d = np.hypot(reference.x_m - robot.x_m, reference.y_m - robot.y_m)
        i = int(np.argmin(d))
        s = np.r_[0.0, np.cumsum(np.hypot(np.diff(reference.x_m), np.diff(reference.y_m)))]
        j = min(int(np.searchsorted(s, s[i] + self.lookahead_m)), len(s) - 1)
        dx, dy = reference.x_m[j] - robot.x_m, reference.y_m[j] - robot.y_m
        c, sn = math.cos(robot.psi_rad), math.sin(robot.psi_rad)
        lateral = -sn * dx + c * dy
        dist2 = dx * dx + dy * dy
        v = float(reference.v_mps[i])
        if j == len(s) - 1:  # run out the last look-ahead: slow down onto the end point
            v = min(v, math.sqrt(dist2))
        return Command(v, 2.0 * v * lateral / max(dist2, 1e-6)), PursuitState(float(d[i]), state.steps + 1)


def _assert_runs_equal(a: TrackingRun, b: TrackingRun):
    for name in ("t_s", "x_m", "y_m", "psi_rad", "v_mps", "w_radps", "sensed_x_m", "sensed_y_m",
                 "sensed_psi_rad", "cmd_v_mps", "cmd_w_radps"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.telemetry.keys() == b.telemetry.keys()
    for k in a.telemetry:
        assert np.array_equal(a.telemetry[k], b.telemetry[k])
    assert (a.collided, a.reached_end, a.end_time_s, a.final_pose) == (b.collided, b.reached_end, b.end_time_s, b.final_pose)


def test_same_seed_same_run_bit_for_bit_with_disturbances_and_a_mover():
    cfg = with_value(Config(), "disturbance.pulse_rate_hz", 1.0)
    ref = straight_reference(5.0)
    movers = [MoverSpec.bounce((2.0, 1.5), (4.0, 2.5), 0.5)]
    a = run_tracking(ref, PurePursuit(), cfg, seed=4, movers=movers)
    b = run_tracking(ref, PurePursuit(), cfg, seed=4, movers=movers)
    _assert_runs_equal(a, b)
    c = run_tracking(ref, PurePursuit(), cfg, seed=5, movers=movers)
    assert not np.array_equal(a.sensed_x_m[: len(c)], c.sensed_x_m[: len(a)])


def test_pure_pursuit_completes_a_straight_reference():
    ref = straight_reference(6.0, t0_s=2.0)
    run = run_tracking(ref, PurePursuit(), Config(), seed=0)
    assert run.reached_end and not run.collided
    assert run.t_s[0] == 2.0  # sim time runs on the reference's clock
    assert run.end_time_s - 2.0 >= ref.duration_s
    m = tracking_metrics(run, ref)
    assert m["mean_tracking_error_m"] < 0.03  # default (moderate) disturbances
    assert m["max_lateral_error_m"] < 0.1
    # the controller's telemetry is logged per control step
    assert run.telemetry["steps"].tolist() == list(range(1, len(run) + 1))  # state after each step
    off = run_tracking(ref, PurePursuit(), disturbances_off(Config()), seed=0)
    assert tracking_metrics(off, ref)["max_lateral_error_m"] < 1e-6


def test_a_wall_across_the_reference_ends_the_run_as_a_collision():
    occ = np.zeros((40, 120), dtype=bool)
    occ[:, 70:74] = True  # wall at x = 3.5 m
    grid = OccupancyGrid(occ, 0.05, (-1.0, -1.0))
    ref = straight_reference(4.5)
    run = run_tracking(ref, PurePursuit(), disturbances_off(Config()), seed=0, grid=grid)
    assert run.collided and run.collision_kind == "static" and not run.reached_end
    assert run.collision_time_s == pytest.approx((3.5 - 1.0 - 0.41) / 0.8, abs=0.1)
    assert run.end_time_s <= run.collision_time_s + 0.02
    assert tracking_metrics(run, ref)["collided"] is True


def test_the_run_stops_at_max_time():
    ref = straight_reference(6.0)

    class Standstill(PurePursuit):
        def step(self, state, robot, reference):
            return Command(0.0, 0.0), state

    run = run_tracking(ref, Standstill(), Config(), seed=0, max_time_s=1.0)
    assert not run.reached_end and not run.collided
    assert len(run) == 50 and run.end_time_s == pytest.approx(1.0)


def test_a_physics_step_that_does_not_divide_the_control_period_is_rejected():
    cfg = with_value(Config(), "sim.physics_dt_s", 0.007)
    with pytest.raises(InputError, match="does not divide the control period"):
        run_tracking(straight_reference(2.0), PurePursuit(), cfg, seed=0)


def test_non_finite_commands_are_reported():
    class Broken(PurePursuit):
        def step(self, state, robot, reference):
            return Command(float("nan"), 0.0), state

    from workbench.errors import PlanningError

    with pytest.raises(PlanningError, match="non-finite"):
        run_tracking(straight_reference(2.0), Broken(), Config(), seed=0)


def test_a_reference_starting_off_the_map_is_an_input_error():
    grid = OccupancyGrid(np.zeros((20, 20), dtype=bool), 0.1, (5.0, 5.0))
    with pytest.raises(InputError, match="outside the map"):
        run_tracking(straight_reference(2.0), PurePursuit(), Config(), seed=0, grid=grid)
