"""Disturbances: off means exact, on is seeded, latency and regions do what they say."""

import numpy as np
import pytest

from workbench.config import Config, DisturbanceConfig, with_value
from workbench.core.types import Command, RobotState
from workbench.errors import InputError
from workbench.sim.disturbances import Disturbances, SensorDelayLine, disturbances_off, parse_adhesion_regions
from workbench.sim.plant import Plant
from workbench.sim.world import open_field_grid

GRID = open_field_grid(np.array([[0.0, 0.0], [8.0, 2.0]]), margin_m=2.0)


def _run(config, seed, ticks=150, command=Command(0.8, 0.2)):  # noqa: B008 (a frozen value)
    """(true states, sensed states) of a plant driven by a fixed command."""
    plant = Plant(GRID, config, start=(0.0, 0.0, 0.0), seed=seed)
    true, sensed = [], []
    for _ in range(ticks):
        true.append(plant.true_state())
        sensed.append(plant.sense())
        plant.advance(command)
    return true, sensed, plant


def test_all_off_senses_the_exact_current_state():
    cfg = disturbances_off(Config())
    true, sensed, plant = _run(cfg, seed=5)
    assert true == sensed  # frozen dataclasses: every field bit for bit
    assert plant.disturbances.pulses == []
    assert plant.disturbances.adhesion_at(1.0, 1.0) == 1.0


def test_off_ignores_every_other_disturbance_setting():
    cfg = disturbances_off(Config())
    loud = with_value(with_value(cfg, "disturbance.pose_noise_xy_m", 0.5), "disturbance.pulse_rate_hz", 50.0)
    loud = with_value(loud, "disturbance.adhesion_regions", "-10 -10 10 10 0.1")
    a = _run(cfg, seed=1)
    b = _run(loud, seed=2)
    assert a[0] == b[0] and a[1] == b[1]


def test_same_seed_same_disturbances_other_seed_other_ones():
    cfg = with_value(Config(), "disturbance.pulse_rate_hz", 2.0)  # several pulses in 3 s
    a_true, a_sensed, a_plant = _run(cfg, seed=11)
    b_true, b_sensed, b_plant = _run(cfg, seed=11)
    _c_true, c_sensed, c_plant = _run(cfg, seed=12)
    assert a_true == b_true and a_sensed == b_sensed
    assert a_plant.disturbances.pulses == b_plant.disturbances.pulses
    assert len(a_plant.disturbances.pulses) >= 2
    assert a_sensed != c_sensed
    assert a_plant.disturbances.pulses != c_plant.disturbances.pulses
    # Noise is noise: the sensed pose differs from the true one, by millimetres.
    dx = np.array([s.x_m - t.x_m for s, t in zip(a_sensed, a_true)])
    assert 0 < np.abs(dx).mean() < 0.05


def test_latency_without_noise_is_a_pure_delay():
    cfg = Config()
    for key, value in [("pose_noise_xy_m", 0.0), ("pose_noise_psi_rad", 0.0), ("velocity_noise_mps", 0.0),
                       ("yaw_rate_noise_radps", 0.0), ("sampling_jitter_s", 0.0), ("pulse_rate_hz", 0.0),
                       ("sensor_latency_s", 0.04)]:
        cfg = with_value(cfg, f"disturbance.{key}", value)
    plant = Plant(GRID, cfg, start=(0.0, 0.0, 0.0), seed=0)
    history = [plant.true_state()]
    for _ in range(100):
        for _ in range(plant.clock.steps_per_control):
            plant.physics_step(Command(1.0, 0.3))
            history.append(plant.true_state())
        sensed = plant.sense()
        late = history[max(-1 - 8, -len(history))]  # 0.04 s = 8 physics steps of 5 ms
        assert (sensed.x_m, sensed.y_m, sensed.psi_rad, sensed.v_mps) == (late.x_m, late.y_m, late.psi_rad, late.v_mps)
        assert sensed.t_s == plant.time_s  # stamped when the controller gets it


def test_pulses_push_the_robot_sideways():
    cfg = Config()
    for key, value in [("pose_noise_xy_m", 0.0), ("pose_noise_psi_rad", 0.0), ("pulse_rate_hz", 1.0),
                       ("pulse_force_n", (450.0, 450.0))]:
        cfg = with_value(cfg, f"disturbance.{key}", value)
    true, _, plant = _run(cfg, seed=3, ticks=200, command=Command(0.5, 0.0))
    assert plant.disturbances.pulses
    assert max(abs(s.y_m) for s in true) > 0.01
    still, _, _ = _run(with_value(cfg, "disturbance.pulse_rate_hz", 0.0), seed=3, ticks=200, command=Command(0.5, 0.0))
    assert max(abs(s.y_m) for s in still) < 1e-9


def test_adhesion_regions_parse_and_the_last_one_wins():
    regions = parse_adhesion_regions("0 0 4 2 0.5; 1, 1, 2, 2, 0.2\n")
    assert regions.shape == (2, 5)
    d = Disturbances(DisturbanceConfig(adhesion_regions="0 0 4 2 0.5; 1 1 2 2 0.2", adhesion_default=0.9),
                     np.random.default_rng(0), 0.005)
    assert d.adhesion_at(3.0, 0.5) == 0.5
    assert d.adhesion_at(1.5, 1.5) == 0.2
    assert d.adhesion_at(-1.0, 0.0) == 0.9
    for bad in ("0 0 4 2", "0 0 4 x 0.5", "4 0 0 2 0.5", "0 0 4 2 1.5"):
        with pytest.raises(InputError, match="adhesion_regions"):
            parse_adhesion_regions(bad)


def test_a_low_adhesion_region_reaches_the_robot():
    cfg = with_value(Config(), "disturbance.adhesion_regions", "-5 -5 50 50 0.25")
    plant = Plant(GRID, cfg, start=(0.0, 0.0, 0.0), seed=0)
    plant.advance(Command(0.5, 0.0))
    assert plant.robot.adhesion == 0.25
    assert plant.robot.pivot.max_force == pytest.approx(0.25 * plant.robot.grip_force_n)


def test_delay_line_keeps_what_the_latency_needs():
    line = SensorDelayLine(max_age_steps=3)
    for k in range(10):
        line.push(RobotState(float(k), 0.0, 0.0, 0.0, 0.0, 0.0))
    assert line.sample(0).t_s == 9.0
    assert line.sample(3).t_s == 6.0
    assert line.sample(50).t_s == 6.0  # older than kept: the oldest one
