"""DWA-only navigation as a global planner: drive the eq. 11 local planner to the goal.

    result = plan_dwa(problem, config, rng)

How the paper's comparison runs DWA as a global method: there is no global search. A
kinematic unicycle starts at the start (facing the goal unless the problem gives a
heading), at rest, and every ``[dwa] period_s`` (0.05 s, Table 4) the local planner of
:mod:`workbench.core.planning.local_planner` picks (v, w) in the dynamic window with H toward the
goal and T along the straight guide start -> goal (the reference); the command is applied
exactly for one period. The executed positions are the path. The run ends with

- success: the robot centre within ``goal_tolerance_m`` of the goal (then the goal is
  appended when the last step to it is free);
- failure "stuck": the distance to the goal did not shrink by ``stuck_progress_m`` within
  ``stuck_window_s`` of sim time (DWA's local minima: a wall across the straight guide);
- failure at the sim-time cap ``max_sim_time_s`` (a count of periods; the wall-clock
  ``safety_time_limit_s`` is only a net).

Movers of the problem move at constant velocity during the run and are passed to the
local planner at their current positions. Deterministic (rng unused).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from workbench.core.geometry import path_length_m
from workbench.core.maps.fields import Mover
from workbench.core.planning.local_planner import plan_local, unicycle_rollouts
from workbench.core.planning.planners.base import PlanProblem, PlanResult, SafetyNet, endpoint_problem
from workbench.core.planning.planners.waypoints import sparse_waypoints
from workbench.core.validity import validity_checker

_WAYPOINT_SPACING_M = 0.5


def dwa_config(config):
    """The config with [local_planner] weights and safety distance replaced by [dwa]'s.

    DWA as a global method is judged by the benchmark's validity check (the inflated
    grid), so its safety distance defaults to the inflation radius plus a small margin
    rather than the 0.45 m the ipc local planner keeps while tracking a reference.
    """
    dc = config.dwa
    lp = dataclasses.replace(config.local_planner, a=dc.a, b=dc.b, c=dc.c, d=dc.d,
                             min_safety_m=config.map.inflation_radius_m + dc.safety_margin_m)
    return dataclasses.replace(config, local_planner=lp)


def plan_dwa(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """Planner protocol: the local planner driven from start to goal in a kinematic sim."""
    t0 = time.perf_counter()
    net = SafetyNet(config)
    dc = config.dwa
    gp = config.global_planner
    fields = problem.fields
    free = validity_checker(fields)
    reason = endpoint_problem(problem)
    if reason:
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=reason)
    start = np.asarray(problem.start_xy, dtype=float)
    goal = np.asarray(problem.goal_xy, dtype=float)
    config = dwa_config(config)
    guide = np.vstack([start, goal])
    if problem.start_heading_rad is not None:
        psi = float(problem.start_heading_rad)
    else:
        psi = math.atan2(goal[1] - start[1], goal[0] - start[0])
    pose = np.array([start[0], start[1], psi])
    v = w = 0.0
    track = [start.copy()]
    t_sim = 0.0
    best_dist = float(np.hypot(*(goal - start)))
    progress_t = 0.0
    steps = 0
    fallbacks = 0
    outcome = ""
    period = np.array([dc.period_s])
    while True:
        dist = float(np.hypot(*(goal - pose[:2])))
        if dist <= gp.goal_tolerance_m:
            outcome = "reached"
            break
        if dist < best_dist - dc.stuck_progress_m:
            best_dist, progress_t = dist, t_sim
        if t_sim - progress_t > dc.stuck_window_s:
            outcome = (f"stuck: no progress of {dc.stuck_progress_m:g} m in {dc.stuck_window_s:g} s "
                       f"({dist:.1f} m from the goal)")
            break
        if t_sim >= dc.max_sim_time_s:
            outcome = f"sim time cap of {dc.max_sim_time_s:g} s reached"
            break
        if net.tripped():
            outcome = f"{net.reason} ({dist:.1f} m from the goal)"
            break
        movers = tuple(Mover((m.position_xy[0] + m.velocity_xy[0] * t_sim, m.position_xy[1] + m.velocity_xy[1] * t_sim),
                             m.velocity_xy, m.radius_m) for m in problem.movers)
        lp = plan_local(pose, v, w, fields, config, target_xy=goal, reference_xy=guide, movers=movers,
                        dt_window_s=dc.period_s)
        fallbacks += lp.best < 0
        v, w = lp.command.v_mps, lp.command.w_radps
        pose = unicycle_rollouts(pose, np.array([v]), np.array([w]), period)[0, 0]
        t_sim += dc.period_s
        steps += 1
        track.append(pose[:2].copy())

    xy = np.array(track)
    stats = {"sim_time_s": t_sim, "steps": steps, "fallback_steps": int(fallbacks)}
    elapsed = time.perf_counter() - t0
    if outcome != "reached":
        return PlanResult(False, np.zeros((0, 2)), elapsed, reason=outcome, stats=stats)
    if not free.segments_free(xy[-1:], goal[None])[0]:
        return PlanResult(False, np.zeros((0, 2)), elapsed, reason="last step to the goal is blocked", stats=stats)
    dense = np.vstack([xy, goal])
    if not free.polyline_free(dense):
        return PlanResult(False, np.zeros((0, 2)), elapsed, reason="executed track crosses an inflated obstacle",
                          stats=stats)
    # One waypoint per half metre driven: the shared smoother wants corners, not a trace.
    xy = sparse_waypoints(free, dense, _WAYPOINT_SPACING_M)
    stats["path_length_m"] = path_length_m(xy)
    return PlanResult(True, xy, time.perf_counter() - t0, stats=stats)
