"""The IPC global planner: RRT* with guided sampling (eq. 9) and the path cost of eq. 10.

    result = plan_guided_rrtstar(problem, config, rng)      # PlanResult with path, tree edges and stats

Sampling (eq. 9): p(x) = eta*N(mu_g, Sigma_g) + (1 - eta)*U(free), plus the goal with
probability ``goal_bias``. mu_g is a point of the guide path and Sigma_g =
guide_sigma_m^2 * I. The guide is the current best path once there is one; before
that it is the grid search of :mod:`guides` (a coarse shortest path on the cost
density, bounded in length). While following that guide, mu_g is drawn just ahead of
the furthest guide point the tree has reached, so the tree grows along the corridor.
Edges cost the eq. 10 integral of :mod:`cost`: one batched lookup per tree step yields
both the collision check and the cost of every candidate edge.

Nearest neighbours: a cKDTree rebuilt in batches plus a brute-force buffer of the newest
nodes (trees under ``BRUTE_FORCE_NODES`` use the buffer alone: faster from Python). The
search stops at ``max_nodes``, after ``max_iterations`` samples, or when the best cost has
not improved by ``converge_tolerance`` for ``converge_iterations`` iterations: counts, so
the same seed gives the same plan on an idle or a busy machine (the wall-clock
``safety_time_limit_s`` is only a net far above them). The path is then pulled taut
without raising its cost (:mod:`refinement`), and held to the guide's route pulled taut:
a path costlier than that route is replaced by it, and where the length bound chose the
route, so is a path longer than ``detour_budget`` times it.

``progress``, if given, is called about every ``PROGRESS_PERIOD_S`` of search with the
tree so far as a new (E, 2, 2) array of parent -> child edges (a viewer draws the tree
growing); the clock is read only every 32 iterations, as for the safety net.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial import cKDTree

from workbench.core.geometry import densify, path_length_m
from workbench.core.maps.owned_cache import owned_cache
from workbench.core.planning.planners.base import PlanProblem, PlanResult, SafetyNet
from workbench.core.planning.planners.cost import cost_of, path_cost, turn_cost
from workbench.core.planning.planners.guides import first_guide, length_bounded_guide
from workbench.core.planning.planners.refinement import refine_path
from workbench.core.planning.stages import StageClock
from workbench.core.validity import validity_checker

_TINY = 1e-9
BRUTE_FORCE_NODES = 512  # trees smaller than this answer neighbour queries by a numpy scan
PROGRESS_PERIOD_S = 0.02  # between progress reports: a 30 Hz viewer finds a bigger tree each frame


# --- sampling -------------------------------------------------------------------------


class GuidedSampler:
    """Samples from eq. 9 plus goal bias, restricted to free space.

    The random numbers are drawn in batches, but a guided sample takes its guide point
    only when it is used: the guide and the frontier change every few samples while the
    tree follows the corridor, and a batch of finished points would be stale by then.
    """

    def __init__(self, fields, goal_xy, gp, rng: np.random.Generator, batch: int = 128):
        self.grid = fields.grid
        # The map's free cells, once per fields (every plan on the map samples from them).
        cache = owned_cache(fields)
        if "free_cells" not in cache:
            cache["free_cells"] = np.flatnonzero(~fields.inflated.ravel())
            cache["free_cells"].setflags(write=False)
        self.free_cells = cache["free_cells"]
        self.validity = validity_checker(fields)
        self.goal = np.asarray(goal_xy, dtype=float)
        self.gp = gp
        self.rng = rng
        self.batch = batch
        self.guide: np.ndarray | None = None
        self.frontier: int | None = None  # guide index reached so far (None: whole guide)
        self._pos = batch  # the first call draws a batch

    def set_guide(self, path_xy: np.ndarray | None, follow: bool = False) -> None:
        """Sample around ``path_xy``; with ``follow``, only just ahead of the reached part.

        Following is used for the coarse guide before the first solution: mu_g is drawn
        from the guide points within a few sigma ahead of the furthest one the tree has
        reached, so the tree grows along the corridor instead of all over it.
        """
        self.guide = None if path_xy is None else densify(path_xy, 0.5 * self.gp.guide_sigma_m)
        self.frontier = 0 if (follow and self.guide is not None) else None

    def window(self) -> int:
        """Number of guide points ahead of the frontier that followed sampling draws from."""
        return 6

    def reached(self, xy) -> None:
        """Advance the frontier when a new node lies near a guide point ahead of it."""
        if self.frontier is None:
            return
        lo = self.frontier
        ahead = self.guide[lo : lo + 2 * self.window()] - xy
        near = (np.einsum("ij,ij->i", ahead, ahead) <= self.gp.guide_sigma_m**2).nonzero()[0]
        if len(near) and lo + near[-1] > self.frontier:
            self.frontier = lo + int(near[-1])

    def _refill(self) -> None:
        """The random numbers of ``batch`` samples: which kind each is (goal, guided or
        uniform, decided when it is used: a guide may come or go), a guide point's rank
        in [0, 1) and its normal offset, and a uniform point of a free cell."""
        rng, gp, n = self.rng, self.gp, self.batch
        self._kind = rng.random(n).tolist()
        self._guided = rng.random(n).tolist()
        self._rank = rng.random(n).tolist()
        self._offset = rng.normal(0.0, gp.guide_sigma_m, size=(n, 2))
        cells = self.free_cells[rng.integers(len(self.free_cells), size=n)]
        iy, ix = np.divmod(cells, self.grid.width)
        jitter = rng.random((n, 2))
        self._uniform = np.asarray(self.grid.origin_xy) + (np.column_stack([ix, iy]) + jitter) * self.grid.resolution_m
        self._pos = 0

    def __call__(self) -> np.ndarray:
        state_free = self.validity.state_free
        gp = self.gp
        while True:
            if self._pos >= self.batch:
                self._refill()
            i = self._pos
            self._pos += 1
            if self._kind[i] < gp.goal_bias:
                return self.goal
            guide = self.guide
            if guide is not None and self._guided[i] < gp.eta:
                lo, hi = (0, len(guide)) if self.frontier is None else (
                    self.frontier, min(self.frontier + self.window() + 1, len(guide)))
                x = guide[lo + int(self._rank[i] * (hi - lo))] + self._offset[i]
            else:
                x = self._uniform[i]
            if state_free(x[0], x[1]):
                return x


# --- the tree -------------------------------------------------------------------------


class _Tree:
    """Node arrays with KD-tree nearest-neighbour queries over batches of nodes."""

    def __init__(self, capacity: int, root_xy, root_heading: float):
        self.xy = np.empty((capacity, 2))
        self.parent = np.full(capacity, -1, dtype=np.int64)
        self.cost = np.zeros(capacity)
        self.heading = np.full(capacity, np.nan)  # direction of the edge into the node
        self.children: list[list[int]] = [[]]
        self.xy[0] = root_xy
        self.heading[0] = root_heading
        self.n = 1
        self.kd: cKDTree | None = None
        self.kd_n = 0  # nodes [0, kd_n) are in the KD-tree, the rest in the buffer

    def add(self, xy, parent: int, cost: float, heading: float) -> int:
        i = self.n
        self.xy[i], self.parent[i], self.cost[i], self.heading[i] = xy, parent, cost, heading
        self.children.append([])
        self.children[parent].append(i)
        self.n += 1
        # Rebuild when the buffer reaches a quarter of the tree (amortised O(log n) per node).
        # Below BRUTE_FORCE_NODES the buffer alone is faster: one numpy scan of 512 points
        # costs ~12 us from Python, a cKDTree query plus ball query ~25-30 us (measured).
        if self.n >= BRUTE_FORCE_NODES and self.n - self.kd_n >= max(BRUTE_FORCE_NODES // 2, self.kd_n // 4):
            self.kd = cKDTree(self.xy[: self.n])
            self.kd_n = self.n
        return i

    def nearest(self, x) -> int:
        best_i, best_d = -1, np.inf
        if self.kd is not None:
            best_d, best_i = self.kd.query(x)
        if self.n > self.kd_n:
            buf = self.xy[self.kd_n : self.n] - x
            d2 = np.einsum("ij,ij->i", buf, buf)
            j = int(d2.argmin())
            if d2[j] < best_d * best_d:
                best_i = self.kd_n + j
        return int(best_i)

    def near(self, x, radius: float) -> np.ndarray:
        parts = []
        if self.kd is not None:
            parts.append(np.asarray(self.kd.query_ball_point(x, radius), dtype=np.int64))
        if self.n > self.kd_n:
            buf = self.xy[self.kd_n : self.n] - x
            parts.append(self.kd_n + (np.einsum("ij,ij->i", buf, buf) <= radius * radius).nonzero()[0])
        return parts[0] if len(parts) == 1 else np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    def reparent(self, j: int, new_parent: int, new_cost: float, heading: float) -> None:
        self.children[self.parent[j]].remove(j)
        self.children[new_parent].append(j)
        self.parent[j] = new_parent
        self.heading[j] = heading
        delta = new_cost - self.cost[j]
        # Descendants shift by the same amount (their own turn terms are kept as they were).
        stack = [j]
        while stack:
            k = stack.pop()
            self.cost[k] += delta
            stack.extend(self.children[k])

    def path_to(self, i: int) -> np.ndarray:
        chain = [i]
        while self.parent[chain[-1]] >= 0:
            chain.append(int(self.parent[chain[-1]]))
        return self.xy[chain[::-1]].copy()

    def edges(self) -> np.ndarray:
        """(n-1, 2, 2) parent -> child segments for display."""
        idx = np.arange(1, self.n)
        return np.stack([self.xy[self.parent[idx]], self.xy[idx]], axis=1)


# --- the planner ------------------------------------------------------------------------


def _fail(reason: str, t0: float, stats: dict, tree: _Tree | None = None) -> PlanResult:
    return PlanResult(
        success=False,
        path_xy=np.zeros((0, 2)),
        planning_time_s=time.perf_counter() - t0,
        reason=reason,
        tree_edges=tree.edges() if tree is not None else np.zeros((0, 2, 2)),
        stats=stats,
    )


def plan_guided_rrtstar(problem: PlanProblem, config, rng: np.random.Generator, progress=None) -> PlanResult:
    """Guided-sampling RRT* from ``problem.start_xy`` to ``problem.goal_xy`` (eq. 9, 10);
    ``progress(edges)`` sees the growing tree (see the module notes)."""
    t0 = time.perf_counter()
    clock = StageClock()
    gp = config.global_planner
    fields = problem.fields
    start = np.asarray(problem.start_xy, dtype=float)
    goal = np.asarray(problem.goal_xy, dtype=float)
    density, edge_cost, graphs = cost_of(problem, config)
    validity = validity_checker(fields)
    clock.lap("cost_field")
    stats: dict = {"nodes": 1, "iterations": 0, "first_solution_s": None, "guide": "none", "stage_times_s": clock.times}
    start_free, goal_free = validity.points_free(np.array([start, goal]))
    if not start_free:
        return _fail("start is inside an inflated obstacle or off the map", t0, stats)
    if not goal_free:
        return _fail("goal is inside an inflated obstacle or off the map", t0, stats)
    heading0 = np.nan if problem.start_heading_rad is None else float(problem.start_heading_rad)
    sh = None if problem.start_heading_rad is None else float(problem.start_heading_rad)

    # Direct connection: nothing to search for.
    direct_cost, direct_free = edge_cost(start, goal)
    if direct_free[0]:
        path = np.vstack([start, goal])
        stats.update(first_solution_s=time.perf_counter() - t0, best_cost=float(direct_cost[0]), guide="direct")
        return PlanResult(True, path, time.perf_counter() - t0, stats=stats)

    guide, stats["guide"] = first_guide(fields, density, start, goal, gp, graphs)
    clock.lap("guide")
    if guide is None:
        return _fail("goal is not reachable from start: no free corridor connects them", t0, stats)
    bounded = length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, sh, config, graphs)
    guide, stats["guide_route"] = bounded.path, bounded.route
    clock.lap("guide")
    sampler = GuidedSampler(fields, goal, gp, rng)
    sampler.set_guide(guide, follow=True)

    tree = _Tree(gp.max_nodes, start, heading0)
    step, radius, gamma = gp.step_m, gp.rewire_radius_m, gp.gamma
    reach_goal = max(step, gp.goal_tolerance_m)
    goal_nodes: list[int] = []
    goal_edge: list[float] = []
    best_cost, best_node = np.inf, -1
    last_progress_cost, last_progress_it = np.inf, 0
    net = SafetyNet(config)
    next_report = time.perf_counter() + PROGRESS_PERIOD_S
    failed_goal_parent = -1
    it = 0
    while tree.n < gp.max_nodes:
        if it >= gp.max_iterations:
            stats["stopped"] = "iteration cap"
            break
        it += 1
        if (it & 31) == 0:
            now = time.perf_counter()
            if net.tripped():
                stats.update(nodes=tree.n, iterations=it, stopped="safety time limit")
                return _fail(net.reason, t0, stats, tree)
            if progress is not None and now >= next_report:
                progress(tree.edges())
                next_report = time.perf_counter() + PROGRESS_PERIOD_S
        x_rand = sampler()
        i_near = tree.nearest(x_rand)
        d = x_rand - tree.xy[i_near]
        dist = float(np.hypot(d[0], d[1]))
        if dist < 1e-6:
            continue
        is_goal_sample = x_rand[0] == goal[0] and x_rand[1] == goal[1]
        if is_goal_sample and i_near == failed_goal_parent:
            continue  # the same extension toward the goal failed before; it would again
        x_new = tree.xy[i_near] + d * min(1.0, step / dist)
        if not validity.state_free(x_new[0], x_new[1]):
            if is_goal_sample:
                failed_goal_parent = i_near
            continue
        nbrs = tree.near(x_new, radius)
        if not (nbrs == i_near).any():
            nbrs = np.append(nbrs, i_near)
        a = tree.xy[nbrs]
        integ, free = edge_cost.short(a, x_new[None])
        if not free.any():
            if is_goal_sample:
                failed_goal_parent = i_near
            continue
        dv = x_new - a
        length = np.hypot(dv[:, 0], dv[:, 1])
        ang = np.arctan2(dv[:, 1], dv[:, 0])
        via = tree.cost[nbrs] + integ + turn_cost(gamma, tree.heading[nbrs], ang, length)
        via[~free] = np.inf
        k = int(via.argmin())
        new = tree.add(x_new, int(nbrs[k]), float(via[k]), float(ang[k]))
        # Rewire: the same segments reversed (cost and freeness are symmetric).
        back = ang + np.pi
        through = via[k] + integ + turn_cost(gamma, ang[k], back, length)
        better = through < tree.cost[nbrs] - _TINY  # False where blocked: through is inf or NaN there
        better[k] = False
        for j in better.nonzero()[0]:
            tree.reparent(int(nbrs[j]), new, float(through[j]), float(back[j]))
        sampler.reached(x_new)
        # Goal connection.
        g = goal - x_new
        gd = float(np.hypot(g[0], g[1]))
        if gd <= reach_goal:
            gcost, gfree = edge_cost(x_new, goal)
            if gfree[0]:
                goal_nodes.append(new)
                goal_edge.append(float(gcost[0] + turn_cost(gamma, ang[k], np.arctan2(g[1], g[0]), gd)))
                if stats["first_solution_s"] is None:
                    stats["first_solution_s"] = time.perf_counter() - t0
                    stats["first_solution_nodes"] = tree.n
        if goal_nodes and ((it & 15) == 0 or gd <= reach_goal):
            totals = tree.cost[goal_nodes] + np.asarray(goal_edge)
            b = int(np.argmin(totals))
            if totals[b] < best_cost - _TINY:
                best_cost, best_node = float(totals[b]), goal_nodes[b]
                if best_cost < last_progress_cost * (1.0 - gp.converge_tolerance):
                    last_progress_cost, last_progress_it = best_cost, it
                    sampler.set_guide(np.vstack([tree.path_to(best_node), goal]))
        if goal_nodes and it - last_progress_it >= gp.converge_iterations:
            stats["stopped"] = "converged"
            break
    else:
        stats["stopped"] = "node cap"
    stats.update(nodes=tree.n, iterations=it)
    clock.lap("tree")
    if goal_nodes:
        totals = tree.cost[goal_nodes] + np.asarray(goal_edge)
        best_node = goal_nodes[int(np.argmin(totals))]
    if best_node < 0:
        return _fail(f"no path found within {tree.n} nodes and {it} iterations", t0, stats, tree)
    raw = np.vstack([tree.path_to(best_node), goal])
    stats["tree_cost"] = path_cost(raw, edge_cost, gamma, sh)
    path = refine_path(raw, edge_cost, gamma, gp.shortcut_window, sh)
    path_cost_now = path_cost(path, edge_cost, gamma, sh)
    # The plan is held to its guide's route, pulled taut. The tree searches the same eq. 10
    # cost around the guide and may still settle on a costlier path (its 1.5 m steps
    # rarely thread a passage one or two cells wide for the centre, and it stops at
    # counts): then the route, refined, is the plan. Where the length bound took the route
    # because the cheapest one is a detour, the tree may find that detour again, so a plan
    # longer than the budget times the route is replaced too.
    route = bounded.taut
    longer = stats["guide_route"] == "length" and path_length_m(path) > gp.detour_budget * path_length_m(route)
    if longer or path_cost_now > path_cost(route, edge_cost, gamma, sh) + _TINY:
        path = refine_path(route, edge_cost, gamma, gp.shortcut_window, sh)
        path_cost_now = path_cost(path, edge_cost, gamma, sh)
        stats["raw"] = "length-bound route" if longer else "guide route"
    clock.lap("refinement")
    stats["best_cost"] = path_cost_now
    stats["raw_waypoints"] = len(raw)
    return PlanResult(True, path, time.perf_counter() - t0, tree_edges=tree.edges(), stats=stats)
