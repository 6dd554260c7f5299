"""Baseline controllers on the same protocol as the adaptive tracker: PID and linear MPC.

    pid = PidController(cfg);  mpc = MpcController(cfg)      # or make_controller("pid", cfg)
    state = mpc.initial_state(reference)
    command, state = mpc.step(state, robot_state, reference)

The fixed-gain baseline is ``AdaptiveTracker(cfg, adaptive=False)`` (tracker.py): the
same law with scheduler and observer off.

PID: w = [w_ff] - (kp_y e_y + ki_y I_y + kd_y de_y/dt) - (kp_psi e_psi + kd_psi de_psi/dt),
v = v_ref - (kp_v e_v + ki_v I_v). Derivatives are low-passed (``pid.derivative_filter_s``);
anti-windup by clamping (``pid.integral_limit``) and by conditional integration (an
integrator does not grow while its output is saturated in the same direction). The
curvature feedforward w_ff is off by default (the classical PID baseline), on with
``pid.curvature_feedforward``.

MPC: the error model of eq. 2 (error_model.error_model), time-varying along the horizon with
the reference's v and kappa, states x_0..x_N and inputs u_0..u_{N-1} as QP variables
(sparse formulation), input bounds from the robot's v/w limits, rate bounds from its
acceleration limits, stage cost x'Qx + u'Ru + du'S du, terminal cost factor*Q. The sparse
matrices are built once; every step updates the A values (v, kappa along the horizon),
the bounds and the linear cost, and OSQP warm-starts from the last solution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from workbench.core.control.base import clip, tracking_error
from workbench.core.control.error_model import speed_lag_factor
from workbench.core.control.tracker import check_in_ranges, limit_command
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState

_NAN = float("nan")


# --- PID ----------------------------------------------------------------------------


@dataclass(frozen=True)
class PidState:
    reference: Trajectory | None
    started: bool = False
    index: int | None = None
    integral: tuple[float, float] = (0.0, 0.0)  # I_y, I_v
    d_filtered: tuple[float, float] = (0.0, 0.0)  # de_y/dt, de_psi/dt
    e_prev: tuple[float, float, float] = (0.0, 0.0, 0.0)
    command: tuple[float, float] = (0.0, 0.0)

    def telemetry(self) -> dict[str, float]:
        s = self.started
        return {
            "e_y": self.e_prev[0] if s else _NAN,
            "e_psi": self.e_prev[1] if s else _NAN,
            "e_v": self.e_prev[2] if s else _NAN,
            "i_y": self.integral[0],
            "i_v": self.integral[1],
            "V": _NAN,
        }


class PidController:
    name = "pid"

    def __init__(self, config):
        self.cfg = config
        self.p = config.pid
        check_in_ranges(config.pid, ("kp_y", "ki_y", "kd_y", "kp_psi", "kd_psi", "kp_v", "ki_v"), "pid")
        self.T = 1.0 / config.sim.control_hz
        f = self.p.derivative_filter_s
        self.d_alpha = 1.0 - math.exp(-self.T / f) if f > 0 else 1.0

    def initial_state(self, reference: Trajectory) -> PidState:
        return PidState(reference=reference)

    def step(self, state: PidState, robot_state: RobotState, reference: Trajectory):
        p, T = self.p, self.T
        replaced = reference is not state.reference
        err = tracking_error(reference, robot_state, None if replaced else state.index)
        e = (err.e_y, err.e_psi, err.e_v)
        if state.started and not replaced:
            a = self.d_alpha
            raw = ((e[0] - state.e_prev[0]) / T, (e[1] - state.e_prev[1]) / T)
            d = (state.d_filtered[0] + a * (raw[0] - state.d_filtered[0]),
                 state.d_filtered[1] + a * (raw[1] - state.d_filtered[1]))
        else:
            d = (0.0, 0.0)  # no derivative kick on the first step or on a replaced reference
        i_y, i_v = state.integral
        w_ff = err.v_ref * err.kappa_ref if p.curvature_feedforward else 0.0
        # anti-windup 1: each integral's contribution to the command is capped at integral_limit
        lim_y = p.integral_limit / p.ki_y if p.ki_y > 0 else 0.0
        lim_v = p.integral_limit / p.ki_v if p.ki_v > 0 else 0.0
        i_y_new = clip(i_y + e[0] * T, -lim_y, lim_y)
        i_v_new = clip(i_v + e[2] * T, -lim_v, lim_v)
        w_raw = w_ff - (p.kp_y * e[0] + p.ki_y * i_y_new + p.kd_y * d[0]) - (p.kp_psi * e[1] + p.kd_psi * d[1])
        v_raw = err.v_ref - (p.kp_v * e[2] + p.ki_v * i_v_new)
        rb = self.cfg.robot
        # anti-windup 2: conditional integration while the output saturates
        if abs(w_raw) > rb.w_max_radps and (w_raw > 0) == (-e[0] > 0):
            i_y_new = i_y  # saturated in the direction the integral pushes: hold it
        if (v_raw > rb.v_max_mps and -e[2] > 0) or (v_raw < 0.0 and -e[2] < 0):
            i_v_new = i_v
        prev = state.command if state.started else (robot_state.v_mps, robot_state.w_radps)
        v_cmd, w_cmd = limit_command(v_raw, w_raw, prev, rb, T)
        new = PidState(reference=reference, started=True, index=err.index, integral=(i_y_new, i_v_new),
                       d_filtered=d, e_prev=e, command=(v_cmd, w_cmd))
        return Command(v_cmd, w_cmd), new


# --- MPC ----------------------------------------------------------------------------


@dataclass(frozen=True)
class MpcState:
    reference: Trajectory | None
    started: bool = False
    index: int | None = None
    e: tuple[float, float, float] = (_NAN, _NAN, _NAN)
    command: tuple[float, float] = (0.0, 0.0)
    solve_status: str = ""
    iterations: int = 0

    def telemetry(self) -> dict[str, float]:
        return {"e_y": self.e[0], "e_psi": self.e[1], "e_v": self.e[2], "V": _NAN,
                "qp_iterations": float(self.iterations), "qp_ok": float(self.solve_status.startswith("solved"))}


class MpcController:
    """Linear MPC; see the module docstring. The OSQP workspace lives in the controller
    object (it is solver memory, not tracking state): use one controller per episode."""

    name = "mpc"

    def __init__(self, config):
        self.cfg = config
        m = config.mpc
        self.N = N = m.horizon
        self.T = T = 1.0 / config.sim.control_hz
        self.a_v = a = speed_lag_factor(T, config.robot.actuator_tau_s)
        nx, nu = 3, 2
        self.nx, self.nu = nx, nu
        self.n_x = nx * (N + 1)
        self.n_var = self.n_x + nu * N
        # ---- cost: sum_{k=1..N} x'Qx (terminal x factor) + sum u'Ru + sum du'S du
        q = np.array([m.q_y, m.q_psi, m.q_v])
        Qd = np.concatenate([np.zeros(nx)] + [q] * (N - 1) + [q * m.terminal_factor])
        R = np.array([m.r_w, m.r_v])
        S = np.array([m.rd_w, m.rd_v])
        # du'S du couples u_k and u_{k-1}: build D (difference operator) and add D'SD
        D = sp.eye(nu * N, format="lil")
        for k in range(1, N):
            for j in range(nu):
                D[k * nu + j, (k - 1) * nu + j] = -1.0
        D = D.tocsc()
        Su = sp.diags(np.tile(S, N))
        Pu = sp.diags(np.tile(R, N)) + D.T @ Su @ D
        P = sp.block_diag([sp.diags(Qd), Pu], format="csc")
        self.P = sp.triu(2.0 * P, format="csc")
        self.S = S
        # ---- constraints: x_0 = e; x_{k+1} - A_k x_k - B_k u_k = 0; u bounds; rate bounds
        rows, cols, vals = [], [], []
        self._a_slots: list[tuple[int, int, str, int]] = []  # (row, col, kind, k)

        def add(r, c, v, kind=None, k=0):
            rows.append(r)
            cols.append(c)
            vals.append(v)
            if kind:
                self._a_slots.append((len(vals) - 1, kind, k))

        for i in range(nx):
            add(i, i, 1.0)
        def xi(k, i):
            return k * nx + i

        def ui(k, j):
            return self.n_x + k * nu + j

        for k in range(N):
            r0 = nx * (k + 1)
            for i in range(nx):
                add(r0 + i, xi(k + 1, i), 1.0)
            # -A_k entries
            add(r0 + 0, xi(k, 0), -1.0)
            add(r0 + 0, xi(k, 1), -1.0, "Tv", k)  # -T v_k (value set each step)
            add(r0 + 1, xi(k, 1), -1.0)
            add(r0 + 1, xi(k, 2), -1.0, "Tk", k)  # +T kappa_k
            add(r0 + 2, xi(k, 2), -a)
            # -B_k entries
            add(r0 + 0, ui(k, 0), -1.0, "TTv", k)  # -T^2/2 v_k
            add(r0 + 1, ui(k, 0), -T)
            add(r0 + 2, ui(k, 1), -(1.0 - a))
        n_eq = nx * (N + 1)
        for k in range(N):
            for j in range(nu):
                add(n_eq + k * nu + j, ui(k, j), 1.0)
        n_box = n_eq + nu * N
        for k in range(N):
            for j in range(nu):
                add(n_box + k * nu + j, ui(k, j), 1.0)
                if k > 0:
                    add(n_box + k * nu + j, ui(k - 1, j), -1.0)
        self.n_con = n_box + nu * N
        A = sp.csc_matrix((vals, (rows, cols)), shape=(self.n_con, self.n_var))
        # map each time-varying coo entry to its position in A.data (CSC order)
        A_coo_order = np.lexsort((np.array(rows), np.array(cols)))
        pos = np.empty(len(vals), dtype=np.int64)
        pos[A_coo_order] = np.arange(len(vals))
        assert A.nnz == len(vals), "duplicate entries in the MPC constraint matrix"
        self.A_data = A.data.copy()
        self._slot_pos = {kind: np.array([pos[s] for s, kd, k in self._a_slots if kd == kind]) for kind in ("Tv", "Tk", "TTv")}
        self.n_eq, self.n_box = n_eq, n_box
        self.A = A
        self.solver = osqp.OSQP()
        self.l = np.zeros(self.n_con)
        self.u = np.zeros(self.n_con)
        self.q = np.zeros(self.n_var)
        self._setup_done = False
        self._settings = dict(verbose=False, warm_starting=True, polishing=False, eps_abs=m.eps, eps_rel=m.eps,
                              max_iter=m.max_iter, check_termination=10, adaptive_rho=True)

    def initial_state(self, reference: Trajectory) -> MpcState:
        return MpcState(reference=reference)

    def _horizon_reference(self, reference: Trajectory, index: int) -> tuple[np.ndarray, np.ndarray]:
        t = reference.t_s[index] + self.T * np.arange(self.N + 1)
        j = np.minimum(np.searchsorted(reference.t_s, t), len(reference) - 1)
        return reference.v_mps[j], reference.kappa_1pm[j]

    def step(self, state: MpcState, robot_state: RobotState, reference: Trajectory):
        N, nu, T = self.N, self.nu, self.T
        rb = self.cfg.robot
        replaced = reference is not state.reference
        err = tracking_error(reference, robot_state, None if replaced else state.index)
        e = np.array([err.e_y, err.e_psi, err.e_v])
        v_h, k_h = self._horizon_reference(reference, err.index)
        v_k, k_k = v_h[:N], k_h[:N]
        # time-varying model values
        self.A_data[self._slot_pos["Tv"]] = -T * v_k
        self.A_data[self._slot_pos["Tk"]] = T * k_k
        self.A_data[self._slot_pos["TTv"]] = -0.5 * T * T * v_k
        # equality rows: x_0 = e, dynamics = 0
        self.l[: self.n_eq] = 0.0
        self.u[: self.n_eq] = 0.0
        self.l[:3] = e
        self.u[:3] = e
        # absolute command bounds -> bounds on the deviations u = [w - w_ff, v - v_ref]
        w_ff = v_k * k_k
        lo_box = np.column_stack([-rb.w_max_radps - w_ff, -v_k]).ravel()
        hi_box = np.column_stack([rb.w_max_radps - w_ff, rb.v_max_mps - v_k]).ravel()
        self.l[self.n_eq : self.n_box] = lo_box
        self.u[self.n_eq : self.n_box] = hi_box
        # rate bounds on absolute commands: |(u_k + ff_k) - (u_{k-1} + ff_{k-1})| <= rate * T
        rate = np.array([rb.alpha_max_radps2 * T, rb.a_max_mps2 * T])
        ff = np.column_stack([w_ff, v_k])
        prev_cmd = np.array(state.command[::-1]) if state.started else np.array([robot_state.w_radps, robot_state.v_mps])
        dff = np.empty((N, nu))
        dff[0] = prev_cmd - ff[0]  # u_0 - (prev - ff_0)
        dff[1:] = ff[:-1] - ff[1:]
        # row k: u_k - u_{k-1} in [-rate + dff_k, rate + dff_k]; row 0: u_0 in [-rate + dff_0, ...]
        self.l[self.n_box :] = (-rate + dff).ravel()
        self.u[self.n_box :] = (rate + dff).ravel()
        # keep bounds consistent when the previous command lies outside the new box
        self.l[self.n_box :] = np.minimum(self.l[self.n_box :], self.u[self.n_box :])
        # linear cost of the first increment: S (u_0 - u_prev)^2 with u_prev = prev - ff_0
        self.q[:] = 0.0
        u_prev = dff[0]
        self.q[self.n_x : self.n_x + nu] = -2.0 * self.S * u_prev
        if not self._setup_done:
            A = self.A.copy()
            A.data = self.A_data.copy()
            self.solver.setup(self.P, self.q, A, self.l, self.u, **self._settings)
            self._setup_done = True
        else:
            self.solver.update(q=self.q, l=self.l, u=self.u, Ax=self.A_data)
        res = self.solver.solve(raise_error=False)
        status = str(res.info.status)
        if res.x is None or not np.all(np.isfinite(res.x)):
            u0 = np.zeros(nu)
        else:
            u0 = res.x[self.n_x : self.n_x + nu]
        w_cmd = float(w_ff[0] + u0[0])
        v_cmd = float(v_k[0] + u0[1])
        prev = state.command if state.started else (robot_state.v_mps, robot_state.w_radps)
        v_cmd, w_cmd = limit_command(v_cmd, w_cmd, prev, rb, T)  # QP tolerance: enforce exactly
        new = MpcState(reference=reference, started=True, index=err.index, e=tuple(float(x) for x in e),
                       command=(v_cmd, w_cmd), solve_status=status, iterations=int(res.info.iter))
        return Command(v_cmd, w_cmd), new
