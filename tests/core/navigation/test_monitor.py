"""The collision monitor: the last check of every command before the plant."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config
from workbench.core.footprint import checker_for
from workbench.core.maps.fields import Mover, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.navigation.monitor import actuated_rollout, safe_command
from workbench.core.safety import command_hold_s, wall_margin_m
from workbench.core.types import Command

CFG = Config()
WALL_X_M = 3.0


def _walled_fields():
    occ = np.zeros((50, 100), bool)
    occ[:, int(WALL_X_M / 0.1):] = True  # a wall whose surface is at x = 3.0
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


FIELDS = _walled_fields()


def _fields(occupied=None):
    occ = np.zeros((50, 100), bool) if occupied is None else occupied
    return static_fields(OccupancyGrid(occ, 0.1), CFG)
CHECKER = checker_for(FIELDS.grid, CFG.robot, FIELDS.clearance_m)


def _gap_along(command: Command, pose, robot_vw) -> float:
    """Smallest footprint-to-wall gap while the command acts for one hold and the robot then brakes."""
    horizon = 3.0
    xs, ys, ps, _ = actuated_rollout(pose, robot_vw, np.array([[command.v_mps, command.w_radps]]),
                                     np.array([command_hold_s(CFG)]), horizon, CFG)
    return CHECKER.min_distance(np.column_stack([xs[0], ys[0]]), ps[0])


def test_a_command_into_open_space_passes_unchanged():
    cmd, held = safe_command(Command(0.8, 0.3), (1.0, 2.5, math.pi), FIELDS, (), CFG, checker=CHECKER,
                             robot_vw=(0.8, 0.3))
    assert not held and (cmd.v_mps, cmd.w_radps) == (0.8, 0.3)


@settings(max_examples=40, deadline=None)
@given(gap_m=st.floats(0.05, 2.0), heading=st.floats(-math.pi, math.pi), v=st.floats(0.0, 1.2),
       w=st.floats(-1.5, 1.5), moving=st.booleans())
def test_the_command_it_lets_through_keeps_the_wall_margin(gap_m, heading, v, w, moving):
    # The monitor's contract: after its command acts for one period and the robot brakes,
    # the footprint is no closer to the wall than the margin, or than it is now if it is
    # closer already (so a robot in a tight spot can still get out).
    x = WALL_X_M - 0.5 * math.hypot(CFG.robot.length_m, CFG.robot.width_m) - gap_m
    pose = (x, 2.5, heading)
    robot_vw = (v, w) if moving else (0.0, 0.0)
    now = CHECKER.min_distance(np.array([[x, 2.5]]), np.array([heading]))
    cmd, _ = safe_command(Command(v, w), pose, FIELDS, (), CFG, checker=CHECKER, robot_vw=robot_vw)
    braking_only = _gap_along(Command(0.0, 0.0), pose, robot_vw)
    # What no command can change (the robot's own momentum) is not the monitor's to keep.
    floor = min(now, wall_margin_m(CFG), braking_only)
    assert _gap_along(cmd, pose, robot_vw) >= floor - 0.01


def test_collision_monitor_stops_before_a_wall_and_lets_the_robot_go_elsewhere():
    occ = np.zeros((50, 100), bool)
    occ[:, 30:] = True  # wall at x = 3.0
    fields = _fields(occ)
    cmd, held = safe_command(Command(1.0, 0.0), (2.3, 2.5, 0.0), fields, (), CFG)
    assert held and cmd.v_mps == 0.0
    cmd, held = safe_command(Command(1.0, 0.0), (2.3, 2.5, math.pi), fields, (), CFG)
    assert not held and cmd.v_mps == 1.0


def test_collision_monitor_predicts_the_actuator_lag_of_a_robot_at_rest():
    # From rest, (0.4, -1.5) does not curve at once: the turn rate builds up at
    # alpha_max, slower than the speed, so the robot first drives nearly straight.
    xs, ys, ps, t = actuated_rollout((0.0, 0.0, 0.0), (0.0, 0.0), np.array([[0.4, -1.5]]), np.array([1.0]), 0.3, CFG)
    assert abs(ps[0, -1]) < 0.5 * 1.5 * t[-1]  # under half the turn of an instant command
    assert xs[0, -1] > 0.03 and abs(ys[0, -1]) < 0.01
    # Braking from 1.2 m/s covers about v^2 / (2 a) (plus the reaction), not less.
    xs, _, _, _ = actuated_rollout((0.0, 0.0, 0.0), (1.2, 0.0), np.array([[1.2, 0.0]]), np.array([0.0]), 2.0, CFG)
    assert xs[0, -1] >= 0.95 * 1.2**2 / (2 * CFG.robot.a_max_mps2)
    # Driving at 0.4 m/s at a wall 3 cm ahead: the command is held.
    occ = np.zeros((50, 100), bool)
    occ[:, 30:] = True  # wall surface at x = 3.0
    x = 3.0 - 0.5 * CFG.robot.length_m - 0.03
    cmd, held = safe_command(Command(0.4, 0.0), (x, 2.5, 0.0), _fields(occ), (), CFG, robot_vw=(0.4, 0.0))
    assert held and cmd.v_mps == 0.0


def test_collision_monitor_moves_a_stopped_robot_out_of_a_movers_way():
    # A mover comes straight at a standing robot from behind: standing still is a
    # collision; driving on away from it keeps the wider gap.
    behind = Mover((2.0 - 0.5 * CFG.robot.length_m - 0.3 - 0.5, 2.5), (0.8, 0.0), 0.3)
    cmd, held = safe_command(Command(0.0, 0.0), (2.0, 2.5, 0.0), _fields(), (behind,), CFG, robot_vw=(0.0, 0.0))
    assert held and cmd.v_mps > 0.0
    # The same mover moving away: nothing to do.
    away = Mover(behind.position_xy, (-0.8, 0.0), 0.3)
    cmd, held = safe_command(Command(0.0, 0.0), (2.0, 2.5, 0.0), _fields(), (away,), CFG, robot_vw=(0.0, 0.0))
    assert not held and cmd.v_mps == 0.0


def test_collision_monitor_stops_for_a_crossing_mover_rather_than_backing_away():
    crossing = Mover((4.2, 0.6), (0.0, 0.8), 0.3)  # walks across 1.4 m ahead of the robot's front
    cmd, held = safe_command(Command(1.0, 0.0), (2.0, 2.5, 0.0), _fields(), (crossing,), CFG, robot_vw=(1.0, 0.0))
    assert held and cmd.v_mps == 0.0
