"""The IPC global planner: RRT* with guided sampling (eq. 9) and the path cost of eq. 10.

    result = plan_guided_rrtstar(problem, config, rng)      # PlanResult with path, tree edges and stats

Sampling (eq. 9): p(x) = eta*N(mu_g, Sigma_g) + (1 - eta)*U(free), plus the goal with
probability ``goal_bias``. mu_g is a point of the guide path and Sigma_g =
guide_sigma_m^2 * I. The guide is the current best path once there is one; before
that it is a cheap *coarse guide*: a shortest path on a coarse 8-connected grid
(``guide_cell_m`` cells) whose edge weights are the eq. 10 cost density, so the first
corridor already avoids risky, narrow and cluttered regions. While following the coarse
guide, mu_g is drawn just ahead of the furthest guide point the tree has reached, so
the tree grows along the corridor. When the coarse grid finds no path (only passages
narrower than its cells), a connected-component labelling of the free cells proves the
goal unreachable at once, or a *pooled* coarse grid (a block is passable if any of its
cells is) shows roughly where the passages are; the full-resolution grid is then
searched only in a band of ``corridor_half_width_m``
around that pooled path (a band of a few metres holds a small share of a 600 x 600 grid's
cells, and the search's cost with it), and over the whole grid only if the band misses.

Cost (eq. 10), accumulated along tree edges a->b of length L:

    alpha*L + beta*integral(Phi) + zeta*integral(1/(d + eps)) + gamma*|turn at a| / L

The two integrals are one integral of a precomputed *cost density* raster
alpha + beta*Phi + zeta/(d + eps) (d = clearance to real obstacles), infinite on
inflated cells, so one vectorized lookup of the edge samples (half a cell apart) yields
both the collision check and the cost. All candidate edges of a step go into one lookup.

Nearest neighbours: a cKDTree rebuilt in batches plus a brute-force buffer of the newest
nodes (trees under ``BRUTE_FORCE_NODES`` use the buffer alone: faster from Python). The
search stops at ``max_nodes``, after ``max_iterations`` samples, or when the best cost has
not improved by ``converge_tolerance`` for ``converge_iterations`` iterations: counts, so
the same seed gives the same plan on an idle or a busy machine (the wall-clock
``safety_time_limit_s`` is only a net far above them). A final shortcut pass
replaces sub-paths by straight edges where that does not raise the cost.

``progress``, if given, is called about every ``PROGRESS_PERIOD_S`` of search with the
tree so far as a new (E, 2, 2) array of parent -> child edges (a viewer draws the tree
growing); the clock is read only every 32 iterations, as for the safety net.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from workbench.core.geometry import densify, segment_samples
from workbench.core.maps.fields import risk_field
from workbench.core.maps.owned_cache import owned_cache
from workbench.core.planning.planners.base import PlanProblem, PlanResult, SafetyNet
from workbench.core.planning.stages import StageClock
from workbench.core.raster import Raster
from workbench.core.validity import validity_checker

_TINY = 1e-9
_TWO_PI = 2.0 * math.pi
BRUTE_FORCE_NODES = 512  # trees smaller than this answer neighbour queries by a numpy scan
PROGRESS_PERIOD_S = 0.02  # between progress reports: a 30 Hz viewer finds a bigger tree each frame


def _dilate8(mask: np.ndarray) -> np.ndarray:
    """One-cell 8-connected dilation by shifted ORs (a few times faster than ndimage here)."""
    rows = mask.copy()
    rows[1:] |= mask[:-1]
    rows[:-1] |= mask[1:]
    out = rows.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


def cost_density(fields, phi: np.ndarray, gp) -> np.ndarray:
    """alpha + beta*Phi + zeta/(d + eps) per cell, +inf on inflated cells (eq. 10 per metre).

    Cells that are free but closer than ``preferred_clearance_m`` to an obstacle add up
    to ``margin_penalty`` (rising linearly to the inflation radius): a soft safety margin that the path keeps wherever a route with
    that margin exists, and gives up only through passages narrower than it.
    """
    density = gp.alpha + gp.beta * phi + gp.zeta / (fields.clearance_m + gp.epsilon_m)
    # A ramp, not a step: inside a passage narrower than the margin, the cost still
    # falls toward its middle, which keeps the path (and the footprint) centred there.
    span = max(gp.preferred_clearance_m - fields.inflation_radius_m, 1e-6)
    ramp = np.clip((gp.preferred_clearance_m - fields.clearance_m) / span, 0.0, 1.0)
    density = density + gp.margin_penalty * ramp
    # The ring of cells touching the inflated obstacles costs extra: an edge sampled at
    # half a cell can clip a cell corner between two samples, and the cells it can clip
    # are exactly this ring, so paths through it are taken only when nothing else works.
    ring = _dilate8(fields.inflated) & ~fields.inflated
    density = density + np.where(ring, gp.ring_penalty, 0.0)
    return np.where(fields.inflated, np.inf, density)


class EdgeCost:
    """Integral of the cost density along segments, and whether they are free.

        costs, free = EdgeCost(fields.grid, density)(a_xy, b_xy)   # (k,), (k,)
    """

    def __init__(self, grid, density: np.ndarray):
        self.density = Raster(grid, density, outside=np.inf)
        self.spacing_m = 0.5 * grid.resolution_m
        self._fractions: dict[int, np.ndarray] = {}  # sample fractions per sample count

    def short(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The same for a batch of short edges inside the map, all with one sample count
        (``a`` and ``b`` broadcast: one row of either is a common end).

        The inner loop of the tree search: every edge gets the sample count of the
        longest one (shorter ones are oversampled), which needs fewer array operations
        than per-edge counts. Points must lie on the map (tree nodes and free samples
        do, and the map is convex), so the bounds clip is skipped.
        """
        density = self.density
        d = b - a
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        n = max(math.ceil(float(length.max()) / self.spacing_m) + 1, 2)
        t = self._fractions.get(n)
        if t is None:
            t = self._fractions[n] = np.linspace(0.0, 1.0, n)[None, :]
        # In cell units straight away; on-map points are non-negative there, so the
        # integer cast is the floor. x and y apart: contiguous (k, n) arrays throughout.
        a_cells = (a - density.origin) * density.inv_res
        d_cells = d * density.inv_res
        col = (a_cells[:, 0, None] + t * d_cells[:, 0, None]).astype(np.int64)
        row = (a_cells[:, 1, None] + t * d_cells[:, 1, None]).astype(np.int64)
        cost = density.at_cell_indices(col, row).sum(axis=1) * (length / n)
        return cost, np.isfinite(cost)

    def __call__(self, a_xy, b_xy) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
        b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
        pts, _, offsets, n = segment_samples(a, b, self.spacing_m)
        sums = np.add.reduceat(self.density(pts), offsets)
        length = np.hypot(*(b - a).T)
        cost = sums / n * length
        return cost, np.isfinite(cost)


