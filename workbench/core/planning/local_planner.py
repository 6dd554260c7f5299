"""The velocity-space local planner of eq. 11: G(v, w) = a*H + b*V + c*D + d*T.

    lp = plan_local((x, y, psi), v, w, fields, config, target_xy=goal,
                    reference_xy=ref.xy, reference_psi=ref.psi_rad, movers=movers)
    lp.command            # Command(v_mps, w_radps) of the best rollout (or the fallback)
    lp.rollouts[lp.best]  # (steps + 1, 3) x, y, psi at t = 0, dt, ..., horizon

One call, all candidates at once (no Python loop over rollouts):

1. Dynamic window: v in [v - a_max*dt, v + a_max*dt] clipped to [0, v_max], w in
   [w - alpha_max*dt, w + alpha_max*dt] clipped to [-w_max, w_max], with dt the
   planning period ``dt_window_s`` (0.05 s); ``v_samples`` x ``w_samples`` (7 x 9) evenly
   spaced pairs.
2. Rollouts: each pair held for ``horizon_s`` (2.0 s); exact unicycle arcs (closed form),
   reported at ``rollout_dt_s`` and checked on a finer time grid whose points are at most
   half a cell apart. Shape (63, steps + 1, 3); point 0 is the current pose.
3. Clearance of a rollout = the minimum over its points and times of
   - static: ``fields.clearance_m`` of the cell holding the robot centre, i.e. the EDT
     distance from that cell's centre to the centre of the nearest *occupied* (not
     inflated) cell; nothing is subtracted for the robot body (the paper's 0.45 m
     threshold is measured from the centre, and the 0.35 m inflation is not re-applied);
   - movers: distance from the robot centre to each mover's predicted centre at the same
     time (constant velocity), minus the mover's radius.
4. Rejection: a rollout is valid when its clearance is >= ``min_safety_m`` (0.45 m).
   Recovery rule: if the robot is *already* closer than that (a disturbance pushed it in),
   no rollout can be safe; rollouts whose clearance never drops below the current one
   (moving away or along) are then valid, so the robot can back out instead of freezing.
   A safe rollout therefore always wins over an unsafe one.
5. Terms, raw values >= 0, each normalised as DWA usually does: divided by its sum over
   the valid candidates (term_i / sum_j term_j), not min-max scaled: inside a 0.05 s
   window the candidates differ by centimetres, and min-max would blow a 1 cm clearance
   difference up to the full [0, 1] range (a robot at rest would then refuse to start).
   H = 1 - |heading error at the rollout end w.r.t. the bearing to the target| / pi;
   V = v / v_max; D = min(clearance, ``clearance_cap_m``) (far obstacles do not matter);
   T = mean of the normalised closeness 1 / (1 + e / 0.25 m), e the distance from the
   rollout's end to the reference polyline, and the normalised alignment
   1 - |heading error at the end w.r.t. the reference direction there| / pi;
   d = 0 when there is no reference.
6. Fallback when nothing is valid: ``best = -1`` and the command brakes as hard as the
   window allows (v = lowest v of the window) and turns with the w of the window whose
   braking rollout keeps the largest clearance (stop / rotate away).

The target of H is ``target_xy``; when it is None the point ``lookahead_m`` ahead of the
closest reference point is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench.core.geometry import wrap_angle
from workbench.core.maps.fields import StaticFields
from workbench.core.types import Command
from workbench.core.validity import validity_checker

# Reference segments kept for the T term (the reference window is decimated to this).
_MAX_REF_SEGMENTS = 24
# Distance at which the closeness of T has halved (a tracking-error scale).
_REFERENCE_SCALE_M = 0.25


@dataclass(frozen=True, eq=False)
class LocalPlan:
    rollouts: np.ndarray  # (K, steps + 1, 3) x, y, psi at t = 0, dt, ..., horizon
    samples_vw: np.ndarray  # (K, 2) the (v, w) of each rollout
    scores: np.ndarray  # (K,) G of eq. 11; -inf where rejected
    valid: np.ndarray  # (K,) bool
    best: int  # index of the chosen rollout, -1 when none is valid
    command: Command
    clearance_m: np.ndarray  # (K,) minimum clearance (static and movers) along each rollout
    terms: dict = field(default_factory=dict)  # normalised H, V, D, T, each (K,)
    recovering: bool = False  # the robot started inside the safety distance
    dt_s: float = 0.1  # time between rollout points


def _window(v, w, config, dt_s):
    r = config.robot
    v_lo, v_hi = v - r.a_max_mps2 * dt_s, v + r.a_max_mps2 * dt_s
    w_lo, w_hi = w - r.alpha_max_radps2 * dt_s, w + r.alpha_max_radps2 * dt_s
    # Clip to the limits; a measured velocity outside them collapses the window to the limit.
    v_lo, v_hi = min(max(v_lo, 0.0), r.v_max_mps), min(max(v_hi, 0.0), r.v_max_mps)
    w_lo, w_hi = min(max(w_lo, -r.w_max_radps), r.w_max_radps), min(max(w_hi, -r.w_max_radps), r.w_max_radps)
    return v_lo, v_hi, w_lo, w_hi


def unicycle_rollouts(pose_xyp, v: np.ndarray, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Exact poses (K, len(t), 3) of constant (v[k], w[k]) from ``pose_xyp`` at times ``t``."""
    x0, y0, p0 = (float(c) for c in pose_xyp)
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    psi = p0 + w * t[None, :]
    straight = np.abs(w) < 1e-9
    w_safe = np.where(straight, 1.0, w)
    # Arc: x = x0 + v/w (sin psi - sin p0); the straight limit is x0 + v t cos p0.
    x = np.where(straight, x0 + v * t * math.cos(p0), x0 + v / w_safe * (np.sin(psi) - math.sin(p0)))
    y = np.where(straight, y0 + v * t * math.sin(p0), y0 - v / w_safe * (np.cos(psi) - math.cos(p0)))
    return np.stack([x, y, psi], axis=-1)


