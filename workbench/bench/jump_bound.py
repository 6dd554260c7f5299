"""How small can the mean tracking error on the ``jump`` reference be? A numerical optimum.

    python -m workbench.bench.jump_bound [--seeds 10] [--out DIR]

Issue 3 asks the adaptive law for <= 0.75 x the fixed-gain law's mean tracking error on
``jump``. Most of that error is the sideways step itself, and every controller meets it
with the same robot: this command computes the least error area the robot could
possibly leave after the step, by numerical optimal control, and sets it against the
measured controllers.

The optimum is computed with PERFECT knowledge and NO noise, slip, pulse or jitter: a
unicycle starting on the reference at the step at the reference speed, whose command
obeys the limits every controller here obeys (``limit_command``: |w| <= w_max, |dw| <=
alpha_max per period, and with ``--free-speed`` also 0 <= v <= v_max, |dv| <= a_max per
period), reaching the robot through the actuator's first-order lag, the first command
acting after the sensor latency. The decision variables are the command increments of
every control period over ``HORIZON_S``; the cost is the sum of the distance to the
reference polyline (the metric of ``workbench.sim.metrics``) times the period, minimised
by SLSQP from several starts. A local optimum can only overstate the true minimum, so
the printed floor is what an ideal controller reaches, not a guaranteed lower bound.

Prints a markdown table (mean tracking error = error area / run duration) and writes
``jump_bound.png`` (error against time after the step, optimum and controllers).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.signal

from workbench.config import Config
from workbench.core.control.references import JUMP_AT_M, builtin_reference
from workbench.core.control.registry import controller_names, make_controller
from workbench.core.control.tuned_configs import with_tuned
from workbench.core.trajectory import Trajectory
from workbench.fileio import atomic_path
from workbench.sim.metrics import project_on_polyline
from workbench.sim.tracking import run_tracking

HORIZON_S = 3.0  # long enough for any sensible controller to have settled on the new line
STARTS = 4  # SLSQP starts: a bang-bang guess and perturbations of it


@dataclass(frozen=True)
class Optimum:
    area_m_s: float  # least sum of distance x period after the step
    t_s: np.ndarray  # time after the step
    error_m: np.ndarray
    w_cmd: np.ndarray
    v_cmd: np.ndarray


def _rollout(z: np.ndarray, n: int, v0: float, x0: np.ndarray, psi0: float, period: float,
             lag: float, delay: int, free_speed: bool, block: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (n, 2), commanded w and v for the stacked increments z (no loop over periods).

    With ``block`` > 1 each increment holds for ``block`` periods (fewer decision variables)."""
    m = len(z) // (2 if free_speed else 1)
    dw = np.repeat(z[:m], block)[:n]
    w_cmd = np.cumsum(dw)
    v_cmd = v0 + np.cumsum(np.repeat(z[m:], block)[:n]) if free_speed else np.full(n, v0)
    # what the actuator makes of the commands: they act ``delay`` periods late, through the lag
    w_in = np.concatenate([np.zeros(delay), w_cmd[: n - delay]])
    v_in = np.concatenate([np.full(delay, v0), v_cmd[: n - delay]])
    w = scipy.signal.lfilter([1.0 - lag], [1.0, -lag], w_in)
    v = scipy.signal.lfilter([1.0 - lag], [1.0, -lag], v_in, zi=[lag * v0])[0]
    psi = psi0 + np.cumsum(w) * period
    xy = x0 + np.cumsum(np.column_stack([v * np.cos(psi), v * np.sin(psi)]), axis=0) * period
    return xy, w_cmd, v_cmd


def _drop_collinear(xy: np.ndarray) -> np.ndarray:
    """The polyline without interior vertices on a straight line: same distances, far fewer segments."""
    d1, d2 = xy[1:-1] - xy[:-2], xy[2:] - xy[1:-1]
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    bend = np.abs(cross) > 1e-12 * np.hypot(*d1.T) * np.hypot(*d2.T) + 1e-15
    return np.concatenate([xy[:1], xy[1:-1][bend], xy[-1:]])


def optimal_jump_response(cfg: Config, free_speed: bool = False, horizon_s: float = HORIZON_S) -> Optimum:
    """The least error area after the step of ``jump`` that the robot's limits allow (see module doc)."""
    ref = builtin_reference("jump", cfg)
    at = int(np.searchsorted(ref.x_m, JUMP_AT_M, side="right")) - 1  # last sample before the step
    return optimal_response(ref, at, cfg, free_speed=free_speed, horizon_s=horizon_s)


