"""A gain box in which eq. 7's quadratic part cannot grow, whatever the scheduler does inside it.

    box = certified_box(k_nom, k_lo, k_hi, P, period_s, tau_s, v_max)
    box.k_lo, box.k_hi        # the scheduler's band, shrunk until certified
    box.v_lo, box.v_hi        # reference speeds over which the certificate holds

On the error model of eq. 2 with u = -K e, V = e'Pe decreases in one period iff
M = A_cl' P A_cl - P is negative definite, A_cl = A(v, kappa) - B(v) G(K). A_cl is affine
in each of K, v and kappa separately, so M is matrix-convex in each of them and its
largest eigenvalue is convex in each: if M < 0 at every corner of the box
[K_lo, K_hi] x [v_lo, v_hi] x [-KAPPA_MAX, KAPPA_MAX], it is negative on the whole box.
Then V decreases along the model for ANY sequence of gains in [K_lo, K_hi], the fuzzy
scheduler's included: gain scheduling within the box cannot destabilise a loop that the
fixed gains stabilise with this P (common quadratic Lyapunov function, arbitrary switching).

The speed interval is where the fixed gains themselves are certified (grown from the
speed P was computed at); the band is halved until all corners pass. Outside the speed
interval the tracker holds its gains at the fixed ones.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from workbench.core.control.error_model import error_model, gain_matrix

KAPPA_MAX_1PM = 2.0  # the sharpest reference the family draws (a 1 m arc, offset 0.5 m inwards)
_MARGIN = 1e-9
_SPEED_STEPS = 24
_HALVINGS = 8


@dataclass(frozen=True)
class GainBox:
    k_lo: tuple[float, float, float]
    k_hi: tuple[float, float, float]
    v_lo: float
    v_hi: float


def _decreases(k, v: float, kappa: float, P: np.ndarray, period_s: float, tau_s: float) -> bool:
    A, B = error_model(v, kappa, period_s, tau_s)
    a_cl = A - B @ gain_matrix(*k)
    return float(np.linalg.eigvalsh(a_cl.T @ P @ a_cl - P).max()) < -_MARGIN


def _corners_decrease(k_lo, k_hi, v_lo, v_hi, P, period_s, tau_s) -> bool:
    return all(
        _decreases(k, v, kappa, P, period_s, tau_s)
        for k in itertools.product(*zip(k_lo, k_hi))
        for v in (v_lo, v_hi)
        for kappa in (-KAPPA_MAX_1PM, KAPPA_MAX_1PM)
    )


def certified_box(k_nom, k_lo, k_hi, P: np.ndarray, period_s: float, tau_s: float, v_nom: float,
                  v_max: float) -> GainBox:
    """The certified part of the band [k_lo, k_hi] around ``k_nom`` (see the module doc)."""
    k_nom = tuple(float(k) for k in k_nom)
    speeds = np.linspace(0.05 * v_max, v_max, _SPEED_STEPS)
    ok = np.array([_corners_decrease(k_nom, k_nom, v, v, P, period_s, tau_s) for v in speeds])
    i = int(np.argmin(np.abs(speeds - v_nom)))
    if not ok[i]:  # the fixed gains are not certified even where P was computed: schedule nothing
        return GainBox(k_nom, k_nom, 0.0, 0.0)
    lo_i, hi_i = i, i
    while lo_i > 0 and ok[lo_i - 1]:
        lo_i -= 1
    while hi_i < len(speeds) - 1 and ok[hi_i + 1]:
        hi_i += 1
    v_lo, v_hi = float(speeds[lo_i]), float(speeds[hi_i])
    lo, hi = np.array(k_lo, dtype=float), np.array(k_hi, dtype=float)
    nom = np.array(k_nom)
    for _ in range(_HALVINGS):
        if _corners_decrease(tuple(lo), tuple(hi), v_lo, v_hi, P, period_s, tau_s):
            return GainBox(tuple(lo), tuple(hi), v_lo, v_hi)
        lo, hi = nom - 0.5 * (nom - lo), nom + 0.5 * (hi - nom)
    return GainBox(k_nom, k_nom, v_lo, v_hi)
