"""Cost of one controller step (the 50 Hz budget is 20 ms; targets: tracker <= 0.2 ms, MPC <= 5 ms).

    python -m workbench.bench.controller_timing [--calls 1000] [--reference s-curve]

Each controller (with its tuned parameters where ``tuned/`` has them) steps ``--calls``
times along a built-in reference from sensed states a few samples ahead of the reference
with 2 cm / 0.02 rad of seeded noise; prints the median, 95th percentile and maximum of
the per-call wall time. A command, not a test: no thresholds here.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from workbench.config import Config
from workbench.core.control.references import builtin_reference
from workbench.core.control.registry import controller_names, make_controller
from workbench.core.control.tuned_configs import tuned_path, with_tuned
from workbench.core.types import RobotState


def step_times_ms(name: str, reference_name: str, calls: int, seed: int = 0) -> np.ndarray:
    cfg = Config()
    if tuned_path(name).exists():
        cfg = with_tuned(cfg, name)
    ref = builtin_reference(reference_name, cfg)
    ctrl = make_controller(name, cfg)
    state = ctrl.initial_state(ref)
    rng = np.random.default_rng(seed)
    period_s = 1.0 / cfg.sim.control_hz
    times = np.empty(calls)
    for k in range(calls):
        i = min(k + 5, len(ref) - 1)
        noise = rng.normal(0.0, 0.02, 3)
        robot = RobotState(k * period_s, ref.x_m[i] + noise[0], ref.y_m[i] + noise[1], ref.psi_rad[i] + noise[2], ref.v_mps[i], 0.0)
        t0 = time.perf_counter()
        _, state = ctrl.step(state, robot, ref)
        times[k] = time.perf_counter() - t0
    return times * 1e3


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=1000)
    p.add_argument("--reference", default="s-curve")
    args = p.parse_args()
    print(f"{'controller':10s} {'median ms':>10s} {'p95 ms':>8s} {'max ms':>8s}   ({args.calls} calls, {args.reference})")
    for name in controller_names():
        t = step_times_ms(name, args.reference, args.calls)
        print(f"{name:10s} {np.median(t):10.3f} {np.percentile(t, 95):8.3f} {t.max():8.3f}")


if __name__ == "__main__":
    main()
