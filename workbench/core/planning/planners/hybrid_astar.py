"""Hybrid A* (Dolgov, Thrun, Montemerlo, Diebel 2010) on the inflated grid: the kinematic baseline.

    result = plan_hybrid_astar(problem, config, rng)

- States are continuous poses (x, y, psi); the closed set is a lattice of
  ``cell_m`` x ``cell_m`` x (2 pi / heading_bins) cells, one pose kept per cell.
- Motion primitives: forward arcs of length ``step_m`` at curvatures evenly spaced in
  [-1/r, 1/r] (default 5 levels: full and half left, straight, half and full right;
  3 is Dolgov's left/straight/right) with r = v_max / w_max, the unicycle's minimum
  turning radius. 5 levels were both faster and shorter than 3 on 25% maps (measured
  on 5 maps: median 0.16 s vs 0.66 s). No reverse: the analytic expansion is Dubins.
  All primitives of a node are checked in one look-up of their samples (half a cell apart).
- Heuristic: max of (a) the holonomic-with-obstacles distance, an 8-connected Dijkstra
  from the goal cell over the inflated grid (scipy csgraph, graph built with array
  operations), and (b) the non-holonomic-without-obstacles distance to the goal point
  with free final heading, in closed form: the shorter of "turn left / right at radius r
  until facing the goal, then straight" (exact when the goal lies outside both turning
  circles; the Euclidean distance, a lower bound, inside them).
- Analytic expansion: every ``1 + h / analytic_every_m`` expansions the search tries a
  Dubins path from the node to the goal, over ``goal_headings`` candidate final headings
  (the problem leaves the goal heading free); the three shortest are collision-checked
  in one look-up and the first free one ends the search. Within ``goal_tolerance_m +
  2 step_m`` of the goal every expansion tries a shot; the path always ends with one, so
  it never turns sharper than radius r (no straight hop from a nearby node).
- Validity (Dolgov et al. check the vehicle's footprint): with ``footprint_aware``
  (default) every sample pose keeps the robot's rectangle, oriented along its heading, off
  the real obstacles (:class:`~workbench.core.validity.ValidityChecker` with the robot: the
  shape the shared validation checks) besides the centre's inflated-grid check.
- Start heading: the problem's, or, when free, ``start_headings`` headings seeded at cost 0
  (the robot can turn on the spot before it leaves).
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from workbench.core.geometry import path_length_m
from workbench.core.planning.dubins import WORDS, DubinsPath, advance, word_segments
from workbench.core.planning.planners.astar import grid_distances
from workbench.core.planning.planners.base import PlanProblem, PlanResult, SafetyNet, endpoint_problem
from workbench.core.planning.planners.waypoints import sparse_waypoints
from workbench.core.validity import validity_checker

TWO_PI = 2.0 * math.pi


def turn_then_straight_m(poses: np.ndarray, goal_xy, radius_m: float) -> np.ndarray:
    """Length of the shortest curvature-bounded path from poses (N, 3) to a point, free heading.

    Shorter of left and right "arc then tangent line"; where the goal lies inside a
    turning circle that option is replaced by the Euclidean distance (a lower bound).
    """
    dx = goal_xy[0] - poses[:, 0]
    dy = goal_xy[1] - poses[:, 1]
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    gx = c * dx + s * dy  # goal in the robot frame
    gy = -s * dx + c * dy
    euclid = np.hypot(gx, gy)
    # Row 0: left circle centre (0, r); row 1: right turns mirrored onto left ones.
    ly = np.stack([gy - radius_m, -gy - radius_m])
    dc = np.hypot(gx, ly)
    tangent = np.sqrt(np.maximum(dc * dc - radius_m * radius_m, 0.0))
    alpha = np.arccos(np.minimum(radius_m / np.maximum(dc, 1e-12), 1.0))
    phi = np.mod(np.arctan2(ly, gx) - alpha + 0.5 * math.pi, TWO_PI)
    length = np.where(dc >= radius_m, radius_m * phi + tangent, euclid)
    return length.min(axis=0)


class _Primitives:
    """Forward arcs in the robot frame: end offsets, samples for collision checks, costs."""

    def __init__(self, radius_m: float, step_m: float, levels: int, spacing_m: float, turn_penalty: float):
        self.turns = np.linspace(-1.0, 1.0, levels)  # curvature as a fraction of 1/r
        n = max(int(math.ceil(step_m / spacing_m)), 1) + 1
        s = np.linspace(0.0, step_m, n)[1:]  # the start pose is already known to be free
        local = []
        for t in self.turns:
            if abs(t) < 1e-12:
                local.append(advance((0.0, 0.0, 0.0), 0.0, s, radius_m))
            else:
                local.append(advance((0.0, 0.0, 0.0), float(np.sign(t)), s, radius_m / abs(t)))
        self.samples = np.stack(local)  # (K, n-1, 3) local poses; last one is the end pose
        self.end = self.samples[:, -1, :]
        self.cost = step_m * (1.0 + turn_penalty * np.abs(self.turns))


def _to_world(pose: np.ndarray, local: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    out = np.empty_like(local)
    out[..., 0] = pose[0] + c * local[..., 0] - s * local[..., 1]
    out[..., 1] = pose[1] + s * local[..., 0] + c * local[..., 1]
    out[..., 2] = pose[2] + local[..., 2]
    return out


def _dubins_shot(valid_poses, pose, goal_xy, radius_m: float, headings: np.ndarray, spacing_m: float):
    """The shortest collision-free Dubins path to the goal among candidate final headings, or None."""
    goals = np.column_stack([np.full(len(headings), goal_xy[0]), np.full(len(headings), goal_xy[1]), headings])
    segs = word_segments(np.asarray(pose)[None, :], goals, radius_m)  # (H, 6, 3)
    totals = segs.sum(axis=-1)
    totals = np.where(np.isnan(totals), np.inf, totals)
    flat = np.argsort(totals, axis=None)[:3]
    paths = []
    for k in flat:
        h, w = np.unravel_index(k, totals.shape)
        if not np.isfinite(totals[h, w]):
            break
        paths.append(DubinsPath(tuple(pose), WORDS[w], tuple(float(v) * radius_m for v in segs[h, w]), radius_m))
    if not paths:
        return None
    samples = [p.sample(spacing_m) for p in paths]
    counts = np.array([len(x) for x in samples])
    ok = valid_poses(np.concatenate(samples))
    offsets = np.cumsum(counts) - counts
    blocked = np.add.reduceat((~ok).astype(np.int64), offsets)
    for p, b in zip(paths, blocked):
        if b == 0:
            return p
    return None


def plan_hybrid_astar(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """Planner protocol: Hybrid A* with Dubins analytic expansion (deterministic; rng unused)."""
    t0 = time.perf_counter()
    cfg = config.hybrid_astar
    net = SafetyNet(config)
    fields = problem.fields
    grid = fields.grid
    free = validity_checker(fields, config.robot if cfg.footprint_aware else None)

    def valid_poses(xyp: np.ndarray) -> np.ndarray:
        """(...) bool for poses (..., 3): the oriented rectangle (or the centre only)."""
        return free.poses_free(xyp[..., :2], xyp[..., 2])

    def fail(reason, **stats):
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=reason, stats=stats)

    reason = endpoint_problem(problem)
    if reason:
        return fail(reason)
    radius_m = config.robot.v_max_mps / config.robot.w_max_radps
    goal = np.asarray(problem.goal_xy, dtype=float)
    start = np.asarray(problem.start_xy, dtype=float)

    # (a) holonomic-with-obstacles heuristic: grid distances from the goal cell.
    h_grid = grid_distances(~fields.inflated, grid.resolution_m, grid.world_to_cell(goal))
    s_cell = grid.world_to_cell(start)
    if not np.isfinite(h_grid[s_cell[1], s_cell[0]]):
        return fail("goal not reachable from start in the inflated grid")
    h_flat = h_grid.ravel()
    ox, oy = grid.origin_xy
    res = grid.resolution_m

    def heuristic(poses: np.ndarray) -> np.ndarray:
        # Poses passed here are valid, hence on the map: no clipping needed.
        ix = ((poses[:, 0] - ox) / res).astype(np.int64)
        iy = ((poses[:, 1] - oy) / res).astype(np.int64)
        return np.maximum(h_flat[iy * grid.width + ix], turn_then_straight_m(poses, goal, radius_m))

    # Search lattice (closed set) over the map.
    nx = max(int(math.ceil(grid.width * res / cfg.cell_m)), 1)
    ny = max(int(math.ceil(grid.height * res / cfg.cell_m)), 1)
    nh = cfg.heading_bins

    def keys(poses: np.ndarray) -> np.ndarray:
        # Valid poses are on the map, so the cell indices are in range; psi is in [0, 2 pi).
        cx = np.minimum(((poses[:, 0] - ox) / cfg.cell_m).astype(np.int64), nx - 1)
        cy = np.minimum(((poses[:, 1] - oy) / cfg.cell_m).astype(np.int64), ny - 1)
        ch = np.rint(poses[:, 2] * (nh / TWO_PI)).astype(np.int64) % nh
        return (cy * nx + cx) * nh + ch

    prims = _Primitives(radius_m, cfg.step_m, cfg.curvature_levels, free.spacing_m, cfg.turn_penalty)
    # Check points of every primitive in the robot frame: the disc centres of the
    # footprint cover at each sample (or the sample itself), flattened per primitive.
    check = free.cover_centres(prims.samples[..., :2], prims.samples[..., 2]).reshape(len(prims.samples), -1, 2)
    check_x, check_y = check[..., 0], check[..., 1]
    # Expanded nodes are on the map, so no check point lies farther off it than a
    # primitive plus the footprint: the raster is read without a clip.
    clear = free.cover_raster(reach_m=cfg.step_m + float(np.abs(free.cover_offsets_m).max()) + res)

    closed = np.zeros(nx * ny * nh, dtype=bool)
    best_g = np.full(nx * ny * nh, np.inf)
    goal_headings = np.linspace(0.0, TWO_PI, cfg.goal_headings, endpoint=False)
    w_h = cfg.heuristic_weight
    tol = config.global_planner.goal_tolerance_m

    # Nodes: pose, parent, primitive index (-1 for roots).
    poses: list[np.ndarray] = []
    parents: list[int] = []
    prim_of: list[int] = []
    node_key: list[int] = []
    heap: list[tuple[float, float, int]] = []
    if problem.start_heading_rad is not None:
        start_psi = np.array([float(problem.start_heading_rad)])
    else:
        start_psi = np.linspace(0.0, TWO_PI, cfg.start_headings, endpoint=False)
    roots = np.column_stack([np.full(len(start_psi), start[0]), np.full(len(start_psi), start[1]), start_psi])
    roots[:, 2] = np.mod(roots[:, 2], TWO_PI)
    roots = roots[valid_poses(roots)]
    if len(roots) == 0:
        return fail("the robot footprint at the start touches an obstacle for every start heading")
    h0 = heuristic(roots)
    for pose, h, kk in zip(roots, h0, keys(roots)):
        node_key.append(int(kk))
        poses.append(pose)
        parents.append(-1)
        prim_of.append(-1)
        heapq.heappush(heap, (w_h * float(h), 0.0, len(poses) - 1))
    best_g[keys(roots)] = 0.0

    expansions = 0
    shot: DubinsPath | None = None
    end_node = -1
    edges: list[np.ndarray] = []
    reason = "open list exhausted"
    while heap:
        f, g, node = heapq.heappop(heap)
        pose = poses[node]
        key = node_key[node]
        if closed[key]:
            continue
        closed[key] = True
        expansions += 1
        if expansions > cfg.max_expansions:
            reason = f"expansion cap of {cfg.max_expansions} reached without reaching the goal"
            break
        if expansions % 64 == 0 and net.tripped():
            reason = net.reason
            break
        h_here = (f - g) / w_h
        # The path always ends with a Dubins shot (a straight hop from a nearby node could
        # turn sharper than the robot can); near the goal every expansion tries one.
        near_goal = math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= tol + 2.0 * cfg.step_m
        # A primitive can reach a free cell that the heuristic's 8-connected grid does not
        # join to the goal (it passes between cells the grid leaves unconnected): there
        # the heuristic is infinite, such nodes come off the queue last, and each tries
        # the shot, which may still get through.
        if near_goal or not math.isfinite(h_here):
            interval = 1
        else:
            interval = 1 + int(h_here / cfg.analytic_every_m)
        if expansions % interval == 0:
            shot = _dubins_shot(valid_poses, pose, goal, radius_m, goal_headings, free.spacing_m)
            if shot is not None:
                end_node = node
                break
        # All successors at once: rotate the precomputed check points of every primitive
        # into the world and read the validity raster once.
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        ok = clear.near(pose[0] + c * check_x - sn * check_y, pose[1] + sn * check_x + c * check_y).all(axis=1)
        if not ok.any():
            continue
        idx = np.flatnonzero(ok)
        ends = _to_world(pose, prims.end[idx])
        ends[:, 2] = np.mod(ends[:, 2], TWO_PI)
        k = keys(ends)
        g_new = g + prims.cost[idx]
        better = ~closed[k] & (g_new < best_g[k])
        if not better.any():
            continue
        idx, ends, k, g_new = idx[better], ends[better], k[better], g_new[better]
        best_g[k] = g_new
        h_new = heuristic(ends)
        for j in range(len(idx)):
            poses.append(ends[j])
            parents.append(node)
            prim_of.append(int(idx[j]))
            node_key.append(int(k[j]))
            heapq.heappush(heap, (float(g_new[j] + w_h * h_new[j]), float(g_new[j]), len(poses) - 1))
            edges.append(np.array([pose[:2], ends[j, :2]]))

    stats = {"expansions": expansions, "nodes": len(poses), "turning_radius_m": radius_m}
    tree = np.array(edges) if edges else np.zeros((0, 2, 2))
    if end_node < 0:
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=reason, tree_edges=tree, stats=stats)

    # Walk back, tracing every primitive and the Dubins shot densely, then keep one
    # waypoint per primitive length (chords that would cut an obstacle stay dense).
    chain = []
    n = end_node
    while n != -1:
        chain.append(n)
        n = parents[n]
    chain.reverse()
    pieces = [poses[chain[0]][None, :2]]
    for n in chain[1:]:
        pieces.append(_to_world(poses[parents[n]], prims.samples[prim_of[n]])[:, :2])
    pieces.append(shot.sample(free.spacing_m)[1:, :2])
    dense = np.vstack(pieces)
    dense[-1] = goal
    xy = sparse_waypoints(free, dense, cfg.step_m)
    stats.update(path_length_m=path_length_m(xy), dubins_word=shot.word)
    return PlanResult(True, xy, time.perf_counter() - t0, tree_edges=tree, stats=stats)
