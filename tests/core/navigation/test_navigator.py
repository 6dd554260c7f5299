"""Navigators: every registered method builds, plans, commands, and says what a new config rebuilds."""

import numpy as np
import pytest
from small_maps import make_config

from workbench.config import with_value
from workbench.core.maps.fields import Mover, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.navigation.dwa_navigator import DwaNavigator
from workbench.core.navigation.navigator import ControlTelemetry, Rebuilt
from workbench.core.navigation.registry import make_navigator, method_names
from workbench.core.types import Command, RobotState

CFG = make_config()
GOAL = (7.0, 2.5)


def _fields():
    occ = np.zeros((50, 80), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


def _robot(t=0.0, x=1.0, v=0.0):
    return RobotState(t, x, 2.5, 0.0, v, 0.0)


@pytest.fixture(scope="module")
def fields():
    return _fields()


@pytest.mark.parametrize("name", method_names())
def test_every_method_plans_and_commands(name, fields):
    nav = make_navigator(name, CFG, seed=[0, 1])
    report = nav.reset(0.0, _robot(), fields, (), GOAL)
    assert nav.plan is not None and nav.plan.success, report.events
    assert nav.error_reference is not None and report.error_references == (nav.error_reference,)
    assert nav.plan_count == 1 and [e[1] for e in report.events] == ["replan_start", "replan_end"]
    report = nav.plan_step(0.05, _robot(0.05), fields, ())
    assert report.trigger is None and report.error_references == ()
    command, telemetry = nav.step(0.06, _robot(0.06), fields, ())
    assert isinstance(command, Command) and isinstance(telemetry, ControlTelemetry)
    assert telemetry.following and not telemetry.stopped
    assert command.v_mps >= 0.0 and (command.v_mps, command.w_radps) != (0.0, 0.0)  # moving off
    assert {"e_y", "e_psi"} <= set(telemetry.controller)


@pytest.mark.parametrize("name", method_names())
def test_the_collision_monitor_guards_every_stack(name, fields):
    nav = make_navigator(name, CFG, seed=[0, 1])
    nav.reset(0.0, _robot(), fields, (), GOAL)
    nav.plan_step(0.05, _robot(0.05), fields, ())
    in_front = (Mover((2.0, 2.5), (0.0, 0.0), 0.3),)  # sensed only now: the plan does not know it
    command, telemetry = nav.step(0.06, _robot(0.06, v=0.8), fields, in_front)
    assert telemetry.stopped and command.v_mps < 0.0  # backs away


def test_dwa_fixed_follows_a_rollout_and_measures_against_the_global_path(fields):
    nav = make_navigator("dwa-fixed", CFG, seed=[0, 1])
    assert isinstance(nav, DwaNavigator)
    nav.reset(0.0, _robot(), fields, (), GOAL)
    path = nav.error_reference
    assert nav.reference is None  # nothing to track before the DWA has chosen a rollout
    nav.plan_step(0.05, _robot(0.05), fields, ())
    assert nav.error_reference is path and nav.reference is not None and nav.reference is not path
    assert nav.local_plan is not None and nav.local_plan.best >= 0


def test_reconfigure_says_what_it_rebuilt(fields):
    nav = make_navigator("rrtstar-pid", CFG, seed=[0, 1])
    nav.reset(0.0, _robot(), fields, (), GOAL)
    cfg = CFG

    def change(path, value):
        nonlocal cfg
        cfg = with_value(cfg, path, value)
        return nav.reconfigure(cfg)

    assert nav.reconfigure(cfg) is Rebuilt.NOTHING
    assert change("pid.kp_y", 1.7) is Rebuilt.CONTROLLER  # its controller's section
    assert nav.config.pid.kp_y == 1.7 and nav.reference is not None  # the plan stays
    assert change("risk.lambda1", 2.0) is Rebuilt.PLANNER  # a planning section
    assert change("rrtstar.kdtree_batch", 32) is Rebuilt.PLANNER  # its planner's own section
    assert change("hybrid_astar.step_m", 0.5) is Rebuilt.NOTHING  # another planner's
    assert change("tracker.k_y", 1.1) is Rebuilt.NOTHING  # another controller's
    assert change("robot.v_max_mps", 1.0) is Rebuilt.RESET


def test_ipc_reconfigures_its_tracker_and_replans_for_its_planner(fields):
    nav = make_navigator("ipc", CFG, seed=[0, 1])
    nav.reset(0.0, _robot(), fields, (), GOAL)
    cfg = with_value(CFG, "tracker.k_v", 1.3)
    assert nav.reconfigure(cfg) is Rebuilt.CONTROLLER
    assert nav.reconfigure(with_value(cfg, "global_planner.eta", 0.5)) is Rebuilt.PLANNER
    plans = nav.plan_count
    report = nav.replan("eta changed", 0.1, _robot(0.1), fields, ())
    assert nav.plan_count == plans + 1 and report.events[0][2] == "global (eta changed)"


def test_a_reset_starts_the_same_run_again(fields):
    nav = make_navigator("ipc", CFG, seed=[3, 1])
    first = nav.reset(0.0, _robot(), fields, (), GOAL).error_references[0]
    nav.plan_step(0.05, _robot(0.05), fields, ())
    again = nav.reset(0.0, _robot(), fields, (), GOAL).error_references[0]
    assert np.array_equal(first.as_array(), again.as_array())
    assert len(nav.events) == 2
