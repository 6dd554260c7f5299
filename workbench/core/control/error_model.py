"""The linear tracking-error model of eq. 2 and 3, and the Lyapunov matrix of eq. 7.

The error e = [e_y, e_psi, e_v] of a unicycle about its reference at period T with a
first-order speed lag tau, the gain matrix K of the feedback u = -K e, and the P for
which e'Pe decreases along the nominal closed loop. The adaptive tracker, the MPC and
the gain certificate all reason on this one model.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg


def speed_lag_factor(period_s: float, tau_s: float) -> float:
    """a = exp(-T/tau): the part of a speed error left after one period of first-order lag."""
    return math.exp(-period_s / tau_s) if tau_s > 1e-9 else 0.0


def error_model(v_ref: float, kappa_ref: float, period_s: float, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """A_k (3x3), B_k (3x2) of eq. 2 for u = [w - v_ref*kappa_ref, v - v_ref].

    >>> A, B = error_model(1.0, 0.0, 0.02, 0.1)
    """
    T = period_s
    a = speed_lag_factor(T, tau_s)
    A = np.array([[1.0, T * v_ref, 0.0], [0.0, 1.0, -T * kappa_ref], [0.0, 0.0, a]])
    B = np.array([[0.5 * T * T * v_ref, 0.0], [T, 0.0], [0.0, 1.0 - a]])
    return A, B


def gain_matrix(k_y: float, k_psi: float, k_v: float) -> np.ndarray:
    """K of eq. 3 for the error order [e_y, e_psi, e_v] and inputs [u_w, u_v]."""
    return np.array([[k_y, k_psi, 0.0], [0.0, 0.0, k_v]])


def lyapunov_p(k_nom, v_nom: float, period_s: float, tau_s: float) -> np.ndarray:
    """P of eq. 7: the solution of A_cl' P A_cl - P = -I for the nominal closed loop at v_nom.

    With it, e'Pe strictly decreases along the linearised nominal loop, so V_k of eq. 7 is
    a genuine Lyapunov function there and a useful convergence monitor elsewhere.
    """
    A, B = error_model(v_nom, 0.0, period_s, tau_s)
    a_cl = A - B @ gain_matrix(*k_nom)
    if np.max(np.abs(np.linalg.eigvals(a_cl))) >= 1.0:
        return np.eye(3)  # gains that do not stabilise the model: fall back to the plain norm
    return scipy.linalg.solve_discrete_lyapunov(a_cl.T, np.eye(3))