def _normalise(x: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Each candidate's share of the term's sum over the valid candidates (x >= 0).

    The usual DWA normalisation (term_i / sum_j term_j). Unlike min-max scaling it keeps
    small differences small: rollouts 1 cm apart in clearance do not get 0 and 1.
    """
    total = x[valid].sum() if valid.any() else 0.0
    if total <= 1e-12:
        return np.zeros_like(x)
    return x / total


def _reference_window(ref_xy: np.ndarray, ref_psi, xy0: np.ndarray, ahead_m: float):
    """The part of the reference near the robot: (points (S+1, 2), headings (S+1,))."""
    seg = np.diff(ref_xy, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    # Closest segment to the robot.
    rel = xy0 - ref_xy[:-1]
    u = np.clip((rel * seg).sum(axis=1) / np.maximum(seg_len**2, 1e-12), 0.0, 1.0)
    d2 = ((rel - u[:, None] * seg) ** 2).sum(axis=1)
    i0 = int(np.argmin(d2))
    arc = np.concatenate([[0.0], np.cumsum(seg_len)])
    s0 = arc[i0] + u[i0] * seg_len[i0]
    lo = max(int(np.searchsorted(arc, s0 - 0.5, side="right")) - 1, 0)
    hi = min(int(np.searchsorted(arc, s0 + ahead_m, side="left")), len(ref_xy) - 1)
    hi = max(hi, min(i0 + 1, len(ref_xy) - 1))
    idx = np.arange(lo, hi + 1)
    if len(idx) > _MAX_REF_SEGMENTS + 1:
        idx = np.unique(np.linspace(lo, hi, _MAX_REF_SEGMENTS + 1).round().astype(int))
    pts = ref_xy[idx]
    if ref_psi is not None:
        psi = np.asarray(ref_psi, dtype=float)[idx]
    else:
        d = np.diff(pts, axis=0)
        psi = np.arctan2(d[:, 1], d[:, 0]) if len(d) else np.zeros(1)
        psi = np.concatenate([psi, psi[-1:]])
    return pts, psi, (i0, s0, arc)


def _distance_to_polyline(p: np.ndarray, pts: np.ndarray):
    """Distance of points p (..., 2) to the polyline pts (S+1, 2), and the closest segment index."""
    ax, ay = pts[:-1, 0], pts[:-1, 1]
    abx, aby = pts[1:, 0] - ax, pts[1:, 1] - ay
    inv = 1.0 / np.maximum(abx * abx + aby * aby, 1e-12)
    # Components kept separate: reductions over a length-2 axis are slow in numpy.
    rx = p[..., 0, None] - ax  # (..., S)
    ry = p[..., 1, None] - ay
    u = np.clip((rx * abx + ry * aby) * inv, 0.0, 1.0)
    dx = rx - u * abx
    dy = ry - u * aby
    d2 = dx * dx + dy * dy
    k = np.argmin(d2, axis=-1)
    return np.sqrt(np.take_along_axis(d2, k[..., None], axis=-1)[..., 0]), k


def plan_local(pose_xyp, v, w, fields: StaticFields, config, target_xy=None, reference_xy=None,
               reference_psi=None, movers=(), dt_window_s: float = 0.05) -> LocalPlan:
    """Score the dynamic window's (v, w) rollouts by eq. 11 and pick the best safe one."""
    lp = config.local_planner
    rob = config.robot
    x0, y0, p0 = (float(c) for c in pose_xyp)
    v_lo, v_hi, w_lo, w_hi = _window(float(v), float(w), config, dt_window_s)
    vs = np.linspace(v_lo, v_hi, lp.v_samples)
    ws = np.linspace(w_lo, w_hi, lp.w_samples)
    vv, ww = np.meshgrid(vs, ws, indexing="ij")
    vv, ww = vv.ravel(), ww.ravel()

    steps = max(int(round(lp.horizon_s / lp.rollout_dt_s)), 1)
    dt = lp.horizon_s / steps
    # Fine time grid for the checks: points at most half a cell apart at full speed.
    res = fields.grid.resolution_m
    sub = max(int(math.ceil(max(v_hi, 1e-6) * dt / (0.5 * res))), 1)
    t_fine = np.linspace(0.0, lp.horizon_s, steps * sub + 1)
    fine = unicycle_rollouts((x0, y0, p0), vv, ww, t_fine)  # (K, F, 3)
    rollouts = fine[:, ::sub, :]

    # Clearance: static EDT at the robot centre, and predicted movers at the same times.
    clear_pts = validity_checker(fields).clearance_m(fine[..., :2])  # (K, F)
    for m in movers:
        mx = m.position_xy[0] + m.velocity_xy[0] * t_fine
        my = m.position_xy[1] + m.velocity_xy[1] * t_fine
        d = np.hypot(fine[..., 0] - mx, fine[..., 1] - my) - m.radius_m
        clear_pts = np.minimum(clear_pts, d)
    clearance = clear_pts.min(axis=1)
    now = float(clear_pts[0, 0])  # t = 0 is the same point for every rollout
    recovering = now < lp.min_safety_m
    threshold = now if recovering else lp.min_safety_m
    valid = clearance >= threshold - 1e-12

    # Heading target.
    ref = None if reference_xy is None else np.asarray(reference_xy, dtype=float).reshape(-1, 2)
    if ref is not None and len(ref) < 2:
        ref = None
    window = None
    if ref is not None:
        window = _reference_window(ref, reference_psi, np.array([x0, y0]), rob.v_max_mps * lp.horizon_s + 1.0)
    if target_xy is None:
        if window is None:
            raise ValueError("plan_local needs a target_xy or a reference")
        _, _, (_, s0, arc) = window
        j = min(int(np.searchsorted(arc, s0 + lp.lookahead_m)), len(ref) - 1)
        target_xy = ref[j]
    end = rollouts[:, -1, :]
    bearing = np.arctan2(target_xy[1] - end[:, 1], target_xy[0] - end[:, 0])
    at_target = np.hypot(target_xy[0] - end[:, 0], target_xy[1] - end[:, 1]) < 1e-6
    heading_err = np.where(at_target, 0.0, np.abs(wrap_angle(bearing - end[:, 2])))

    H = _normalise(1.0 - heading_err / np.pi, valid)
    V = _normalise(vv / rob.v_max_mps, valid)
    D = _normalise(np.clip(clearance, 0.0, lp.clearance_cap_m), valid)
    score = lp.a * H + lp.b * V + lp.c * D
    terms = {"H": H, "V": V, "D": D}
    if window is not None and lp.d > 0:
        pts, psi, _ = window
        dist, seg_k = _distance_to_polyline(end[:, :2], pts)  # (K,)
        ref_dir = psi[seg_k]
        align_err = np.abs(wrap_angle(end[:, 2] - ref_dir))
        # Closeness 1 / (1 + d_end / scale) and alignment 1 - |error| / pi, both in (0, 1].
        # The end distance (not the mean) pulls a robot that is off the reference back:
        # over 2 s the mean barely moves inside a 0.05 s window, the end point does.
        closeness = 1.0 / (1.0 + dist / _REFERENCE_SCALE_M)
        T = 0.5 * _normalise(closeness, valid) + 0.5 * _normalise(1.0 - align_err / np.pi, valid)
        score = score + lp.d * T
        terms["T"] = T
    scores = np.where(valid, score, -np.inf)

    if valid.any():
        best = int(np.argmax(scores))
        command = Command(float(vv[best]), float(ww[best]))
    else:
        best = -1
        brake = np.flatnonzero(np.isclose(vv, v_lo))
        j = int(brake[np.argmax(clearance[brake])])
        command = Command(float(v_lo), float(ww[j]))
    return LocalPlan(rollouts=rollouts, samples_vw=np.column_stack([vv, ww]), scores=scores, valid=valid,
                     best=best, command=command, clearance_m=clearance, terms=terms,
                     recovering=bool(recovering), dt_s=dt)
