"""Offline PSO tuning of a controller's gains on simulated runs (eq. 4-5).

    result = tune_controller("adaptive", cfg, particles=30, iterations=120, workers=2, seed=0)
    result.config            # cfg with the tuned gains
    result.best_cost, result.default_cost, result.history_best

Every controller gets the same effort: the same swarm settings, the same references
(``TUNING_REFERENCES``), the same sim seeds, the same cost J (eq. 4, from the TRUE robot
state). The swarm's first particle is the configured (default) gains, so the tuned J is
never worse than the default's on these runs. What a controller tunes is its
registration's ``parameter_space`` (``workbench.core.control.registry``).
"""

from __future__ import annotations

import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from workbench.config import Config, get_value, with_value
from workbench.core.control.pso import pso_minimize, tracking_cost
from workbench.core.control.references import builtin_reference
from workbench.core.control.registry import controller_entry, make_controller, tunable_controller_names
from workbench.errors import InputError

TUNING_REFERENCES = ("straight", "curve", "s-curve", "jump")
COLLISION_PENALTY = 1e4


def tuned_toml(parameters, values, header: str = "") -> str:
    """A partial config TOML holding only the tuned keys (load it with --config; the rest stays default).

    >>> tuned_toml(("tracker.k_y", "tracker.k_psi"), (1.5, 2.0))
    '[tracker]\nk_y = 1.5\nk_psi = 2.0\n'
    """
    sections: dict[str, list[str]] = {}
    for name, value in zip(parameters, values):
        section, key = name.split(".", 1)
        sections.setdefault(section, []).append(f"{key} = {float(value)!r}")
    body = "\n".join(f"[{sec}]\n" + "\n".join(lines) + "\n" for sec, lines in sections.items())
    return header + body


def run_errors(run, reference):
    """(e_y, e_psi, e_v) per tick of a TrackingRun from the true state (for eq. 4)."""
    from workbench.sim.metrics import heading_errors_rad, project_on_polyline

    proj = project_on_polyline(np.column_stack([run.x_m, run.y_m]), reference.xy)
    e_psi = heading_errors_rad(run.psi_rad, reference, proj)
    i = proj.segment
    v_ref = reference.v_mps[i] + proj.fraction * (reference.v_mps[i + 1] - reference.v_mps[i])
    return proj.lateral_m, e_psi, run.v_mps - v_ref


def config_cost(cfg: Config, controller: str, seeds=(0,), references=TUNING_REFERENCES) -> float:
    """J of eq. 4 summed over ``references`` x ``seeds`` for one configuration."""
    from workbench.sim.tracking import run_tracking

    total = 0.0
    for name in references:
        ref = builtin_reference(name, cfg)
        for s in seeds:
            run = run_tracking(ref, make_controller(controller, cfg), cfg, seed=int(s))
            e_y, e_psi, e_v = run_errors(run, ref)
            total += tracking_cost(e_y, e_psi, e_v, run.cmd_w_radps, run.cmd_v_mps, cfg.tracker)
            if run.collided:
                total += COLLISION_PENALTY
    return total


def apply_position(cfg: Config, controller: str, position) -> Config:
    for (name, _), value in zip(controller_entry(controller).parameter_space, position):
        cfg = with_value(cfg, name, float(value))
    return cfg


def parameter_box(cfg: Config, controller: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, current) of the tuned parameters; InputError if a current value is outside."""
    space = controller_entry(controller).parameter_space
    lo = np.array([get_value(cfg, r)[0] for _, r in space], dtype=float)
    hi = np.array([get_value(cfg, r)[1] for _, r in space], dtype=float)
    cur = np.array([get_value(cfg, p) for p, _ in space], dtype=float)
    for (p, r), c, a, b in zip(space, cur, lo, hi):
        if not a <= c <= b:
            raise InputError(f"config: {p} = {c} lies outside its tuning range {r} = [{a}, {b}]")
    return lo, hi, cur


# process-pool worker: the fixed parts of the job are sent once per worker
_JOB: dict = {}


def _init_worker(cfg, controller, seeds):
    _JOB.update(cfg=cfg, controller=controller, seeds=seeds)


def _evaluate_one(position) -> float:
    cfg = apply_position(_JOB["cfg"], _JOB["controller"], position)
    return config_cost(cfg, _JOB["controller"], _JOB["seeds"])


@dataclass(frozen=True, eq=False)
class TuneResult:
    controller: str
    parameters: tuple[str, ...]
    best_position: np.ndarray
    best_cost: float
    default_cost: float
    history_best: np.ndarray
    history_mean: np.ndarray
    evaluations: int
    config: Config


def tune_controller(
    controller: str,
    cfg: Config,
    *,
    particles: int | None = None,
    iterations: int | None = None,
    workers: int = 1,
    seed: int = 0,
    sim_seeds=(0,),
    progress: bool = True,
) -> TuneResult:
    """Run the PSO of eq. 5 over the controller's parameter box; see the module doc."""
    if controller not in tunable_controller_names():
        raise InputError(f"cannot tune '{controller}' (choose from {', '.join(tunable_controller_names())})")
    particles = cfg.pso.particles if particles is None else particles
    iterations = cfg.pso.iterations if iterations is None else iterations
    if particles < 1 or iterations < 1:
        raise InputError("--particles and --iterations must be at least 1")
    if workers < 1:
        raise InputError("--workers must be at least 1")
    lo, hi, cur = parameter_box(cfg, controller)
    sim_seeds = tuple(int(s) for s in sim_seeds)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=iterations + 1, desc=f"PSO {controller}", unit="it", file=sys.stderr)

    pool = None
    if workers > 1:
        pool = ProcessPoolExecutor(max_workers=min(workers, os.cpu_count() or 1), initializer=_init_worker,
                                   initargs=(cfg, controller, sim_seeds))
    else:
        _init_worker(cfg, controller, sim_seeds)
    default_cost = math.nan

    def evaluate(positions: np.ndarray) -> np.ndarray:
        if pool is not None:
            return np.array(list(pool.map(_evaluate_one, list(positions))))
        return np.array([_evaluate_one(p) for p in positions])

    def on_iteration(it: int, best: float) -> None:
        if bar is not None:
            bar.update(1)
            bar.set_postfix(best_J=f"{best:.4g}")

    try:
        # particle 0 starts at the configured gains: its first cost is the default J
        first_costs: list[float] = []

        def evaluate_recording(positions):
            costs = evaluate(positions)
            if not first_costs:
                first_costs.append(float(costs[0]))
            return costs

        res = pso_minimize(
            evaluate_recording, lo, hi, particles=particles, iterations=iterations,
            inertia=cfg.pso.inertia, c1=cfg.pso.c1, c2=cfg.pso.c2, rng=np.random.default_rng(seed),
            initial=cur[None, :], on_iteration=on_iteration,
        )
        default_cost = first_costs[0]
    finally:
        if pool is not None:
            pool.shutdown()
        if bar is not None:
            bar.close()
    tuned = apply_position(cfg, controller, res.best_position)
    return TuneResult(
        controller=controller,
        parameters=tuple(p for p, _ in controller_entry(controller).parameter_space),
        best_position=res.best_position,
        best_cost=res.best_cost,
        default_cost=default_cost,
        history_best=res.history_best,
        history_mean=res.history_mean,
        evaluations=res.evaluations,
        config=tuned,
    )
