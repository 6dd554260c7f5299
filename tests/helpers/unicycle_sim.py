"""A kinematic unicycle with first-order actuator lag, for controller tests (no pymunk)."""

import math

import numpy as np

from workbench.core.types import RobotState


def simulate(ctrl, reference, cfg, duration_s, start=(0.0, 0.0, 0.0), v0=0.0, yaw_disturbance_radps=0.0,
             lateral_drift_mps=0.0, replace_at_s=None, replacement=None):
    """Run ``ctrl`` for ``duration_s``; returns dict of arrays (t, x, y, psi, v_cmd, w_cmd) and telemetry rows."""
    T = 1.0 / cfg.sim.control_hz
    sub = 5
    h = T / sub
    tau = cfg.robot.actuator_tau_s
    lag = 1.0 - math.exp(-h / tau) if tau > 0 else 1.0
    x, y, psi = start
    v, w = v0, 0.0
    state = ctrl.initial_state(reference)
    ref = reference
    out = {k: [] for k in ("t", "x", "y", "psi", "v_cmd", "w_cmd")}
    tele = []
    for k in range(int(round(duration_s / T))):
        t = k * T
        if replace_at_s is not None and t >= replace_at_s and ref is reference:
            ref = replacement
        cmd, state = ctrl.step(state, RobotState(t, x, y, psi, v, w), ref)
        for key, val in zip(out, (t, x, y, psi, cmd.v_mps, cmd.w_radps)):
            out[key].append(val)
        tele.append(state.telemetry())
        for _ in range(sub):
            v += lag * (cmd.v_mps - v)
            w += lag * (cmd.w_radps - w)
            x += h * (v * math.cos(psi) - lateral_drift_mps * math.sin(psi))
            y += h * (v * math.sin(psi) + lateral_drift_mps * math.cos(psi))
            psi += h * (w + yaw_disturbance_radps)
    arrays = {k: np.array(v) for k, v in out.items()}
    arrays.update({key: np.array([row[key] for row in tele]) for key in tele[0]})
    return arrays


def constant_speed_line(length_m=30.0, v=0.8, ds=0.02, y0=0.0):
    from workbench.core.trajectory import Trajectory

    s = np.arange(0.0, length_m, ds)
    n = len(s)
    return Trajectory(s / v, s, np.full(n, y0), np.zeros(n), np.full(n, v), np.zeros(n))
