"""The one pipeline every planner goes through: plan -> smooth -> validate -> measure.

    result = solve(problem, "ipc", config, np.random.default_rng(0))
    result.success, result.trajectory, result.stats["path_length_m"]

Every planner's waypoints are smoothed by the same cubic B-spline
(:func:`workbench.core.planning.smoothing.smooth_path`), validated the same way and measured by
the same functions (:mod:`workbench.core.planning.metrics`), so a benchmark compares
planners, not post-processing. ``planning_time_s`` is the wall clock from the request to
the validated trajectory. Success means: the planner found waypoints, the smoothed
trajectory starts at the start, ends at the goal, stays off the inflated grid, the
robot's oriented footprint (python-fcl) touches no real obstacle along it. Counts bound
every stage's work (nodes, iterations, repair rounds), so success never depends on how
busy the machine is; ``global_planner.safety_time_limit_s`` is a wall-clock net far above
them that the planners check. A planner registered with ``footprint_lattice`` (ipc) whose
every route fails the smoothing stage gets the robot's own pose-lattice route
(:mod:`workbench.core.planning.lattice`) before its failure stands; and where its guide
kept a longer route because the shortest failed the footprint tests, the lattice's route
replaces the plan when it is shorter by more than ``global_planner.detour_budget``.

Planners that grow a tree (ipc, rrtstar) report it while they search: ``progress(edges)``
gets the (E, 2, 2) tree so far about every 20 ms of search. A caller that reaches
``solve`` only through other code (the closed loop plans through its supervisor) sets
the callback for everything planned in its thread instead::

    with tree_progress(show_tree):
        episode.tick()
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from contextlib import contextmanager
from contextvars import ContextVar
from functools import cache

import numpy as np

from workbench.core.footprint import spot_cells
from workbench.core.geometry import path_length_m
from workbench.core.planning.braking import brake_safe
from workbench.core.planning.lattice import lattice_route
from workbench.core.planning.metrics import curvature_change_rate, min_clearance_m
from workbench.core.planning.planners import planner_entry
from workbench.core.planning.planners.base import PlanProblem, PlanResult
from workbench.core.planning.planners.guides import SHORTER_UNDRIVABLE
from workbench.core.planning.reachability import reachable
from workbench.core.planning.smoothing_stage import filleted, smoothed
from workbench.core.planning.stages import StageClock
from workbench.core.trajectory import Trajectory

# ``stats.smoothing`` of a trajectory that is the footprint lattice's route, arc-rounded.
LATTICE_CURVE = "arc fillets (footprint lattice)"

# The progress callback of the plans solved in this context (a thread has its own).
_TREE_PROGRESS: ContextVar = ContextVar("tree_progress", default=None)


@contextmanager
def tree_progress(callback):
    """Within the block, every tree planner that ``solve`` runs in this thread reports its
    tree to ``callback(edges)`` (an explicit ``progress`` argument wins)."""
    token = _TREE_PROGRESS.set(callback)
    try:
        yield
    finally:
        _TREE_PROGRESS.reset(token)


@cache
def _reports_progress(planner) -> bool:
    return "progress" in inspect.signature(planner).parameters


def rerouted(problem: PlanProblem, original: PlanProblem, where: np.ndarray, config) -> PlanProblem | None:
    """``problem`` with the disc the robot's footprint sweeps around ``where`` blocked, so that
    the planner routes around a spot no curve of the smoothing stage could pass (None
    when the spot is next to the start or goal, which must stay free).

    The cells are blocked for planning only: the trajectory is still validated against
    the original map, so this can cost a detour, never validity."""
    cells = spot_cells(problem.fields, where, [original.start_xy, original.goal_xy], config)
    if cells is None:
        return None
    rows, cols = cells
    grid = problem.fields.grid
    blocked = grid.with_cells(rows, cols, True)
    return dataclasses.replace(problem, fields=problem.fields.updated(blocked, rows, cols, config))


def footprint_lattice_curve(problem: PlanProblem, config) -> tuple[Trajectory | None, np.ndarray | None, str]:
    """(trajectory, route, '') of the robot's own lattice route with arc-rounded corners,
    or (None, None, why not) when the lattice has no route or its curve does not validate."""
    route = lattice_route(problem.fields, problem.start_xy, problem.goal_xy, config.robot)
    if route is None:
        return None, None, "the footprint lattice has no route either"
    arcs, why_not = filleted(route, problem, config)
    if arcs is None:
        return None, None, f"the footprint lattice's route fails too: {why_not}"
    return arcs, route, ""


def measure(traj: Trajectory, problem: PlanProblem) -> dict:
    """The paper's 4.1 path metrics of a trajectory (see plan_metrics for definitions)."""
    return {
        "path_length_m": path_length_m(traj.xy),
        "min_clearance_m": min_clearance_m(traj.xy, problem.fields),
        "curvature_change_rate": curvature_change_rate(traj),
        "duration_s": traj.duration_s,
        "max_abs_kappa_1pm": float(np.max(np.abs(traj.kappa_1pm))),
    }