def _density_key(gp, risk) -> tuple:
    """The config values the density of a static risk field reads (``cost_density`` of
    ``lambda1*O + lambda3*S``): a moved slider among them gives a new density."""
    return (gp.alpha, gp.beta, gp.zeta, gp.epsilon_m, gp.preferred_clearance_m, gp.margin_penalty, gp.ring_penalty,
            risk.lambda1, risk.lambda3)


def cost_of(problem: PlanProblem, config) -> tuple[np.ndarray, EdgeCost, dict | None]:
    """The cost density of ``problem``, its EdgeCost and the dict that keeps the coarse
    guide's graphs of that density (``coarse_guide``; None where nothing is kept).

    Where the risk is the map's static risk (no movers it weighs, no risk field given),
    both depend only on the fields and ``_density_key``, so they are kept on the
    fields (they die with them) and a replan on the same map pays only for the
    search. Movers' risk changes with every plan and is never cached."""
    fields, gp, risk = problem.fields, config.global_planner, config.risk
    if problem.risk is not None or (problem.movers and risk.lambda2 > 0):
        phi = problem.risk if problem.risk is not None else risk_field(fields, list(problem.movers), risk)
        density = cost_density(fields, phi, gp)
        return density, EdgeCost(fields.grid, density), None
    per_fields = owned_cache(fields).setdefault("cost_density", {})
    key = _density_key(gp, risk)
    if key not in per_fields:
        density = cost_density(fields, risk_field(fields, [], risk), gp)
        density.setflags(write=False)  # shared by every plan on these fields
        per_fields[key] = density, EdgeCost(fields.grid, density), {}
    return per_fields[key]


