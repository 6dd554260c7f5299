"""The collision monitor: the last check of every command before the plant."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config
from workbench.core.footprint import checker_for
from workbench.core.maps.fields import static_fields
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