def optimal_response(ref: Trajectory, at: int, cfg: Config, free_speed: bool = False, horizon_s: float = HORIZON_S,
                     block: int = 1, starts: int = STARTS) -> Optimum:
    """The least error area over ``horizon_s`` from the reference's pose at sample ``at`` (a jump follows it).

    The robot starts there at the reference speed of that sample; ``block`` holds each
    command increment for that many periods (a coarser, cheaper search: its optimum is
    still a feasible command sequence, so its area is achievable, only perhaps not least).
    """
    rb = cfg.robot
    period = 1.0 / cfg.sim.control_hz
    n = int(round(horizon_s / period))
    m = -(-n // block)
    lag = math.exp(-period / rb.actuator_tau_s) if rb.actuator_tau_s > 0 else 0.0
    latency = cfg.disturbance.sensor_latency_s if cfg.disturbance.enabled else 0.0
    delay = int(math.ceil(latency / period - 1e-9))
    x0, psi0, v0 = ref.xy[at], float(ref.psi_rad[at]), float(ref.v_mps[at])
    # only the stretch the robot can reach within the horizon matters: a short polyline is a fast projection
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(ref.x_m), np.diff(ref.y_m)))])
    reach = (rb.v_max_mps if free_speed else v0) * horizon_s + 1.0
    lo_i = int(np.searchsorted(arc, arc[at] - 1.0))
    hi_i = int(np.searchsorted(arc, arc[at] + reach)) + 2
    polyline = _drop_collinear(ref.xy[lo_i:hi_i])

    def area(z: np.ndarray) -> float:
        xy, _, _ = _rollout(z, n, v0, x0, psi0, period, lag, delay, free_speed, block)
        return float(project_on_polyline(xy, polyline).distance_m.sum() * period)

    dw, dv = rb.alpha_max_radps2 * period, rb.a_max_mps2 * period
    bounds = [(-dw, dw)] * m + ([(-dv, dv)] * m if free_speed else [])
    constraints = [{"type": "ineq", "fun": lambda z: rb.w_max_radps - np.abs(np.cumsum(np.repeat(z[:m], block)[:n]))}]
    if free_speed:
        constraints.append({"type": "ineq", "fun": lambda z: rb.v_max_mps - (v0 + np.cumsum(np.repeat(z[m:], block)[:n]))})
        constraints.append({"type": "ineq", "fun": lambda z: v0 + np.cumsum(np.repeat(z[m:], block)[:n])})
    # start: turn towards the new line, counter-steer, straighten (a bang-bang lane change)
    guess = np.zeros(len(bounds))
    q = max(1, int(0.4 / period / block))
    guess[:q], guess[q : 3 * q], guess[3 * q : 4 * q] = 0.8 * dw, -0.8 * dw, 0.8 * dw
    ahead = ref.xy[min(at + 1, len(ref) - 1)] - x0
    if math.cos(psi0) * ahead[1] - math.sin(psi0) * ahead[0] < 0:  # the new line lies to the right
        guess[:m] = -guess[:m]
    rng = np.random.default_rng(0)
    best = None
    for k in range(starts):
        z0 = guess + (rng.normal(0.0, 0.1 * dw, len(guess)) if k else 0.0)
        z0 = np.clip(z0, [b[0] for b in bounds], [b[1] for b in bounds])
        res = scipy.optimize.minimize(area, z0, bounds=bounds, constraints=constraints, method="SLSQP",
                                      options={"maxiter": 500})
        if best is None or res.fun < best.fun:
            best = res
    xy, w_cmd, v_cmd = _rollout(best.x, n, v0, x0, psi0, period, lag, delay, free_speed, block)
    err = project_on_polyline(xy, polyline).distance_m
    return Optimum(float(best.fun), np.arange(1, n + 1) * period, err, w_cmd, v_cmd)


def measured_runs(cfg: Config, controller: str, seeds: int):
    """Tracking runs of a controller with its tuned parameters on ``jump``, one per seed."""
    c = with_tuned(cfg, controller)
    ref = builtin_reference("jump", c)
    return ref, [run_tracking(ref, make_controller(controller, c), c, seed=s) for s in range(seeds)]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10, help="sim seeds 0..N-1 of the measured controllers (default 10)")
    p.add_argument("--out", default=".", help="directory for jump_bound.png (default: here)")
    args = p.parse_args()
    cfg = Config()
    rows, curves = [], {}
    durations = []
    for controller in controller_names():
        ref, runs = measured_runs(cfg, controller, args.seeds)
        errors = [project_on_polyline(np.column_stack([r.x_m, r.y_m]), ref.xy).distance_m for r in runs]
        durations += [len(e) / cfg.sim.control_hz for e in errors]
        mean_error = float(np.mean([e.mean() for e in errors]))
        if controller == "fixed":
            fixed = mean_error
        rows.append((f"{controller} (tuned, default disturbances, mean of {args.seeds} seeds)", mean_error))
        start = [int(np.argmax(r.x_m > JUMP_AT_M)) for r in runs]
        n = int(HORIZON_S * cfg.sim.control_hz)
        curves[controller] = np.mean([e[i : i + n] for e, i in zip(errors, start) if len(e) >= i + n], axis=0)
    duration = float(np.mean(durations))
    for free_speed in (False, True):
        opt = optimal_jump_response(cfg, free_speed=free_speed)
        label = "optimum, perfect knowledge, no noise" + (", speed free within limits" if free_speed else ", reference speed")
        rows.append((label, opt.area_m_s / duration))
        curves[label] = opt.error_m
    print("| jump reference | mean tracking error m | / fixed-gain |")
    print("|---|---|---|")
    for label, value in rows:
        print(f"| {label} | {value:.4f} | {value / fixed:.3f} |")
    print(f"\n(optimum mean = its error area after the step / the runs' mean duration {duration:.2f} s)")
    _plot(curves, cfg.sim.control_hz, Path(args.out) / "jump_bound.png")


def _plot(curves: dict[str, np.ndarray], control_hz: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, err in curves.items():
        ax.plot(np.arange(len(err)) / control_hz, err, label=label, lw=2.0 if label.startswith("optimum") else 1.2,
                ls="--" if label.startswith("optimum") else "-")
    ax.set_xlabel("time after the step, s")
    ax.set_ylabel("distance to the reference, m")
    ax.set_title("jump: controllers (mean over seeds) and the optimum")
    ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
