"""RRT* (Karaman & Frazzoli 2011) with uniform sampling and length cost: the sampling baseline.

    result = plan_rrtstar(problem, config, rng)

The usual algorithm, with the ipc planner's limits from ``[global_planner]``:

- samples: the goal with probability ``goal_bias`` (0.18), otherwise uniform over the free
  space (a uniformly chosen free cell of the inflated grid, uniformly jittered inside
  the cell), i.e. the U(Omega_f) part of eq. 9 without the guided Gaussian;
- steer from the nearest node by at most ``step_m``; edge check against the inflated
  grid at half-cell spacing;
- choose-parent among the nodes within ``rewire_radius_m`` (all candidate edges
  checked in one look-up), then rewire those neighbours through the new node when
  that is shorter, propagating the cost change to their subtrees;
- at most ``max_nodes`` nodes; a node within ``goal_tolerance_m`` of the goal (with a
  free segment to it) is a solution. With ``[rrtstar] continue_after_solution`` (the
  default, RRT*'s anytime behaviour) the tree keeps growing and improving until the node
  cap, the iteration cap (``max_iterations``), or the ipc planner's convergence stop (no
  relative improvement of ``converge_tolerance`` for ``converge_iterations`` iterations,
  same parameters);
  otherwise it returns the first solution.

Edge validity: the inflated grid at half-cell samples, and with ``[rrtstar]
footprint_aware`` (default) also the robot's rectangle with its heading along the edge
(:class:`~workbench.core.validity.ValidityChecker` with the robot), because the shared
validation checks that footprint; a length-optimal tree otherwise hugs the inflation
boundary and fails there.

Nearest-neighbour and radius queries use a scipy cKDTree rebuilt every
``kdtree_batch`` nodes; the nodes added since the last rebuild are scanned with numpy.

``progress``, if given, is called about every ``PROGRESS_PERIOD_S`` of search with the
tree so far as a new (E, 2, 2) array of parent -> child edges (for a viewer).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial import cKDTree

from workbench.core.geometry import path_length_m
from workbench.core.planning.planners.base import PlanProblem, PlanResult, SafetyNet, endpoint_problem
from workbench.core.validity import validity_checker

PROGRESS_PERIOD_S = 0.02  # between progress reports (as the ipc planner's)


class _NodeIndex:
    """Nearest / radius queries over a growing point set: KD-tree plus a short linear tail."""

    def __init__(self, capacity: int, batch: int):
        self.xy = np.empty((capacity, 2))
        self.n = 0
        self.batch = batch
        self.tree: cKDTree | None = None
        self.indexed = 0  # nodes [0, indexed) are in the KD-tree

    def add(self, xy) -> int:
        self.xy[self.n] = xy
        self.n += 1
        if self.n - self.indexed >= self.batch:
            self.tree = cKDTree(self.xy[: self.n])
            self.indexed = self.n
        return self.n - 1

    def nearest(self, p: np.ndarray) -> int:
        best_i, best_d = -1, np.inf
        if self.tree is not None:
            best_d, best_i = self.tree.query(p)
        if self.n > self.indexed:
            tail = self.xy[self.indexed : self.n]
            d = np.hypot(tail[:, 0] - p[0], tail[:, 1] - p[1])
            j = int(np.argmin(d))
            if d[j] < best_d:
                best_i, best_d = self.indexed + j, d[j]
        return int(best_i)

    def within(self, p: np.ndarray, radius: float) -> np.ndarray:
        out = []
        if self.tree is not None:
            out.append(np.asarray(self.tree.query_ball_point(p, radius), dtype=np.int64))
        if self.n > self.indexed:
            tail = self.xy[self.indexed : self.n]
            d2 = (tail[:, 0] - p[0]) ** 2 + (tail[:, 1] - p[1]) ** 2
            out.append(self.indexed + np.flatnonzero(d2 <= radius * radius))
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


class _FreeSampler:
    """Uniform samples over the free cells of the inflated grid."""

    def __init__(self, fields, rng: np.random.Generator, chunk: int = 4096):
        grid = fields.grid
        self.cells = np.flatnonzero(~fields.inflated.ravel())
        self.width = grid.width
        self.res = grid.resolution_m
        self.origin = np.asarray(grid.origin_xy)
        self.rng = rng
        self.chunk = chunk
        self._buf = np.zeros((0, 2))
        self._k = 0

    def __call__(self) -> np.ndarray:
        if self._k >= len(self._buf):
            # Draw in chunks: one generator call per 4096 samples keeps the loop cheap.
            c = self.cells[self.rng.integers(0, len(self.cells), self.chunk)]
            jitter = self.rng.random((self.chunk, 2))
            ix, iy = c % self.width, c // self.width
            self._buf = self.origin + (np.column_stack([ix, iy]) + jitter) * self.res
            self._k = 0
        p = self._buf[self._k]
        self._k += 1
        return p


def _edges(index: _NodeIndex, parent: np.ndarray) -> np.ndarray:
    """(n-1, 2, 2) parent -> child segments of the tree."""
    n = index.n
    return np.stack([index.xy[parent[1:n]], index.xy[1:n]], axis=1) if n > 1 else np.zeros((0, 2, 2))


def plan_rrtstar(problem: PlanProblem, config, rng: np.random.Generator, progress=None) -> PlanResult:
    """Planner protocol: RRT* with uniform sampling over the free space and length cost;
    ``progress(edges)`` sees the growing tree."""
    t0 = time.perf_counter()
    gp = config.global_planner
    rc = config.rrtstar
    fields = problem.fields
    free = validity_checker(fields, config.robot if rc.footprint_aware else None)
    reason = endpoint_problem(problem)
    if reason:
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=reason)
    start = np.asarray(problem.start_xy, dtype=float)
    goal = np.asarray(problem.goal_xy, dtype=float)
    cap = int(gp.max_nodes)
    index = _NodeIndex(cap, rc.kdtree_batch)
    parent = np.full(cap, -1, dtype=np.int64)
    cost = np.zeros(cap)
    children: list[list[int]] = [[] for _ in range(cap)]
    index.add(start)
    sample_free = _FreeSampler(fields, rng)
    radius = gp.rewire_radius_m
    step = gp.step_m

    best_goal_node, best_cost = -1, np.inf
    goal_nodes: list[int] = []
    progress_cost, progress_it = np.inf, 0
    converge_its = int(getattr(gp, "converge_iterations", 10**9))
    converge_tol = float(getattr(gp, "converge_tolerance", 0.0))
    goal_gap: list[float] = []
    first_solution_s = None
    iterations = 0
    stop_reason = "node cap reached"
    next_report = time.perf_counter() + PROGRESS_PERIOD_S
    net = SafetyNet(config)
    while index.n < cap:
        if iterations >= gp.max_iterations:
            stop_reason = "iteration cap reached"
            break
        iterations += 1
        if iterations % 32 == 0:
            now = time.perf_counter()
            if net.tripped():
                return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=net.reason,
                                  tree_edges=_edges(index, parent), stats={"nodes": index.n, "iterations": iterations})
            if progress is not None and now >= next_report:
                progress(_edges(index, parent))
                next_report = time.perf_counter() + PROGRESS_PERIOD_S
        target = goal if rng.random() < gp.goal_bias else sample_free()
        near_i = index.nearest(target)
        p_near = index.xy[near_i]
        d = float(np.hypot(*(target - p_near)))
        if d < 1e-9:
            continue
        new = target if d <= step else p_near + (target - p_near) * (step / d)
        if not free.state_free(new[0], new[1]):  # cheap early reject before the neighbour query
            continue
        # Candidate parents: every node within the rewire radius, plus the nearest one.
        nbrs = index.within(new, radius)
        if near_i not in nbrs:
            nbrs = np.append(nbrs, near_i)
        dist = np.hypot(index.xy[nbrs, 0] - new[0], index.xy[nbrs, 1] - new[1])
        through = cost[nbrs] + dist
        order = np.argsort(through)
        nbrs, dist, through = nbrs[order], dist[order], through[order]
        ok = free.segments_free(index.xy[nbrs], new)
        if not ok.any():
            continue
        k = int(np.argmax(ok))  # cheapest collision-free parent
        par = int(nbrs[k])
        me = index.add(new)
        parent[me] = par
        cost[me] = through[k]
        children[par].append(me)
        # Rewire: neighbours that get cheaper through the new node (edges are symmetric, so
        # the free flags computed above apply to new -> neighbour as well).
        gain = cost[nbrs] - (cost[me] + dist)
        rewire = np.flatnonzero(ok & (gain > 1e-9) & (nbrs != par))
        for j in rewire:
            nb = int(nbrs[j])
            # Re-read the cost: an earlier rewire in this loop may have lowered it already.
            delta = cost[nb] - (cost[me] + dist[j])
            if delta <= 1e-9:
                continue
            old = int(parent[nb])
            children[old].remove(nb)
            parent[nb] = me
            children[me].append(nb)
            # Lower the whole subtree by the same amount.
            stack = [nb]
            while stack:
                q = stack.pop()
                cost[q] -= delta
                stack.extend(children[q])
        # Goal test on the new node; goal nodes' costs may drop by rewiring, so re-rank them.
        to_goal = float(np.hypot(*(new - goal)))
        if to_goal <= gp.goal_tolerance_m and free.segments_free(new[None], goal[None])[0]:
            goal_nodes.append(me)
            goal_gap.append(to_goal)
            if first_solution_s is None:
                first_solution_s = time.perf_counter() - t0
        if goal_nodes:
            totals = cost[goal_nodes] + np.asarray(goal_gap)
            j = int(np.argmin(totals))
            best_goal_node, best_cost = goal_nodes[j], float(totals[j])
            if not rc.continue_after_solution:
                stop_reason = "first solution"
                break
            # The ipc planner's anytime stop, with the same parameters: no relative
            # improvement of converge_tolerance for converge_iterations iterations.
            if best_cost < progress_cost * (1.0 - converge_tol):
                progress_cost, progress_it = best_cost, iterations
            elif iterations - progress_it >= converge_its:
                stop_reason = "converged"
                break

    n = index.n
    tree = _edges(index, parent)
    stats = {"nodes": n, "iterations": iterations, "stop": stop_reason,
             "first_solution_time_s": first_solution_s}
    if best_goal_node < 0:
        why = stop_reason if stop_reason != "first solution" else "no solution"
        return PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0,
                          reason=f"no path found ({why}, {n} nodes)", tree_edges=tree, stats=stats)
    chain = [best_goal_node]
    while parent[chain[-1]] >= 0:
        chain.append(int(parent[chain[-1]]))
    xy = index.xy[chain[::-1]]
    if np.hypot(*(xy[-1] - goal)) > 1e-9:
        xy = np.vstack([xy, goal])
    stats.update(path_length_m=path_length_m(xy), best_cost_m=float(best_cost))
    return PlanResult(True, xy, time.perf_counter() - t0, tree_edges=tree, stats=stats)
