"""The fuzzy gain scheduler of Table 2: (e_n, ec_n) -> gain correction Delta lambda.

Five labels NB NM ZO PM PB with triangular memberships centred at -1, -0.5, 0, 0.5, 1
(inputs clipped to [-1, 1]), the 25 rules of Table 2, min (AND) inference and
weighted-average (singleton centroid) defuzzification. At a label centre exactly one rule
fires fully, so the output is that rule's consequent centre::

    infer(np.array([-1.0]), np.array([-1.0]))       # -> array([1.0])  (row NB, col NB: PB)
    dl = infer(e_n, ec_n)                           # vectorised over channels

Sign convention (how the table's signs become gain increments). Table 2 is anti-diagonal
(PB,PB -> NB): its output has the sign of a *correction* opposing (e + ec). A feedback
gain must instead grow when the error is large or growing, whatever its sign. The tracker
therefore feeds each channel (y, psi, v) with

    e_n  = -|e| / e_scale            (in [-1, 0]: NB = large error, ZO = no error)
    ec_n = -(d|e|/dt) / ec_scale     (NB = error magnitude growing fast, PB = shrinking fast)

and uses the output as Delta lambda > 0 = "increase the gain". Read through that
mapping, Table 2 says: large or growing error -> increase (PB/PM), small and steady ->
hold (ZO), small and shrinking -> relax (NM). That is the paper's reading too: "when the
error is already close to zero and the change rate is small, the output falls back to
near zero". See :func:`gain_scheduler_inputs`; with ``fuzzy.relax_in_steady_state = true``
(off by default) e_n spans the whole table, so that small steady errors (sensor noise)
also lower the gains below their PSO values.

By default (``fuzzy.per_channel = false``) the tracker draws ONE correction factor from
the lateral error e_y and lets the diagonal Lambda of eq. 6 scale it per gain; with
``per_channel = true`` each gain gets its own inference from its own error channel.
"""

from __future__ import annotations

import numpy as np

LABELS = ("NB", "NM", "ZO", "PM", "PB")
CENTRES = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
_HALF_WIDTH = 0.5

# Table 2: rows ec_n NB..PB, columns e_n NB..PB (label names, as printed in the paper).
TABLE2 = (
    ("PB", "PB", "PM", "PM", "ZO"),
    ("PB", "PM", "PM", "ZO", "ZO"),
    ("PM", "PM", "ZO", "NM", "NM"),
    ("ZO", "ZO", "NM", "NM", "NB"),
    ("ZO", "NM", "NM", "NB", "NB"),
)
# consequent centres of the rules, same layout
RULE_CENTRES = np.array([[CENTRES[LABELS.index(lab)] for lab in row] for row in TABLE2])


def memberships(x: np.ndarray) -> np.ndarray:
    """Triangular memberships of the five labels, shape (len(x), 5); input clipped to [-1, 1]."""
    x = np.clip(np.asarray(x, dtype=float), -1.0, 1.0)
    return np.maximum(0.0, 1.0 - np.abs(x[:, None] - CENTRES[None, :]) / _HALF_WIDTH)


def infer(e_n: np.ndarray, ec_n: np.ndarray) -> np.ndarray:
    """Delta lambda in [-1, 1] for each pair (e_n[i], ec_n[i]) by Table 2.

    >>> infer(np.array([0.0, -0.5]), np.array([0.0, 0.0]))   # ZO/ZO -> ZO, NM/ZO -> PM
    array([0. , 0.5])
    """
    mu_e = memberships(np.atleast_1d(e_n))
    mu_ec = memberships(np.atleast_1d(ec_n))
    # firing strength of rule (row r = ec label, column c = e label): min of the two
    w = np.minimum(mu_ec[:, :, None], mu_e[:, None, :])
    num = (w * RULE_CENTRES).sum(axis=(1, 2))
    den = w.sum(axis=(1, 2))
    # with overlapping triangles at least one rule always fires, den >= 0.25
    return num / den


def gain_scheduler_inputs(
    abs_error: np.ndarray, abs_error_rate: np.ndarray, e_scale: float, ec_scale: float, centred: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(e_n, ec_n) from error magnitudes and their rates, by the sign convention above.

    ``centred`` (``fuzzy.relax_in_steady_state``) maps |e| in [0, e_scale] onto the whole
    of [1, -1]: e_n = 1 - 2|e|/e_scale. Then no error is the PB column of Table 2 (steady:
    NM, relax the gains; shrinking: NB), |e| = e_scale/2 is ZO (hold), and |e| >= e_scale
    is NB (steady: PM, growing: PB). The gains move both ways around their PSO values.

        gain_scheduler_inputs(0.0, 0.0, 0.3, 1.0, centred=True)    # -> (1.0, -0.0): PB column
    """
    ec_n = -np.asarray(abs_error_rate) / ec_scale
    if centred:
        return 1.0 - 2.0 * np.asarray(abs_error) / e_scale, ec_n
    return -np.asarray(abs_error) / e_scale, ec_n