def solve(problem: PlanProblem, planner_name: str, config, rng: np.random.Generator, progress=None) -> PlanResult:
    """Run planner ``planner_name`` on ``problem``; smooth, validate and measure its path.

    Returns a PlanResult whose ``trajectory`` is the smoothed reference (also on a
    validation failure, for display), whose ``stats`` hold the planner's own statistics
    plus ``path_length_m``, ``min_clearance_m``, ``curvature_change_rate`` and
    ``planner_time_s``, and whose ``planning_time_s`` covers the whole pipeline.
    ``progress(edges)`` sees the tree of a tree planner while it searches (the other
    planners ignore it).
    """
    t0 = time.perf_counter()
    entry = planner_entry(planner_name)
    planner = entry.plan
    progress = progress if progress is not None else _TREE_PROGRESS.get()
    clock = StageClock()
    attempt, reason = problem, ""
    gp = config.global_planner
    # A randomized planner's first failure may be its path's, not the spot's (a kink the
    # tree happened to put beside a corner, where another path through the same passage
    # clears): before the first spot is blocked it searches the same map once more, and
    # its draws (the generator has moved on) give another path. If that one fails too, the
    # first failure's spot is blocked as it would have been. The work stays bounded by
    # counts: ``reroute_attempts`` blocked spots plus this one search.
    redraw = entry.randomized and gp.reroute_attempts > 0
    first_spot = None
    blocked = 0
    for reroutes in range(gp.reroute_attempts + 1 + int(redraw)):
        if progress is not None and _reports_progress(planner):
            raw = planner(attempt, config, rng, progress=progress)
        else:
            raw = planner(attempt, config, rng)
        stats = dict(raw.stats)
        stats["planner_time_s"] = raw.planning_time_s
        # The planner's own stages if it reports them, else the planner as one stage.
        clock.add(stats.pop("stage_times_s", None) or {"planner": raw.planning_time_s})
        stats.update(stage_times_s=clock.times, reroutes=reroutes)
        if not raw.success or len(raw.path_xy) == 0:
            why = raw.reason or "planner returned no path"
            return dataclasses.replace(raw, success=False, planning_time_s=time.perf_counter() - t0, stats=stats,
                                       reason=f"{reason}; no route around it: {why}" if reroutes else why)
        traj, reason, stats["smoothing"], where = smoothed(raw.path_xy, attempt, config, clock)
        if not reason or where is None or blocked == gp.reroute_attempts:
            break
        if redraw:
            redraw, first_spot = False, where
            clock.lap("reroute")
            continue
        if first_spot is not None:
            where, first_spot = first_spot, None
        blocked += 1
        around = rerouted(attempt, problem, where, config)
        # Where the spot is the only way on (or next to start or goal), blocking it would
        # lose the route: a randomized planner searches the same map again instead; for a
        # deterministic one, which would give the same path, the failure stands.
        if around is not None and reachable(around.fields, problem.start_xy, problem.goal_xy):
            attempt = around
        elif not entry.randomized:
            break
        clock.lap("reroute")
    path_xy = np.asarray(raw.path_xy, dtype=float)
    if reason and entry.footprint_lattice:
        arcs, route, why_not = footprint_lattice_curve(problem, config)
        if arcs is None:
            reason = f"{reason}; {why_not}"
        else:
            traj, path_xy, reason, stats["smoothing"] = arcs, route, "", LATTICE_CURVE
        clock.lap("lattice")
    elif entry.footprint_lattice and stats.get("guide_route") == SHORTER_UNDRIVABLE:
        # The guide's footprint tests judge one route at a time, each curve or polyline
        # whole; a route shorter by more than the detour budget that both rejected may
        # still be drivable, and the rectangle's own search says whether it is.
        arcs, route, _ = footprint_lattice_curve(problem, config)
        if arcs is not None and gp.detour_budget * path_length_m(arcs.xy) < path_length_m(traj.xy):
            traj, path_xy, stats["smoothing"] = arcs, route, LATTICE_CURVE
        clock.lap("lattice")
    traj = brake_safe(traj, problem.fields, config)
    clock.lap("braking")
    elapsed = time.perf_counter() - t0
    stats.update(measure(traj, problem))
    return PlanResult(
        success=not reason,
        path_xy=path_xy,
        planning_time_s=elapsed,
        reason=reason,
        tree_edges=raw.tree_edges,
        trajectory=traj,
        stats=stats,
    )
