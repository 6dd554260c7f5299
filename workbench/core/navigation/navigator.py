"""The Navigator protocol: one object per navigation stack, one lifecycle, two work methods.

Nav2's idea in small. A host (the episode) calls only these and never knows which stack
it runs (``workbench.core.navigation.registry`` builds one from a method name)::

    nav = make_navigator("ipc", config, seed=[0, 1])
    report = nav.reset(0.0, sensed, fields, movers, goal_xy)      # the first plan
    report = nav.plan_step(t_s, sensed, fields, movers)           # every planning period (20 Hz)
    command, telemetry = nav.step(t_s, sensed, fields, movers)    # every control period (50 Hz)
    rebuilt = nav.reconfigure(new_config)                         # Rebuilt.CONTROLLER, .PLANNER, .RESET
    report = nav.replan("user request", t_s, sensed, fields, movers)
    nav.plan, nav.reference, nav.error_reference, nav.local_plan  # read-only, for drawing

Two rates, two work methods, as Nav2 has a planner server and a controller server:
``plan_step`` is the planning period (supervisor triggers, local reconstruction, global
replans, a local planner's rollouts), ``step`` the control period (the controller, the
yield cap, the collision monitor). The rates do not align (a planning period is ten
5 ms physics steps, control runs on every fourth physics step counted on the global step
count), so the host calls ``plan_step`` at the start of each planning period and
``step`` whenever a control period starts.

Every call gets what the robot knows at that moment: its sensed state (noisy, late), its
map's fields and the movers within sensor range. A navigator never senses for itself:
the host owns the sensors and their random draws. ``step`` passes every command through
the collision monitor (``workbench.core.navigation.monitor.safe_command``), the robot's
safety layer, the same for every stack.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from workbench.config import Config, with_value
from workbench.core.control.tuned_configs import tuned_path, with_tuned
from workbench.core.maps.fields import StaticFields
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState

# The robot's shape and limits, the rates and the sensing delay: the plant and every piece
# of a stack (the monitor's outline and command hold, the controllers' periods) are built
# on them, so a change there means a reset.
FOUNDATION_SECTIONS = frozenset({"robot", "sim", "disturbance"})


class Rebuilt(enum.Flag):
    """What :meth:`Navigator.reconfigure` rebuilt for a new config."""

    NOTHING = 0
    CONTROLLER = enum.auto()  # the controller, with the new parameters; the plan stays
    PLANNER = enum.auto()  # planning takes the new config; a new plan is due: call replan()
    RESET = enum.auto()  # the change reaches what the whole stack is built on: call reset()


@dataclass(frozen=True, eq=False)
class NavigatorReport:
    """What one ``reset``, ``replan`` or ``plan_step`` did."""

    events: tuple = ()  # (t_s, kind, detail), in the order they happened
    trigger: object | None = None  # the supervisor's Trigger that holds this planning period; None: clear
    error_references: tuple[Trajectory, ...] = ()  # new references the tracking error is measured against, in order


@dataclass(frozen=True)
class ControlTelemetry:
    """What one ``step`` reports besides its command."""

    controller: dict  # the controller's telemetry (e_y, e_psi, gains, ...); {} while it follows nothing
    stopped: bool  # the collision monitor held the robot
    following: bool  # the controller has a reference to follow


class Navigator(Protocol):
    """See the module docstring."""

    config: Config  # what the stack runs with: the shared config, tuned gains, ablation switches
    plan: object | None  # the last global or windowed PlanResult (raw path, tree)
    local_plan: object | None  # the last eq. 11 LocalPlan (rollouts, scores, chosen)
    reference: Trajectory | None  # what the controller follows now
    planning_time_s: float

    @property
    def error_reference(self) -> Trajectory | None:
        """The reference the tracking error is measured against."""

    @property
    def plan_count(self) -> int: ...

    @property
    def events(self) -> tuple: ...

    def reset(self, t_s: float, sensed: RobotState, fields: StaticFields, movers, goal_xy) -> NavigatorReport: ...

    def reconfigure(self, config: Config) -> Rebuilt: ...

    def replan(self, reason: str, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> NavigatorReport: ...

    def plan_step(self, t_s: float, sensed: RobotState, fields: StaticFields, movers,
                  stalled: bool = False) -> NavigatorReport: ...

    def step(self, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> tuple[Command, ControlTelemetry]: ...


@dataclass(frozen=True)
class MethodSpec:
    """One navigation method: the stack that runs it and how that stack is set up."""

    name: str
    navigator: Callable[..., Navigator]  # (spec, config, seed, display=...) -> the stack
    planner: str  # a name of workbench.core.planning.planners.PLANNERS
    controller: str  # a name of workbench.core.control.registry.CONTROLLERS
    local_reconstruction: bool = False  # Fig. 4 local replans (True) or a global replan on every trigger
    mover_block_horizon_s: float = 0.0  # how much of a mover's prediction replans treat as obstacle
    # Plan on obstacles grown this much (None: the shared inflation). move_base's navfn runs
    # on an inflated costmap that keeps its path as far out as the local planner needs.
    guide_inflation_m: float | None = None
    # Move references toward the preferred clearance where the free space allows
    # (workbench.core.planning.margins): eq. 8's occupancy risk acting on the reference.
    keep_margins: bool = False
    switches: tuple[tuple[str, float], ...] = ()  # an ablation's config leaves, set over everything else
    ablation_of: str | None = None  # the method this one is an ablation of
    description: str = ""

    def config_for(self, config: Config) -> Config:
        """The config the method runs with: ``config``, its controller's PSO-tuned parameters
        (where the repository has them; every controller gets the same tuning effort) and
        its ablation's switches."""
        if tuned_path(self.controller).exists():
            config = with_tuned(config, self.controller)
        for path, value in self.switches:
            config = with_value(config, path, value)
        return config
