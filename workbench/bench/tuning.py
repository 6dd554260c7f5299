"""Offline PSO tuning of a controller's gains on simulated runs (eq. 4-5).

    result = tune_controller("adaptive", cfg, particles=30, iterations=120, workers=2, seed=0,
                             checkpoint=Path("tuned_checkpoint.json"))
    result.config            # cfg with the tuned gains
    result.best_cost, result.default_cost, result.history_best

Every controller gets the same effort: the same swarm settings, the same references
(``TUNING_REFERENCES`` unless ``references`` names others: built-ins and ``family:SEED``
members of ``workbench.core.control.reference_family``), the same sim seeds, the same cost J (eq. 4, from the TRUE robot
state). The swarm's first particle is the configured (default) gains, so the tuned J is
never worse than the default's on these runs. What a controller tunes is its
registration's ``space_for(config)`` (``workbench.core.control.registry``).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.bench.executors import Backend, TrialFailed, open_backend
from workbench.config import Config, config_to_dict, get_value, with_value
from workbench.core.control.pso import SwarmState, pso_minimize, tracking_cost
from workbench.core.control.reference_names import reference_by_name
from workbench.core.control.registry import controller_entry, make_controller, tunable_controller_names
from workbench.errors import InputError, WorkbenchError

TUNING_REFERENCES = ("straight", "curve", "s-curve", "jump")
COLLISION_PENALTY = 1e4


def tuned_toml(parameters, values, header: str = "") -> str:
    r"""A partial config TOML holding only the tuned keys (load it with --config; the rest stays default).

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


def run_cost(cfg: Config, controller: str, reference: str, seed: int) -> float:
    """J of eq. 4 for one simulated run (plus COLLISION_PENALTY if the robot collided)."""
    from workbench.sim.tracking import run_tracking

    ref = reference_by_name(reference, cfg)
    run = run_tracking(ref, make_controller(controller, cfg), cfg, seed=int(seed))
    e_y, e_psi, e_v = run_errors(run, ref)
    cost = tracking_cost(e_y, e_psi, e_v, run.cmd_w_radps, run.cmd_v_mps, cfg.tracker)
    return cost + COLLISION_PENALTY if run.collided else cost


def config_cost(cfg: Config, controller: str, seeds=(0,), references=TUNING_REFERENCES) -> float:
    """J of eq. 4 summed over ``references`` x ``seeds`` for one configuration."""
    total = 0.0
    for name in references:
        for s in seeds:
            total += run_cost(cfg, controller, name, s)
    return total


def evaluation_task(task: dict) -> float:
    """One PSO evaluation as a task: one particle on one reference and sim seed.

    ``task`` is small and plain: ``{"config": config_to_dict(cfg), "controller": "pid",
    "position": [...], "reference": "jump", "seed": 0}``.
    """
    from workbench.config import config_from_dict

    cfg = apply_position(config_from_dict(task["config"]), task["controller"], task["position"])
    return run_cost(cfg, task["controller"], task["reference"], task["seed"])


def apply_position(cfg: Config, controller: str, position) -> Config:
    for (name, _), value in zip(controller_entry(controller).space_for(cfg), position):
        cfg = with_value(cfg, name, float(value))
    return cfg