def turn_cost(gamma: float, heading_in, heading_out, length_m):
    """gamma*|kappa| with kappa = turn angle / edge length; no cost where heading_in is NaN."""
    # wrap_angle's arithmetic, inline: the tree search calls this twice per iteration.
    turn = np.abs((np.subtract(heading_out, heading_in) + math.pi) % _TWO_PI - math.pi)
    turn = np.where(np.isnan(turn), 0.0, turn)
    return gamma * turn / np.maximum(length_m, 1e-3)


def path_cost(path_xy, edge_cost: EdgeCost, gamma: float, start_heading: float | None = None) -> float:
    """J_g of eq. 10 for a polyline (inf if any segment is blocked)."""
    p = np.asarray(path_xy, dtype=float)
    if len(p) < 2:
        return 0.0
    costs, _ = edge_cost(p[:-1], p[1:])
    d = np.diff(p, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    prev = np.concatenate([[np.nan if start_heading is None else start_heading], ang[:-1]])
    return float(costs.sum() + turn_cost(gamma, prev, ang, np.hypot(d[:, 0], d[:, 1])).sum())


# --- the coarse guide --------------------------------------------------------------------


def _guide_graph(value: np.ndarray, pooled: bool, cell_m: float) -> csr_matrix:
    """The coarse guide's graph over the coarse cells' densities ``value`` (see
    ``coarse_guide``): canonical CSR (sorted, no duplicates), so the same edges and
    weights give the same matrix however it was built."""
    ny, nx = value.shape
    ok = np.isfinite(value)
    ids = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        x0, x1 = max(0, -dx), nx - max(0, dx)
        src = (slice(0, ny - dy), slice(x0, x1))
        dst = (slice(dy, ny), slice(x0 + dx, x1 + dx))
        good = ok[src] & ok[dst]
        if dy and dx and not pooled:
            good &= ok[(slice(0, ny - dy), slice(x0 + dx, x1 + dx))] & ok[(slice(dy, ny), slice(x0, x1))]
        w = 0.5 * (value[src] + value[dst]) * cell_m * np.hypot(dx, dy)
        rows.append(ids[src][good])
        cols.append(ids[dst][good])
        weights.append(w[good])
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(ny * nx,) * 2)
    graph.sum_duplicates()  # canonical already (no duplicate edges); makes the layout certain
    return graph


def _reweighted(graph: csr_matrix, value: np.ndarray, cells, cell_m: float) -> csr_matrix:
    """``graph`` with the edges at ``cells`` (flat ids) weighted by ``value``, where the
    cells' passability is as in the graph: the same matrix ``_guide_graph(value)`` builds,
    for the cost of a copy (each weight by the same expression, and a + b == b + a)."""
    nx = value.shape[1]
    flat = value.ravel()
    out = graph.copy()
    indptr, indices, data = out.indptr, out.indices, out.data
    for x in {int(c) for c in cells}:
        for k in range(indptr[x], indptr[x + 1]):
            y = int(indices[k])
            dy, dx = y // nx - x // nx, y % nx - x % nx
            w = 0.5 * (flat[x] + flat[y]) * cell_m * np.hypot(dx, dy)
            data[k] = w
            back = indptr[y] + int(np.searchsorted(indices[indptr[y]:indptr[y + 1]], x))
            data[back] = w
    return out


