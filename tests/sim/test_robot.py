"""The traction-driven robot: limits, actuator lag, following the command, slip."""

import math

import numpy as np
import pytest

from workbench.config import Config, with_value
from workbench.core.types import Command
from workbench.sim.disturbances import disturbances_off
from workbench.sim.robot import Robot
from workbench.sim.world import World, open_field_grid

CFG = disturbances_off(Config())
DT = CFG.sim.physics_dt_s


def _open_world(cfg=CFG, extent=((-2.0, -2.0), (14.0, 8.0))):
    return World(open_field_grid(np.array(extent), margin_m=1.0), cfg)


def _drive(world, robot, command, steps):
    """Hold a command; returns arrays of (v_act, w_act, forward, lateral, yaw rate, x, y, psi)."""
    rows = []
    for _ in range(steps):
        robot.actuate(command, world.dt_s)
        world.step()
        rows.append((robot.v_act_mps, robot.w_act_radps, *robot.body_velocity(), *robot.pose()))
    return np.array(rows)


def test_footprint_and_mass_follow_the_config():
    world = _open_world()
    robot = Robot(world.space, CFG.robot, 1.0, 2.0, math.pi / 2)
    assert robot.body.mass == pytest.approx(38.0)
    corners = robot.footprint_corners()
    assert np.ptp(corners[:, 0]) == pytest.approx(0.58)  # turned by 90 degrees
    assert np.ptp(corners[:, 1]) == pytest.approx(0.82)
    assert robot.grip_force_n == pytest.approx(0.8 * 38.0 * 9.81)


def test_velocity_and_acceleration_limits_hold():
    world = _open_world()
    robot = Robot(world.space, CFG.robot, 0.0, 0.0, 0.0)
    r = _drive(world, robot, Command(5.0, 5.0), 1000)  # far beyond v_max, w_max
    v_act, w_act, fwd, _lat, yaw = r[:, 0], r[:, 1], r[:, 2], r[:, 3], r[:, 4]
    assert v_act.max() <= CFG.robot.v_max_mps + 1e-12
    assert w_act.max() <= CFG.robot.w_max_radps + 1e-12
    assert v_act[-1] == pytest.approx(CFG.robot.v_max_mps, abs=1e-6)
    assert np.abs(np.diff(v_act)).max() <= CFG.robot.a_max_mps2 * DT + 1e-12
    assert np.abs(np.diff(w_act)).max() <= CFG.robot.alpha_max_radps2 * DT + 1e-12
    # The body itself never outruns the limits either.
    assert fwd.max() <= CFG.robot.v_max_mps + 1e-6
    assert np.abs(yaw).max() <= CFG.robot.w_max_radps + 1e-6
    r = _drive(world, robot, Command(-5.0, -5.0), 1000)
    assert r[:, 0].min() >= -CFG.robot.v_max_mps - 1e-12
    assert r[:, 1].min() >= -CFG.robot.w_max_radps - 1e-12


def test_first_order_actuator_lag():
    # Loose acceleration limits so that only the lag shapes the step response.
    cfg = with_value(with_value(CFG, "robot.a_max_mps2", 50.0), "robot.alpha_max_radps2", 100.0)
    world = _open_world(cfg)
    robot = Robot(world.space, cfg.robot, 0.0, 0.0, 0.0)
    tau = cfg.robot.actuator_tau_s
    r = _drive(world, robot, Command(1.0, 0.0), int(round(5 * tau / DT)))
    t = np.arange(1, len(r) + 1) * DT
    assert r[:, 0] == pytest.approx(1.0 - np.exp(-t / tau), abs=1e-9)
    # The body follows the actuator; only the first few steps ask for more than the
    # ground's grip (mu * g = 7.8 m/s^2 against 1 / tau = 10 m/s^2 at the step).
    assert np.all(r[:, 2] <= r[:, 0] + 1e-9)
    after = t >= 2 * tau
    assert r[after, 2] == pytest.approx(r[after, 0], abs=1e-3)


def _ideal_unicycle(v_act, w_act, x, y, psi):
    """Integrate the actuator velocities exactly as a kinematic unicycle (per step)."""
    out = []
    for v, w in zip(v_act, w_act):
        x += v * math.cos(psi) * DT
        y += v * math.sin(psi) * DT
        psi += w * DT
        out.append((x, y))
    return np.array(out)


@pytest.mark.parametrize("command", [Command(1.0, 0.0), Command(0.8, 0.4)])
def test_the_traction_drive_follows_the_command_within_centimetres(command):
    world = _open_world()
    robot = Robot(world.space, CFG.robot, 0.0, 0.0, 0.0)
    r = _drive(world, robot, command, 1600)  # 8 s
    ideal = _ideal_unicycle(r[:, 0], r[:, 1], 0.0, 0.0, 0.0)
    gap = np.hypot(r[:, 5] - ideal[:, 0], r[:, 6] - ideal[:, 1])
    assert gap.max() < 0.04
    # No side slip on good ground: the lateral speed left is v * w * dt, the heading
    # turning within one physics step.
    assert np.abs(r[:, 3]).max() <= command.v_mps * command.w_radps * DT + 1e-6
    if command.w_radps == 0.0:
        assert np.abs(r[:, 6]).max() < 1e-9  # a straight command gives a straight line


def test_a_side_push_slides_the_robot_only_above_its_grip():
    world = _open_world()
    robot = Robot(world.space, CFG.robot, 0.0, 0.0, 0.0)
    grip = robot.grip_force_n
    for _ in range(100):
        robot.apply_lateral_force(0.8 * grip)
        robot.actuate(Command(0.0, 0.0), DT)
        world.step()
    assert abs(robot.pose()[1]) < 1e-9  # the tyres hold
    robot.set_adhesion(0.3)  # a slippery patch: the same push now slides it
    for _ in range(100):
        robot.apply_lateral_force(0.8 * grip)
        robot.actuate(Command(0.0, 0.0), DT)
        world.step()
    assert robot.pose()[1] > 0.05