def parameter_box(cfg: Config, controller: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, current) of the tuned parameters; InputError if a current value is outside."""
    space = controller_entry(controller).space_for(cfg)
    lo = np.array([get_value(cfg, r)[0] for _, r in space], dtype=float)
    hi = np.array([get_value(cfg, r)[1] for _, r in space], dtype=float)
    cur = np.array([get_value(cfg, p) for p, _ in space], dtype=float)
    for (p, r), c, a, b in zip(space, cur, lo, hi):
        if not a <= c <= b:
            raise InputError(f"config: {p} = {c} lies outside its tuning range {r} = [{a}, {b}]")
    return lo, hi, cur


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
    backend: Backend | None = None,
    seed: int = 0,
    sim_seeds=(0,),
    progress: bool = True,
    on_progress: Callable[[int, int, float], None] | None = None,
    on_best: Callable[[Config, float], None] | None = None,
    checkpoint: Path | None = None,
    resume: Path | None = None,
    references=TUNING_REFERENCES,
) -> TuneResult:
    """Run the PSO of eq. 5 over the controller's parameter box; see the module doc.

    Each iteration fans out one task per (particle, reference, sim seed) on ``backend``
    (else a pool of ``workers``) and gathers them; the swarm's update stays here.
    ``on_progress(done, total, best_j)`` follows every finished evaluation and
    ``on_best(config, best_j)`` every iteration (the swarm's best so far, as a config). With
    ``checkpoint`` the swarm is saved there (atomically) after every iteration, and
    ``resume`` continues from such a file to the result of an uninterrupted run.
    """
    if controller not in tunable_controller_names():
        raise InputError(f"cannot tune '{controller}' (choose from {', '.join(tunable_controller_names())})")
    particles = cfg.pso.particles if particles is None else particles
    iterations = cfg.pso.iterations if iterations is None else iterations
    if particles < 1 or iterations < 1:
        raise InputError("--particles and --iterations must be at least 1")
    lo, hi, cur = parameter_box(cfg, controller)
    sim_seeds = tuple(int(s) for s in sim_seeds)
    references = tuple(references)
    job = {"controller": controller, "particles": particles, "iterations": iterations, "seed": seed,
           "sim_seeds": list(sim_seeds), "references": list(references), "config": config_to_dict(cfg)}
    job = json.loads(json.dumps(job))  # as a checkpoint holds it (tuples become lists), so the two compare
    saved = read_checkpoint(resume, job) if resume is not None else None
    runs = [(r, s) for r in references for s in sim_seeds]
    total = (iterations + 1) * particles * len(runs)
    done = saved["swarm"]["evaluations"] * len(runs) if saved else 0
    best = min(saved["swarm"]["history_best"]) if saved else math.inf
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=done, desc=f"PSO {controller}", unit="run", file=sys.stderr, dynamic_ncols=True)
    first_costs: list[float] = [saved["default_cost"]] if saved else []

    def evaluate(positions: np.ndarray) -> np.ndarray:
        nonlocal done
        tasks = [{"config": job["config"], "controller": controller, "position": [float(v) for v in p],
                  "reference": r, "seed": s} for p in positions for r, s in runs]
        costs: list = [None] * len(tasks)
        with closing(backend.outcomes(evaluation_task, tasks)) as finished:
            for i, outcome in finished:
                if isinstance(outcome, TrialFailed):
                    raise WorkbenchError(f"a PSO evaluation failed ({tasks[i]['reference']}, seed "
                                         f"{tasks[i]['seed']}): {outcome.error}")
                costs[i] = outcome
                done += 1
                if bar is not None:
                    bar.update()
                if on_progress is not None:
                    on_progress(done, total, best)
        # summed in (reference, seed) order on every backend: the same float as config_cost
        per_particle = np.zeros(len(positions))
        for k, c in enumerate(costs):
            per_particle[k // len(runs)] += c
        if not first_costs:  # particle 0 starts at the configured gains: its first cost is the default J
            first_costs.append(float(per_particle[0]))
        return per_particle

    def on_iteration(it: int, best_j: float) -> None:
        nonlocal best
        best = best_j
        if bar is not None:
            bar.set_postfix(it=it, best_J=f"{best_j:.4g}")

    def on_state(state: SwarmState) -> None:
        if checkpoint is not None:
            write_checkpoint(checkpoint, job, first_costs[0], state)
        if on_best is not None:
            g = int(np.argmin(state.best_costs))
            on_best(apply_position(cfg, controller, state.best_positions[g]), float(state.best_costs[g]))

    own = backend is None
    if own:
        backend = open_backend(workers)
    try:
        res = pso_minimize(
            evaluate, lo, hi, particles=particles, iterations=iterations,
            inertia=cfg.pso.inertia, c1=cfg.pso.c1, c2=cfg.pso.c2, rng=np.random.default_rng(seed),
            initial=cur[None, :], on_iteration=on_iteration, on_state=on_state,
            resume=SwarmState.from_dict(saved["swarm"]) if saved else None,
        )
    finally:
        if own:
            backend.close()
        if bar is not None:
            bar.close()
    tuned = apply_position(cfg, controller, res.best_position)
    return TuneResult(
        controller=controller,
        parameters=tuple(p for p, _ in controller_entry(controller).space_for(cfg)),
        best_position=res.best_position,
        best_cost=res.best_cost,
        default_cost=first_costs[0],
        history_best=res.history_best,
        history_mean=res.history_mean,
        evaluations=res.evaluations,
        config=tuned,
    )


def write_checkpoint(path: Path, job: dict, default_cost: float, state: SwarmState) -> None:
    """The swarm after an iteration, with the job it belongs to, as one JSON file (atomic)."""
    from workbench.fileio import write_text_atomic

    write_text_atomic(path, json.dumps({"job": job, "default_cost": default_cost, "swarm": state.to_dict()}))


def read_checkpoint(path: Path, job: dict) -> dict:
    """The checkpoint in ``path``; InputError if it is unreadable or from a different tuning job."""
    from workbench.fileio import read_input_bytes

    try:
        saved = json.loads(read_input_bytes(path, "PSO checkpoint"))
        saved_job, _ = saved["job"], saved["swarm"]["iteration"]
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
        raise InputError(f"{path}: not a PSO checkpoint") from None
    differs = [k for k in job if saved_job.get(k) != job[k]]
    if differs:
        raise InputError(f"{path} is a checkpoint of a different tuning job ({', '.join(differs)} differ); "
                         "resume with the options that started it")
    return saved
