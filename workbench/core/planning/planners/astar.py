"""8-connected grid A* on the inflated grid, and its any-angle variant (shortest-length reference).

    result = plan_astar(problem, config, rng)        # optimal 8-connected cell path
    result = plan_theta_star(problem, config, rng)   # the same, pulled taut by line of sight

The 8-connected search runs as scipy's C Dijkstra on a sparse graph built with array
operations (no Python loop over cells). Dijkstra from the start returns exactly the path
A* with the (admissible, consistent) octile heuristic returns; on a 600 x 600 grid the C
search takes ~0.07 s where a Python heapq A* would take seconds. Diagonal moves are
allowed only when both orthogonal neighbours are free, so no step cuts an obstacle corner.

``plan_theta_star`` is the any-angle reference: the A* path reduced to its turning points,
then shortened by greedy line-of-sight shortcuts (from each kept vertex jump to the
farthest later vertex that is visible), densified and shortcut again until the length
stops improving. Every shortcut replaces a sub-path by a straight visible segment, so the
result is never longer than the A* path (triangle inequality) and stays collision-free.
"""

from __future__ import annotations

import time

import numpy as np

from workbench.core.geometry import densify, path_length_m
from workbench.core.planning.planners.base import PlanProblem, PlanResult, endpoint_problem
from workbench.core.planning.planners.cell_graph import cell_graph, distances, shortest_chain
from workbench.core.validity import ValidityChecker, validity_checker


def grid_distances(free: np.ndarray, resolution_m: float, cell_ixy) -> np.ndarray:
    """Shortest 8-connected distances (m) from one cell to all cells, reshaped (H, W); inf
    where unreachable (and on blocked cells)."""
    cg = cell_graph(np.where(free, 1.0, np.inf), resolution_m)
    out = np.full(free.shape, np.inf)
    out[cg.rows, cg.cols] = distances(cg, (int(cell_ixy[1]), int(cell_ixy[0])))
    return out


def turning_points(xy: np.ndarray) -> np.ndarray:
    """The polyline without its interior collinear vertices (same geometry, fewer points)."""
    if len(xy) <= 2:
        return xy
    d = np.diff(xy, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = (d[:-1] * d[1:]).sum(axis=1)
    keep = np.ones(len(xy), dtype=bool)
    keep[1:-1] = (np.abs(cross) > 1e-12) | (dot < 0)
    return xy[keep]


def grid_path(problem: PlanProblem) -> tuple[np.ndarray | None, str, dict]:
    """Optimal 8-connected path (N, 2) from start to goal on the inflated grid, or None."""
    fields = problem.fields
    reason = endpoint_problem(problem)
    if reason:
        return None, reason, {}
    grid = fields.grid
    s = grid.world_to_cell(problem.start_xy)
    g = grid.world_to_cell(problem.goal_xy)
    cg = cell_graph(np.where(fields.inflated, np.inf, 1.0), grid.resolution_m)
    between = shortest_chain(cg, (int(s[1]), int(s[0])), (int(g[1]), int(g[0])))
    if between is None:
        return None, "goal not reachable from start in the inflated grid", {}
    cells = np.vstack([[s[0], s[1]], between[:, ::-1], [g[0], g[1]]]) if (s != g).any() else np.array([s])
    xy = grid.cell_to_world(cells)
    # Exact endpoints: each lies in its own (free) cell, so the joining step stays free.
    xy[0] = problem.start_xy
    xy[-1] = problem.goal_xy
    if len(xy) == 1:
        xy = np.array([problem.start_xy, problem.goal_xy], dtype=float)
    steps = np.hypot(*np.diff(cells, axis=0).T)
    stats = {"grid_length_m": float(steps.sum() * grid.resolution_m), "cells_on_path": int(len(cells))}
    return turning_points(xy), "", stats


def plan_astar(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """Planner protocol: the optimal 8-connected path on the inflated grid."""
    t0 = time.perf_counter()
    xy, reason, stats = grid_path(problem)
    elapsed = time.perf_counter() - t0
    if xy is None:
        return PlanResult(False, np.zeros((0, 2)), elapsed, reason=reason, stats=stats)
    stats["path_length_m"] = path_length_m(xy)
    return PlanResult(True, xy, elapsed, stats=stats)


def _greedy_shortcut(free: ValidityChecker, xy: np.ndarray) -> np.ndarray:
    """From each kept vertex, jump to the farthest later vertex in line of sight."""
    out = [0]
    i, n = 0, len(xy)
    while i < n - 1:
        cand = np.arange(i + 1, n)
        ok = free.segments_free(np.broadcast_to(xy[i], (len(cand), 2)), xy[cand])
        # Vertex i+1 is always visible (it is the next vertex of a free polyline).
        ok[0] = True
        i = int(cand[np.flatnonzero(ok)[-1]])
        out.append(i)
    return xy[out]


def any_angle_shortcut(fields, xy: np.ndarray, max_rounds: int = 4) -> np.ndarray:
    """Line-of-sight shortening of a collision-free polyline; never longer than ``xy``."""
    free = validity_checker(fields)
    best = _greedy_shortcut(free, xy)
    spacing = 4.0 * fields.grid.resolution_m
    for _ in range(max_rounds):
        # Densified vertices let the next pass cut across the middle of long edges.
        cand = _greedy_shortcut(free, densify(best, spacing))
        cand = turning_points(cand)
        if path_length_m(cand) >= path_length_m(best) - 1e-6:
            break
        best = cand
    return best


def plan_theta_star(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """Planner protocol: any-angle reference (A* path pulled taut by line of sight)."""
    t0 = time.perf_counter()
    xy, reason, stats = grid_path(problem)
    if xy is None:
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=reason, stats=stats)
    astar_length = path_length_m(xy)
    taut = any_angle_shortcut(problem.fields, xy)
    elapsed = time.perf_counter() - t0
    stats.update(astar_length_m=astar_length, path_length_m=path_length_m(taut))
    return PlanResult(True, taut, elapsed, stats=stats)
