"""The path cost of eq. 10: a cost-density raster, edge integrals over it, and the turn term.

    density, edge_cost, graphs = cost_of(problem, config)   # kept per map where the risk is static
    costs, free = edge_cost(a_xy, b_xy)                     # (k,) integrals, (k,) free flags
    j = path_cost(path_xy, edge_cost, config.global_planner.gamma)

Cost (eq. 10), accumulated along edges a->b of length L:

    alpha*L + beta*integral(Phi) + zeta*integral(1/(d + eps)) + gamma*|turn at a| / L

The two integrals are one integral of a precomputed *cost density* raster
alpha + beta*Phi + zeta/(d + eps) (d = clearance to real obstacles), infinite on
inflated cells, so one vectorized lookup of the edge samples (half a cell apart) yields
both the collision check and the cost. All candidate edges of a tree step go into one lookup.
"""

from __future__ import annotations

import math

import numpy as np

from workbench.core.geometry import segment_samples
from workbench.core.maps.fields import risk_field
from workbench.core.maps.grid import square_maximum
from workbench.core.maps.owned_cache import owned_cache
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.raster import Raster

_TWO_PI = 2.0 * math.pi
# Sample fractions along an edge per sample count: shared by every map, whose tree
# searches ask for the same few dozen counts.
_FRACTIONS: dict[int, np.ndarray] = {}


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
    ring = square_maximum(fields.inflated, 1) & ~fields.inflated
    density = density + np.where(ring, gp.ring_penalty, 0.0)
    return np.where(fields.inflated, np.inf, density)


class EdgeCost:
    """Integral of the cost density along segments, and whether they are free.

        costs, free = EdgeCost(fields.grid, density)(a_xy, b_xy)   # (k,), (k,)
    """

    def __init__(self, grid, density: np.ndarray):
        self.density = Raster(grid, density, outside=np.inf)
        self.spacing_m = 0.5 * grid.resolution_m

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
        t = _FRACTIONS.get(n)
        if t is None:
            t = _FRACTIONS[n] = np.linspace(0.0, 1.0, n)[None, :]
            t.setflags(write=False)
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
    turn = np.fmax(turn, 0.0)  # NaN -> 0; every other turn is already >= 0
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
