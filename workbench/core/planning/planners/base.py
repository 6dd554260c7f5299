"""The planning problem, the result, and the protocol every global planner follows.

Any planner runs on any problem (OMPL's split of problem, validity and planner):

    result = get_planner("ipc")(problem, config, rng)     # workbench.core.planning.planners
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from workbench.core.maps.fields import Mover, StaticFields
from workbench.core.validity import validity_checker


@dataclass(frozen=True, eq=False)
class PlanProblem:
    fields: StaticFields
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    start_heading_rad: float | None = None  # None: free (planners that need one face the goal)
    movers: tuple[Mover, ...] = ()
    # The fused risk Phi of eq. 8 on the grid; None means "compute from fields and movers".
    risk: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class PlanResult:
    success: bool
    path_xy: np.ndarray  # (N, 2) raw waypoints, start first, goal last; empty on failure
    planning_time_s: float
    reason: str = ""
    # (M, 2, 2) tree edges for display, parent -> child
    tree_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    trajectory: object | None = None  # workbench.core.trajectory.Trajectory when smoothed
    stats: dict = field(default_factory=dict)


class Planner(Protocol):
    def __call__(self, problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult: ...


def endpoint_problem(problem: PlanProblem) -> str:
    """A one-line reason when the problem's start or goal is unusable, else ''::

        reason = endpoint_problem(problem)   # "goal is off the map or inside an inflated obstacle"
    """
    ends = np.array([problem.start_xy, problem.goal_xy], dtype=float)
    if not np.all(np.isfinite(ends)):
        return "start or goal is not finite"
    ok = validity_checker(problem.fields).points_free(ends)
    if not ok[0]:
        return "start is off the map or inside an inflated obstacle"
    if not ok[1]:
        return "goal is off the map or inside an inflated obstacle"
    return ""


class SafetyNet:
    """The wall-clock safety net of one plan (``global_planner.safety_time_limit_s``).

    Counts (nodes, iterations, expansions, repair rounds) bound every planner's work, so
    a seed gives the same plan however busy the machine is. This limit sits far above
    what the counts allow and only catches what they did not foresee (a huge map, a
    starved process); reaching it is a failure that says so::

        net = SafetyNet(config)
        if net.tripped():
            return PlanResult(False, ..., reason=net.reason)
    """

    def __init__(self, config):
        self.limit_s = float(config.global_planner.safety_time_limit_s)
        self.t0 = time.perf_counter()

    def tripped(self) -> bool:
        return time.perf_counter() - self.t0 > self.limit_s

    @property
    def reason(self) -> str:
        return (f"safety time limit of {self.limit_s:g} s reached before the count bounds ended the search "
                "(global_planner.safety_time_limit_s)")
