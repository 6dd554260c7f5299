"""Particle swarm optimisation (eq. 5) and the tracking cost J of eq. 4.

    res = pso_minimize(evaluate, lower, upper, particles=30, iterations=120,
                       inertia=0.72, c1=1.6, c2=1.6, rng=np.random.default_rng(0))
    res.best_position, res.best_cost, res.history_best

``evaluate(positions (P, D)) -> costs (P,)`` sees the whole swarm at once, so the caller
can spread the evaluations over processes or a cluster (workbench.bench.tuning does)
while the swarm's update stays here. The swarm is deterministic for a given Generator
and a deterministic ``evaluate``; ``on_state``/``resume`` checkpoint and continue it
(:class:`SwarmState`).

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


@dataclass(frozen=True, eq=False)
class SwarmState:
    """Everything the swarm needs to go on after ``iteration``: a checkpoint.

    ``to_dict()`` is plain JSON (floats and ints, the Generator's state included), and
    ``pso_minimize(..., resume=SwarmState.from_dict(d))`` continues to the same result
    as a run that was never stopped.
    """

    iteration: int
    positions: np.ndarray
    velocities: np.ndarray
    best_positions: np.ndarray  # each particle's personal best
    best_costs: np.ndarray
    history_best: tuple[float, ...]
    history_mean: tuple[float, ...]
    evaluations: int
    rng_state: dict

    def to_dict(self) -> dict:
        arrays = ("positions", "velocities", "best_positions", "best_costs")
        out = {k: getattr(self, k).tolist() for k in arrays}
        out.update(iteration=self.iteration, history_best=list(self.history_best),
                   history_mean=list(self.history_mean), evaluations=self.evaluations, rng_state=self.rng_state)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> SwarmState:
        arrays = {k: np.asarray(d[k], dtype=float) for k in ("positions", "velocities", "best_positions", "best_costs")}
        return cls(iteration=int(d["iteration"]), history_best=tuple(d["history_best"]),
                   history_mean=tuple(d["history_mean"]), evaluations=int(d["evaluations"]),
                   rng_state=d["rng_state"], **arrays)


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
    on_state: Callable[[SwarmState], None] | None = None,
    resume: SwarmState | None = None,
) -> PsoResult:
    """Minimise ``evaluate`` over the box [lower, upper]; ``initial`` rows seed the first particles.

    ``on_state`` receives the swarm after the initial evaluation and after every
    iteration (to checkpoint it); ``resume`` starts from such a state instead of a new
    swarm (``rng``'s state is then replaced by the checkpoint's).
    """
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != hi.shape or lo.ndim != 1 or np.any(hi < lo):
        raise ValueError("lower/upper must be 1-D and lower <= upper")
    span = hi - lo
    d = len(lo)
    v_max = max_velocity_fraction * span
    if resume is None:
        x = lo + rng.random((particles, d)) * span
        if initial is not None:
            init = np.clip(np.atleast_2d(np.asarray(initial, dtype=float)), lo, hi)[:particles]
            x[: len(init)] = init
        v = (rng.random((particles, d)) * 2.0 - 1.0) * v_max
        cost = np.asarray(evaluate(x), dtype=float).reshape(particles)
        cost = np.where(np.isfinite(cost), cost, np.inf)
        p_best, p_cost = x.copy(), cost.copy()
        hist_best = [float(np.min(p_cost))]
        hist_mean = [_finite_mean(cost)]
        evaluations, first = particles, 1
    else:
        if resume.positions.shape != (particles, d):
            raise ValueError(f"the checkpoint holds {resume.positions.shape} positions, not {(particles, d)}")
        rng.bit_generator.state = resume.rng_state
        x, v = resume.positions.copy(), resume.velocities.copy()
        p_best, p_cost = resume.best_positions.copy(), resume.best_costs.copy()
        hist_best, hist_mean = list(resume.history_best), list(resume.history_mean)
        evaluations, first = resume.evaluations, resume.iteration + 1
    g = int(np.argmin(p_cost))

    def report(it: int) -> None:
        if on_state:
            on_state(SwarmState(it, x.copy(), v.copy(), p_best.copy(), p_cost.copy(), tuple(hist_best),
                                tuple(hist_mean), evaluations, rng.bit_generator.state))
        if on_iteration:
            on_iteration(it, hist_best[-1])

    if resume is None:
        report(0)
    for it in range(first, iterations + 1):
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
        hist_mean.append(_finite_mean(cost))
        report(it)
    return PsoResult(p_best[g].copy(), float(p_cost[g]), np.array(hist_best), np.array(hist_mean), evaluations)


def _finite_mean(cost: np.ndarray) -> float:
    finite = np.isfinite(cost)
    return float(np.mean(cost[finite])) if np.any(finite) else np.inf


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
