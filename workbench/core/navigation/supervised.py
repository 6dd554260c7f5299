"""What every stack here shares: a global planner, the Fig. 4 supervisor, a controller, the collision monitor.

:class:`SupervisedNavigator` implements the Navigator protocol
(``workbench.core.navigation.navigator``) up to the two choices its subclasses make:
what the controller follows (``_follow``: TrackingNavigator the supervisor's reference,
DwaNavigator the DWA's rollout along the supervisor's path) and what runs after the
supervisor in a planning period (``_plan_locally``)::

    nav = TrackingNavigator(method_spec("ipc"), config, seed=[0, 1])
    nav.reset(0.0, sensed, fields, movers, goal_xy)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from workbench.config import Config, with_value
from workbench.core.control.registry import controller_entry, make_controller
from workbench.core.footprint import checker_for
from workbench.core.maps.fields import StaticFields, static_fields
from workbench.core.navigation.monitor import footprint_points, safe_command
from workbench.core.navigation.navigator import (
    FOUNDATION_SECTIONS,
    ControlTelemetry,
    MethodSpec,
    NavigatorReport,
    Rebuilt,
)
from workbench.core.navigation.supervisor import PlanFn, Supervisor, SupervisorOutput
from workbench.core.planning.local_planner import plan_local
from workbench.core.planning.pipeline import solve
from workbench.core.planning.planners import planner_entry
from workbench.core.planning.reachability import reachable
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState

# What every planning set-up here reads besides its planner's own sections (the robot's
# map fields, the risk, the supervisor's triggers and replans, smoothing, the eq. 11
# rollouts and the margins): a change there needs a new plan.
_SHARED_PLANNING_SECTIONS = frozenset({"map", "risk", "global_planner", "smoothing", "local_planner", "supervisor"})


def plan_fn_for(spec: MethodSpec) -> PlanFn:
    """``plan(problem, rng, config) -> PlanResult``: the method's planner through the shared
    pipeline (a smoothed, validated trajectory), on its wider inflation where it has one."""

    def plan(problem, rng, config):
        if spec.guide_inflation_m is not None:
            wide = with_value(config, "map.inflation_radius_m", max(spec.guide_inflation_m, config.map.inflation_radius_m))
            fields = static_fields(problem.fields.grid, wide)
            # A robot standing inside the wider margin (pushed there) plans on the shared one.
            # Like a costmap whose inflation beyond the robot's own radius is a soft cost:
            # the wider margin wherever the map leaves a way with it, else the shared one.
            if reachable(fields, problem.start_xy, problem.goal_xy):
                return solve(dataclasses.replace(problem, fields=fields), spec.planner, wide, rng)
        return solve(problem, spec.planner, config, rng)

    return plan


def changed_sections(old: Config, new: Config) -> frozenset[str]:
    """Names of the config sections that differ between ``old`` and ``new``."""
    return frozenset(f.name for f in dataclasses.fields(Config) if getattr(old, f.name) != getattr(new, f.name))


class SupervisedNavigator:
    """A global planner, the Fig. 4 supervisor and a controller behind the collision monitor."""

    def __init__(self, spec: MethodSpec, config: Config, seed, display: bool = False):
        self.spec = spec
        self.display = display  # False (headless): skip display-only work such as live rollouts
        self._seed = seed  # of the planners' random stream, restarted by every reset
        self.config = spec.config_for(config)
        self._plan_fn = plan_fn_for(spec)
        self._planning_sections = _SHARED_PLANNING_SECTIONS | set(planner_entry(spec.planner).sections)
        self._controller_sections = frozenset(controller_entry(spec.controller).sections)
        self._clear()

    def _clear(self) -> None:
        cfg, spec = self.config, self.spec
        self._supervisor = Supervisor(cfg, self._plan_fn, np.random.default_rng(self._seed),
                                      local_reconstruction=spec.local_reconstruction,
                                      local_plan_fn=plan_local if spec.local_reconstruction else None,
                                      mover_block_horizon_s=spec.mover_block_horizon_s, keep_margins=spec.keep_margins)
        self._controller = make_controller(spec.controller, cfg)
        self._ctrl_state = None
        self._outline = footprint_points(cfg)
        self._v_cap = math.inf  # yielding to a mover: the speed that still stops before the crossing
        self._last_telemetry: dict = {}
        self._events: list[tuple] = []
        self._reported = 0  # events handed out in reports so far
        self._adopted: list[Trajectory] = []  # error references since the last report
        self.reference: Trajectory | None = None
        self.plan = None
        self.local_plan = None
        self.planning_time_s = math.nan

    # --- read-only views ---------------------------------------------------------------
    @property
    def error_reference(self) -> Trajectory | None:
        return self.reference

    @property
    def plan_count(self) -> int:
        return self._supervisor.plan_count

    @property
    def events(self) -> tuple:
        """Every (t_s, kind, detail) since the last reset."""
        return tuple(self._events)

    # --- lifecycle -----------------------------------------------------------------------
    def reset(self, t_s: float, sensed: RobotState, fields: StaticFields, movers, goal_xy) -> NavigatorReport:
        """Forget everything and plan from the robot's pose to ``goal_xy``."""
        self._clear()
        self._take(self._supervisor.start(t_s, sensed, fields, movers, goal_xy))
        return self._report()

    def reconfigure(self, config: Config) -> Rebuilt:
        """Run with ``config`` from now on; what it changes decides what is rebuilt."""
        new = self.spec.config_for(config)
        changed = changed_sections(self.config, new)
        self.config = new
        self._supervisor.reconfigure(new)
        if changed & FOUNDATION_SECTIONS:
            return Rebuilt.RESET
        rebuilt = Rebuilt.NOTHING
        if changed & self._controller_sections:
            self._controller = make_controller(self.spec.controller, new)
            self._ctrl_state = self._controller.initial_state(self.reference) if self.reference is not None else None
            rebuilt |= Rebuilt.CONTROLLER
        if changed & self._planning_sections:
            rebuilt |= Rebuilt.PLANNER
        return rebuilt

    def replan(self, reason: str, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> NavigatorReport:
        """A new global plan from the robot's pose now."""
        self._take(self._supervisor.replan(t_s, sensed, fields, movers, reason))
        return self._report()

    # --- work ----------------------------------------------------------------------------
    def plan_step(self, t_s: float, sensed: RobotState, fields: StaticFields, movers,
                  stalled: bool = False) -> NavigatorReport:
        """One planning period: the supervisor, then a global replan if the host found the
        robot ``stalled`` (held by the collision monitor too long: the standard recovery),
        then the stack's local planning."""
        tel = self._last_telemetry
        out = self._supervisor.update(t_s, sensed, fields, movers, e_y=float(tel.get("e_y", 0.0) or 0.0),
                                      e_psi=float(tel.get("e_psi", 0.0) or 0.0))
        self._take(out)
        if stalled:
            self._take(self._supervisor.replan(t_s, sensed, fields, movers, "stalled"))
        self._plan_locally(t_s, sensed, fields, movers)
        return self._report(out.trigger)

    def step(self, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> tuple[Command, ControlTelemetry]:
        """One control period: the controller's command, capped while yielding, through the collision monitor."""
        following = self.reference is not None
        command = self._command(sensed)
        cap = self._v_cap
        if command.v_mps > cap:  # yielding to a mover
            command = Command(cap, command.w_radps)
        cfg = self.config
        command, stopped = safe_command(command, (sensed.x_m, sensed.y_m, sensed.psi_rad), fields, movers, cfg,
                                        self._outline, checker_for(fields.grid, cfg.robot, fields.clearance_m),
                                        max_travel_m=cap**2 / (2 * cfg.robot.a_max_mps2),
                                        robot_vw=(sensed.v_mps, sensed.w_radps))
        tel = self._ctrl_state.telemetry() if (self._ctrl_state is not None and following) else {}
        self._last_telemetry = tel
        return Command(float(command.v_mps), float(command.w_radps)), ControlTelemetry(tel, bool(stopped), following)

    # --- what the subclasses decide --------------------------------------------------------
    def _follow(self, reference: Trajectory) -> None:
        """The supervisor's current reference (not None), after every supervisor call."""
        raise NotImplementedError

    def _plan_locally(self, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> None:
        """Work after the supervisor in each planning period."""
        raise NotImplementedError

    def _command(self, sensed: RobotState) -> Command:
        """The command before the yield cap and the monitor: the controller on its reference."""
        if self.reference is not None and self._ctrl_state is not None:
            command, self._ctrl_state = self._controller.step(self._ctrl_state, sensed, self.reference)
            return command
        return Command(0.0, 0.0)

    # --- shared --------------------------------------------------------------------------
    def _set_reference(self, reference: Trajectory) -> None:
        if self._ctrl_state is None:
            self._ctrl_state = self._controller.initial_state(reference)
        self.reference = reference

    def _take(self, out: SupervisorOutput) -> None:
        """Adopt what the supervisor decided (events, yield cap, display data, its reference)."""
        self._events.extend(out.events)
        self._v_cap = out.v_cap_mps
        if out.plan is not None:
            self.plan = out.plan
            self.planning_time_s = out.planning_time_s
        if out.local is not None:
            self.local_plan = out.local
        if out.reference is not None:
            self._follow(out.reference)

    def _report(self, trigger=None) -> NavigatorReport:
        events = tuple(self._events[self._reported:])
        self._reported = len(self._events)
        adopted, self._adopted = tuple(self._adopted), []
        return NavigatorReport(events=events, trigger=trigger, error_references=adopted)
