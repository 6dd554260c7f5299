"""Particle swarm optimisation (eq. 5) and the tracking cost J of eq. 4.

    res = pso_minimize(evaluate, lower, upper, particles=30, iterations=120,
                       inertia=0.72, c1=1.6, c2=1.6, rng=np.random.default_rng(0))
    res.best_position, res.best_cost, res.history_best

``evaluate(positions (P, D)) -> costs (P,)`` sees the whole swarm at once, so the caller
can spread the evaluations over processes (workbench.bench.tuning does). The swarm is
deterministic for a given Generator and a deterministic ``evaluate``.

Eq. 5: v <- w v + c1 r1 (p_i - x) + c2 r2 (g - x); x <- x + v, with r1, r2 ~ U(0, 1) per
particle and dimension. Velocities are clamped to ``max_velocity_fraction`` of each
range; a particle leaving the box is put back on its face with that velocity component
zeroed (the "constrained" PSO of the paper: positions stay inside Omega).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class PsoResult:
    best_position: np.ndarray
    best_cost: float
    history_best: np.ndarray  # best cost after the initial swarm (entry 0) and each iteration
    history_mean: np.ndarray  # mean cost of the swarm at the same moments
    evaluations: int


def pso_minimize(
    evaluate: Callable[[np.ndarray], np.ndarray],
    lower,
    upper,
    *,
    particles: int,
    iterations: int,
    inertia: float,
    c1: float,
    c2: float,
    rng: np.random.Generator,
    initial: np.ndarray | None = None,
    max_velocity_fraction: float = 0.2,
    on_iteration: Callable[[int, float], None] | None = None,
) -> PsoResult:
    """Minimise ``evaluate`` over the box [lower, upper]; ``initial`` rows seed the first particles."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != hi.shape or lo.ndim != 1 or np.any(hi < lo):
        raise ValueError("lower/upper must be 1-D and lower <= upper")
    span = hi - lo
    d = len(lo)
    x = lo + rng.random((particles, d)) * span
    if initial is not None:
        init = np.clip(np.atleast_2d(np.asarray(initial, dtype=float)), lo, hi)[:particles]
        x[: len(init)] = init
    v_max = max_velocity_fraction * span
    v = (rng.random((particles, d)) * 2.0 - 1.0) * v_max
    cost = np.asarray(evaluate(x), dtype=float).reshape(particles)
    cost = np.where(np.isfinite(cost), cost, np.inf)
    p_best, p_cost = x.copy(), cost.copy()
    g = int(np.argmin(p_cost))
    hist_best = [float(p_cost[g])]
    hist_mean = [float(np.mean(cost[np.isfinite(cost)])) if np.any(np.isfinite(cost)) else np.inf]
    if on_iteration:
        on_iteration(0, hist_best[-1])
    evaluations = particles
    for it in range(1, iterations + 1):
        r1 = rng.random((particles, d))
        r2 = rng.random((particles, d))
        v = inertia * v + c1 * r1 * (p_best - x) + c2 * r2 * (p_best[g] - x)
        v = np.clip(v, -v_max, v_max)
        x = x + v
        out = (x < lo) | (x > hi)
        x = np.clip(x, lo, hi)
        v = np.where(out, 0.0, v)
        cost = np.asarray(evaluate(x), dtype=float).reshape(particles)
        cost = np.where(np.isfinite(cost), cost, np.inf)
        evaluations += particles
        better = cost < p_cost
        p_best[better] = x[better]
        p_cost[better] = cost[better]
        g = int(np.argmin(p_cost))
        hist_best.append(float(p_cost[g]))
        finite = np.isfinite(cost)
        hist_mean.append(float(np.mean(cost[finite])) if np.any(finite) else np.inf)
        if on_iteration:
            on_iteration(it, hist_best[-1])
    return PsoResult(p_best[g].copy(), float(p_cost[g]), np.array(hist_best), np.array(hist_mean), evaluations)


def tracking_cost(e_y, e_psi, e_v, cmd_w, cmd_v, tracker_cfg) -> float:
    """J of eq. 4 over one run: sum q1 e_y^2 + q2 e_psi^2 + q3 e_v^2 + r1 d_delta^2 + r2 d_a^2.

    d_delta is the per-period increment of the angular-rate command (the steering
    quantity of a unicycle), d_a the per-period increment of the speed command (the
    acceleration quantity); both as differences of consecutive commands.
    """
    t = tracker_cfg
    e_y, e_psi, e_v = (np.asarray(a, dtype=float) for a in (e_y, e_psi, e_v))
    dd = np.diff(np.asarray(cmd_w, dtype=float))
    da = np.diff(np.asarray(cmd_v, dtype=float))
    return float(
        t.q1 * np.sum(e_y * e_y) + t.q2 * np.sum(e_psi * e_psi) + t.q3 * np.sum(e_v * e_v)
        + t.r1 * np.sum(dd * dd) + t.r2 * np.sum(da * da)
    )
