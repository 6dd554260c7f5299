"""Pulling a path taut without raising its eq. 10 cost: greedy shortcuts and vertex relaxation.

    path = refine_path(raw_xy, edge_cost, gamma, window)     # the cost never rises
    taut = shortcut(path_xy, edge_cost, gamma, window)
"""

from __future__ import annotations

import numpy as np

from workbench.core.geometry import densify
from workbench.core.planning.planners.cost import EdgeCost, path_cost, turn_cost

_TINY = 1e-9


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
