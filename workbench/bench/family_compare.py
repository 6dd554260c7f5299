"""Every controller on held-out members of the reference family, against fixed gains and the optimum.

    python -m workbench.bench.controller_compare --family-seeds 0-19 --seeds 3 --workers 2

For each family seed (``workbench.core.control.reference_family``) and sim seed 0..N-1,
each controller runs with its own tuned file (``--tuned DIR``, default ``tuned/``). Per
controller: mean and worst-run tracking error, max lateral error, the largest overshoot
past the new line after a sideways jump (``workbench.sim.jump_metrics``), control
smoothness, and the ratios to fixed gains (of the means, and the worst ratio of one run
to fixed's run on the same reference and sim seed). Per reference: the mean errors and
what the optimum of ``bench.jump_bound`` leaves, summed over the reference's jumps with
perfect knowledge and no noise (each jump from the reference pose just before it, 3 s,
command increments held 0.2 s: a feasible command, so the figure is achievable; away
from jumps it counts no error at all, so the gap also holds the noise floor). The
family seeds must be ones no tuning run used: the report says which those were.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.bench.executors import Backend, TrialFailed
from workbench.config import Config
from workbench.core.control.reference_family import family_member
from workbench.core.control.registry import controller_entry, controller_names, make_controller
from workbench.core.control.tuned_configs import TUNED_DIR, with_tuned
from workbench.errors import WorkbenchError

BOUND_BLOCK = 10  # periods each command increment of the optimum holds: 15 variables per 3 s, seconds per jump


def run_task(task: dict) -> dict:
    """One run: ``{"controller", "family_seed", "sim_seed", "tuned_dir"}`` -> its metrics."""
    from workbench.sim.jump_metrics import overshoot_after_jumps_m
    from workbench.sim.metrics import tracking_metrics
    from workbench.sim.tracking import run_tracking

    controller = task["controller"]
    cfg = with_tuned(Config(), controller, path=Path(task["tuned_dir"]) / controller_entry(controller).tuned_file)
    member = family_member(task["family_seed"], cfg)
    run = run_tracking(member.trajectory, make_controller(controller, cfg), cfg, seed=task["sim_seed"])
    m = tracking_metrics(run, member.trajectory)
    overshoot = overshoot_after_jumps_m(run.xy, member.trajectory, member.jumps)
    return {**task, **m, "overshoot_m": max(overshoot, default=0.0)}


def bound_task(family_seed: int) -> float:
    """The optimum's error area (m s) summed over the jumps of one member (see the module doc)."""
    from workbench.bench.jump_bound import optimal_response

    cfg = Config()
    member = family_member(family_seed, cfg)
    return float(sum(optimal_response(member.trajectory, j.index, cfg, block=BOUND_BLOCK, starts=1).area_m_s
                     for j in member.jumps))


def _gather(backend: Backend, fn, tasks: list) -> list:
    out: list = [None] * len(tasks)
    for i, outcome in backend.outcomes(fn, tasks):
        if isinstance(outcome, TrialFailed):
            raise WorkbenchError(f"a run failed ({tasks[i]}): {outcome.error}")
        out[i] = outcome
    return out


def compare_on_family(backend: Backend, family_seeds, sim_seeds: int, tuned_dir: Path = TUNED_DIR,
                      with_bound: bool = True) -> tuple[list[dict], dict[int, float]]:
    """(one row per controller x family seed x sim seed, {family seed: optimum area}) on ``backend``."""
    tasks = [{"controller": c, "family_seed": int(f), "sim_seed": s, "tuned_dir": str(tuned_dir)}
             for f in family_seeds for c in controller_names() for s in range(sim_seeds)]
    rows = _gather(backend, run_task, tasks)
    bounds = dict(zip(family_seeds, _gather(backend, bound_task, list(family_seeds)))) if with_bound else {}
    return rows, bounds


def report(rows: list[dict], bounds: dict[int, float]) -> str:
    """The markdown tables of the module doc."""
    names = [c for c in controller_names() if any(r["controller"] == c for r in rows)]
    by = {(r["controller"], r["family_seed"], r["sim_seed"]): r for r in rows}
    seeds = sorted({r["family_seed"] for r in rows})
    sims = sorted({r["sim_seed"] for r in rows})
    jumpy = [f for f in seeds if any(j.kind == "sideways" for j in family_member(f).jumps)]

    def values(c, key, fam=None):
        return np.array([by[(c, f, s)][key] for f in (fam if fam is not None else seeds) for s in sims], dtype=float)

    def per_ref_max(c, key):
        return np.array([max(by[(c, f, s)][key] for s in sims) for f in seeds])

    lines = [f"held-out family seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} references, {len(jumpy)} with a sideways "
             f"jump) x sim seeds {sims[0]}-{sims[-1]}, each controller with its own tuned file", "",
             "| controller | mean error m | / fixed | worst run m | worst run / fixed's run | max lateral m (mean of "
             "refs, worst) | refs with jump: max lateral > fixed's | overshoot after jump m (mean, worst) | "
             "control smoothness | collisions |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    fixed_err = values("fixed", "mean_tracking_error_m")
    fixed_lat = per_ref_max("fixed", "max_lateral_error_m")
    for c in names:
        err = values(c, "mean_tracking_error_m")
        lat = per_ref_max(c, "max_lateral_error_m")
        over = per_ref_max(c, "overshoot_m")
        worse_lat = sum(1 for k, f in enumerate(seeds) if f in jumpy and lat[k] > fixed_lat[k] + 1e-9)
        coll = int(sum(bool(by[(c, f, s)]["collided"]) for f in seeds for s in sims))
        lines.append(
            f"| {c} | {err.mean():.4f} | {err.mean() / fixed_err.mean():.3f} | {err.max():.4f} | "
            f"{np.max(err / fixed_err):.3f} | {lat.mean():.3f}, {lat.max():.3f} | {worse_lat} of {len(jumpy)} | "
            f"{over.mean():.3f}, {over.max():.3f} | {values(c, 'control_smoothness').mean():.3f} | {coll} |")
    if bounds:
        lines += ["", "| family seed | jumps | " + " | ".join(f"{c} mean m" for c in names)
                  + " | optimum m | adaptive: share of fixed's gap to the optimum closed |",
                  "|---|---|" + "---|" * (len(names) + 2)]
        closed = []
        for f in seeds:
            duration = np.mean([by[("fixed", f, s)]["duration_s"] for s in sims])
            floor = bounds[f] / duration
            means = {c: float(np.mean([by[(c, f, s)]["mean_tracking_error_m"] for s in sims])) for c in names}
            share = (means["fixed"] - means["adaptive"]) / (means["fixed"] - floor) if "adaptive" in means else np.nan
            closed.append(share)
            kinds = ", ".join(f"{j.kind[0]}{j.size:+.2f}" for j in family_member(f).jumps)
            lines.append(f"| {f} | {kinds} | " + " | ".join(f"{means[c]:.4f}" for c in names)
                         + f" | {floor:.4f} | {share:.2f} |")
        lines.append(f"\n(jumps: s = sideways m, h = heading rad; the adaptive law closes a median {np.median(closed):.2f} "
                     "of fixed's gap to the optimum)")
    return "\n".join(lines)