def coarse_guide(fields, density: np.ndarray, start_xy, goal_xy, cell_m: float, pooled: bool = False,
                 graphs: dict | None = None) -> np.ndarray | None:
    """Shortest path on a coarse 8-connected grid weighted by the cost density, or None.

    Coarse cells are blocks of whole grid cells (about ``cell_m`` wide). A coarse cell
    takes the density at its centre (inf when that point is blocked), or with
    ``pooled`` the smallest density in its block (optimistic: it finds passages narrower
    than a coarse cell, at the price of some that do not exist; the tree search checks).
    The pooled graph connects every pair of coarse cells that an 8-connected chain of
    finite fine cells connects, so when it has no path, no path exists at all.
    An edge costs its length times the mean density of its two ends; diagonals need both
    side cells passable. The coarse cells of start and goal take the density at start
    and goal, so the search can leave and enter them.

    ``graphs``, a dict that lives as long as ``density`` does not change (``cost_of``
    keeps one per map), keeps the coarse cells and their graph between plans: a replan
    then only re-weights the edges of the start and goal cells, unless those cells'
    passability differs from their centres' (then the graph is built afresh). The path
    is the same either way.
    """
    grid = fields.grid
    res = grid.resolution_m
    f = max(int(round(cell_m / res)), 1)
    cell_m = f * res
    h, w = grid.shape
    ny, nx = -(-h // f), -(-w // f)
    sample = Raster(grid, density, outside=np.inf)
    ox, oy = grid.origin_xy
    kept = None if graphs is None else graphs.get((f, pooled))
    if kept is None:
        cx = ox + (np.arange(nx) + 0.5) * cell_m
        cy = oy + (np.arange(ny) + 0.5) * cell_m
        centres = np.stack(np.meshgrid(cx, cy), axis=-1)  # (ny, nx, 2)
        if pooled:
            padded = np.full((ny * f, nx * f), np.inf)
            padded[:h, :w] = density
            base = padded.reshape(ny, f, nx, f).min(axis=(1, 3))
        else:
            base = sample(centres)
    else:
        centres, base, base_graph = kept

    def cell_of(xy):
        ix = int(np.clip((xy[0] - ox) // cell_m, 0, nx - 1))
        iy = int(np.clip((xy[1] - oy) // cell_m, 0, ny - 1))
        return iy, ix

    s_cell, g_cell = cell_of(start_xy), cell_of(goal_xy)
    value = base.copy()
    value[s_cell] = sample(np.asarray(start_xy, dtype=float))
    value[g_cell] = sample(np.asarray(goal_xy, dtype=float))
    ids = np.arange(ny * nx).reshape(ny, nx)
    s_id, g_id = ids[s_cell], ids[g_cell]
    if graphs is not None and kept is None:
        base_graph = _guide_graph(base, pooled, cell_m)
        graphs[(f, pooled)] = centres, base, base_graph
    same_passability = all(np.isfinite(value[c]) == np.isfinite(base[c]) for c in (s_cell, g_cell))
    if graphs is not None and same_passability:
        graph = _reweighted(base_graph, value, (s_id, g_id), cell_m)
    else:
        graph = _guide_graph(value, pooled, cell_m)
    dist, pred = dijkstra(graph, directed=True, indices=s_id, return_predecessors=True)
    if not np.isfinite(dist[g_id]):
        return None
    chain = [g_id]
    while chain[-1] != s_id:
        chain.append(pred[chain[-1]])
    chain = np.array(chain[::-1])
    pts = centres.reshape(-1, 2)[chain[1:-1]]
    return np.vstack([np.asarray(start_xy, dtype=float), pts, np.asarray(goal_xy, dtype=float)])


def corridor_guide(fields, density: np.ndarray, start_xy, goal_xy, around_xy: np.ndarray, half_width_m: float) -> np.ndarray | None:
    """Full-resolution guide searched only within ``half_width_m`` of the path ``around_xy``.

    The pooled coarse guide says roughly where the narrow passages are; a fine search
    restricted to a band around it costs a fraction of the whole-map search::

        guide = corridor_guide(fields, density, start, goal, pooled_path, 1.5)
    """
    grid = fields.grid
    res = grid.resolution_m
    band = np.zeros(grid.shape, dtype=bool)
    ij = grid.world_to_cell(densify(around_xy, 0.5 * res))
    ix = np.clip(ij[:, 0], 0, grid.width - 1)
    iy = np.clip(ij[:, 1], 0, grid.height - 1)
    band[iy, ix] = True
    k = 2 * int(np.ceil(half_width_m / res)) + 1
    band = ndimage.maximum_filter(band, size=k)
    return coarse_guide(fields, np.where(band, density, np.inf), start_xy, goal_xy, res)


# --- sampling -------------------------------------------------------------------------


class GuidedSampler:
    """Batches of samples from eq. 9 plus goal bias, restricted to free space."""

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
        self._queue = np.zeros((0, 2))
        self._goal = np.zeros(0, dtype=bool)
        self._pos = 0

    def set_guide(self, path_xy: np.ndarray | None, follow: bool = False) -> None:
        """Sample around ``path_xy``; with ``follow``, only just ahead of the reached part.

        Following is used for the coarse guide before the first solution: mu_g is drawn
        from the guide points within a few sigma ahead of the furthest one the tree has
        reached, so the tree grows along the corridor instead of all over it.
        """
        self.guide = None if path_xy is None else densify(path_xy, 0.5 * self.gp.guide_sigma_m)
        self.frontier = 0 if (follow and self.guide is not None) else None
        self._queue, self._pos = np.zeros((0, 2)), 0  # later samples follow the new guide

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
            self._queue, self._pos = self._queue[: self._pos], self._pos  # redraw around the new frontier

    def _refill(self) -> None:
        rng, gp, n = self.rng, self.gp, self.batch
        u = rng.random(n)
        goal = u < gp.goal_bias
        guided = ~goal & (rng.random(n) < gp.eta) if self.guide is not None else np.zeros(n, dtype=bool)
        uniform = ~goal & ~guided
        out = np.empty((n, 2))
        out[goal] = self.goal
        k = int(guided.sum())
        if k:
            if self.frontier is None:
                mu = self.guide[rng.integers(len(self.guide), size=k)]
            else:
                lo = self.frontier
                hi = min(lo + self.window() + 1, len(self.guide))
                mu = self.guide[rng.integers(lo, hi, size=k)]
            out[guided] = mu + rng.normal(0.0, gp.guide_sigma_m, size=(k, 2))
        k = int(uniform.sum())
        if k:
            cells = self.free_cells[rng.integers(len(self.free_cells), size=k)]
            iy, ix = np.divmod(cells, self.grid.width)
            jitter = rng.random((k, 2))
            out[uniform] = np.asarray(self.grid.origin_xy) + (np.column_stack([ix, iy]) + jitter) * self.grid.resolution_m
        # Most of a batch is dropped unseen when the frontier moves on, so the free-space
        # test runs on the samples taken (``__call__``), not on the whole batch.
        self._queue, self._goal, self._pos = out, goal, 0

    def __call__(self) -> np.ndarray:
        state_free = self.validity.state_free
        while True:
            while self._pos >= len(self._queue):
                self._refill()
            i = self._pos
            self._pos += 1
            x = self._queue[i]
            if self._goal[i] or state_free(x[0], x[1]):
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


# --- the final shortcut pass ------------------------------------------------------------


def shortcut(path_xy: np.ndarray, edge_cost: EdgeCost, gamma: float, window: int, start_heading: float | None = None) -> np.ndarray:
    """Greedy shortcuts that never raise the eq. 10 cost of the path.

    From each kept vertex i, all vertices up to ``window`` ahead are tried in one batched
    lookup; the farthest j whose straight edge is free and costs no more than the
    sub-path i..j (its edges plus the turn terms at its interior vertices) is kept next.
    """
    p = np.asarray(path_xy, dtype=float)
    if len(p) < 3:
        return p.copy()
    seg_cost, _ = edge_cost(p[:-1], p[1:])
    d = np.diff(p, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    seg_len = np.hypot(d[:, 0], d[:, 1])
    prev = np.concatenate([[np.nan if start_heading is None else start_heading], ang[:-1]])
    turns = turn_cost(gamma, prev, ang, seg_len)
    # Sub-path i..j costs cum[j] - cum[i] in edges plus the turns at vertices i+1..j-1.
    cum_edges = np.concatenate([[0.0], np.cumsum(seg_cost)])
    cum_turns = np.concatenate([[0.0], np.cumsum(turns)])
    keep = [0]
    i, m = 0, len(p)
    while i < m - 1:
        js = np.arange(i + 2, min(m, i + 1 + window))
        nxt = i + 1
        if len(js):
            cost_ij, free = edge_cost.short(p[i:i + 1], p[js])
            with np.errstate(invalid="ignore"):  # a (rare) blocked old segment makes inf - inf
                old = cum_edges[js] - cum_edges[i] + (cum_turns[js] - cum_turns[i + 1])
                good = free & (cost_ij <= np.where(np.isnan(old), np.inf, old) + _TINY)
            if good.any():
                nxt = int(js[np.flatnonzero(good)[-1]])
        keep.append(nxt)
        i = nxt
    return p[keep]


def relax_vertices(path_xy: np.ndarray, edge_cost: EdgeCost, gamma: float, steps_m=(0.4, 0.2, 0.1, 0.05),
                   start_heading: float | None = None) -> np.ndarray:
    """Move interior vertices to lower the eq. 10 cost locally (the shortcut's corners
    sit on tree nodes, not where the optimum turns).

    For each step size, every other vertex (then the others, so neighbours stay fixed)
    tries 8 moves of that size; each takes the move that most lowers the cost of its two
    edges and the turns at it and its neighbours. All candidates of a half-round are
    evaluated in one batched lookup. Blocked moves are never taken, so the path stays free.
    """
    p = np.asarray(path_xy, dtype=float).copy()
    m = len(p)
    if m < 3:
        return p
    ang8 = np.arange(8) * (np.pi / 4)
    dirs = np.column_stack([np.cos(ang8), np.sin(ang8)])
    h0 = np.nan if start_heading is None else start_heading

    def local_cost(prev2, prev, cand, nxt, nxt2):
        # edges prev->cand, cand->nxt and the turns at prev, cand and nxt
        c1, _ = edge_cost(prev, cand)
        c2, _ = edge_cost(cand, nxt)
        d1, d2 = cand - prev, nxt - cand
        a0 = np.where(np.isnan(prev2[:, 0]), h0, np.arctan2(prev[:, 1] - prev2[:, 1], prev[:, 0] - prev2[:, 0]))
        a1 = np.arctan2(d1[:, 1], d1[:, 0])
        a2 = np.arctan2(d2[:, 1], d2[:, 0])
        l1, l2 = np.hypot(*d1.T), np.hypot(*d2.T)
        a3 = np.arctan2(nxt2[:, 1] - nxt[:, 1], nxt2[:, 0] - nxt[:, 0])
        l3 = np.hypot(*(nxt2 - nxt).T)
        t3 = np.where(np.isnan(nxt2[:, 0]), 0.0, turn_cost(gamma, a2, a3, l3))
        return c1 + c2 + turn_cost(gamma, a0, a1, l1) + turn_cost(gamma, a1, a2, l2) + t3

    nanpt = np.array([[np.nan, np.nan]])
    for step in steps_m:
        for parity in (1, 2):
            idx = np.arange(parity, m - 1, 2)
            if len(idx) == 0:
                continue
            padded = np.vstack([nanpt, p, nanpt])  # padded[i + 1] == p[i]
            k = len(idx)
            cands = np.concatenate([p[idx][:, None, :], p[idx][:, None, :] + step * dirs[None]], axis=1)  # (k, 9, 2)
            prev2, prev1, next1, next2 = (np.repeat(a, 9, axis=0) for a in (padded[idx - 1], p[idx - 1], p[idx + 1], padded[idx + 3]))
            cost = local_cost(prev2, prev1, cands.reshape(-1, 2), next1, next2)
            cost = np.where(np.isfinite(cost), cost, np.inf).reshape(k, 9)
            best = np.argmin(cost, axis=1)
            move = (best > 0) & (cost[np.arange(k), best] < cost[:, 0] - _TINY)
            p[idx[move]] = cands[np.arange(k), best][move]
    return p


def refine_path(path_xy: np.ndarray, edge_cost: EdgeCost, gamma: float, window: int,
                start_heading: float | None = None, rounds: int = 3) -> np.ndarray:
    """Alternate shortcuts and densification so corners can slide along the segments.

    Each round densifies the path (points every 0.5 m, vertices kept) and shortcuts it;
    a round is kept only if the eq. 10 cost does not rise, so the cost never increases.
    """
    best = shortcut(path_xy, edge_cost, gamma, window, start_heading)
    best_cost = path_cost(best, edge_cost, gamma, start_heading)
    for _ in range(rounds):
        cand = shortcut(densify(best, 0.5), edge_cost, gamma, window, start_heading)
        cand_cost = path_cost(cand, edge_cost, gamma, start_heading)
        if cand_cost > best_cost - 1e-6 * max(best_cost, 1.0):
            if cand_cost <= best_cost:
                best, best_cost = cand, cand_cost
            break
        best, best_cost = cand, cand_cost
    relaxed = shortcut(relax_vertices(best, edge_cost, gamma, start_heading=start_heading), edge_cost, gamma, window, start_heading)
    if path_cost(relaxed, edge_cost, gamma, start_heading) <= best_cost:
        best = relaxed
    return best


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


def _first_guide(fields, density, start, goal, gp, graphs: dict | None = None) -> tuple[np.ndarray | None, str]:
    """The guide before the tree has a solution, and which search found it (None: the goal
    is unreachable); ``graphs`` keeps the graphs of ``density`` (see ``coarse_guide``)."""
    guide = coarse_guide(fields, density, start, goal, gp.guide_cell_m, graphs=graphs)
    if guide is not None:
        return guide, "coarse"
    # Only passages narrower than a coarse cell connect start and goal, or none does.
    # Labelling the free cells (4-connected: the fine guide's diagonals need both side
    # cells free, so it connects exactly these components) decides which, in ~4 ms.
    # If connected, the pooled coarse grid (a block is passable if any of its cells
    # is) shows roughly where the passages are, and the full-resolution grid is
    # searched in a band around it, or, when the band misses, over the whole map.
    # The labels depend on the density only: kept with its graphs for the next plan.
    labels = None if graphs is None else graphs.get("labels")
    if labels is None:
        labels, _ = ndimage.label(np.isfinite(density))
        if graphs is not None:
            graphs["labels"] = labels
    (sx, sy), (gx, gy) = fields.grid.world_to_cell(np.array([start, goal]))
    if labels[sy, sx] != labels[gy, gx]:
        return None, "none"
    pooled = coarse_guide(fields, density, start, goal, gp.guide_cell_m, pooled=True, graphs=graphs)
    guide = None if pooled is None else corridor_guide(fields, density, start, goal, pooled, gp.corridor_half_width_m)
    if guide is not None:
        return guide, "corridor"
    return coarse_guide(fields, density, start, goal, fields.grid.resolution_m, graphs=graphs), "fine"


def length_bounded_guide(fields, density, start, goal, guide: np.ndarray, edge_cost: EdgeCost, gp,
                         start_heading: float | None = None, config=None,
                         graphs: dict | None = None) -> tuple[np.ndarray, str]:
    """The first guide, or the cheapest route of the shortest route's corridor when the
    guide is more than ``gp.detour_budget`` times longer; and which one ("cost" or "length").

    The eq. 10 cost trades length for clearance without a bound: a passage barely wider
    than the margin can cost more than a long way round it, so the cheapest route may be
    a far longer homotopy class than needed. Two candidate routes are compared: the
    guide, and the cheapest route (full-resolution, eq. 10 density) within
    ``corridor_half_width_m`` of the shortest free route (found at full resolution near
    the shortest route of the pooled coarse grid, so narrow passages count). Both are pulled taut by the cost-keeping shortcut
    pass before their lengths are compared. Inside the budget the cost decides as before,
    so risk and clearance still choose among routes of similar length. With ``config``,
    the shorter route is taken only if the robot's footprint can drive it (a passage
    the centre fits through but the footprint does not would only cost reroutes).
    ``graphs`` (see ``coarse_guide``) also keeps the length-only density and its graphs::

        guide, which = length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp)
    """
    from workbench.core.geometry import path_length_m

    taut_guide = shortcut(guide, edge_cost, gp.gamma, gp.shortcut_window, start_heading)
    length_cost = path_length_m(taut_guide)
    # No route is shorter than the straight line: a guide within the budget of it is kept
    # whatever the candidate would be, so the candidate's searches are not run at all.
    if length_cost <= gp.detour_budget * math.dist(start, goal):
        return guide, "cost"
    # The length-only density depends on the density's free cells alone: kept with its graphs.
    length_graphs = None if graphs is None else graphs.setdefault("length_only", {})
    length_only = None if length_graphs is None else length_graphs.get("density")
    if length_only is None:
        length_only = np.where(np.isfinite(density), 1.0, np.inf)
        if length_graphs is not None:
            length_only.setflags(write=False)  # shared by every plan on these fields
            length_graphs["density"] = length_only
    shortest = coarse_guide(fields, length_only, start, goal, gp.guide_cell_m, pooled=True, graphs=length_graphs)
    if shortest is None:
        return guide, "cost"
    # The pooled route is optimistic (a block is passable if any cell is): the shortest
    # fine route is searched in a band around it, widened once if the band misses, and
    # the cheapest route in a band around that one is the candidate.
    width = gp.corridor_half_width_m
    fine = corridor_guide(fields, length_only, start, goal, shortest, width)
    if fine is None:
        fine = corridor_guide(fields, length_only, start, goal, shortest, 3.0 * width)
    if fine is None:
        return guide, "cost"
    alt = corridor_guide(fields, density, start, goal, fine, width)
    if alt is None:
        return guide, "cost"
    taut_alt = shortcut(alt, edge_cost, gp.gamma, gp.shortcut_window, start_heading)
    if length_cost <= gp.detour_budget * path_length_m(taut_alt):
        return guide, "cost"
    if config is not None:
        from workbench.core.planning.fillets import drivable, made_drivable

        if drivable(made_drivable(taut_alt, fields, config), fields, config.robot):
            return guide, "cost"
    return alt, "length"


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

    guide, stats["guide"] = _first_guide(fields, density, start, goal, gp, graphs)
    clock.lap("guide")
    if guide is None:
        return _fail("goal is not reachable from start: no free corridor connects them", t0, stats)
    guide, stats["guide_route"] = length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, sh, config,
                                                       graphs)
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
        better = free & (through < tree.cost[nbrs] - _TINY)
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
    clock.lap("refinement")
    stats["best_cost"] = path_cost(path, edge_cost, gamma, sh)
    stats["raw_waypoints"] = len(raw)
    return PlanResult(True, path, time.perf_counter() - t0, tree_edges=tree.edges(), stats=stats)
