"""Every planner's waypoints become a :class:`~workbench.core.trajectory.Trajectory` here:
cubic B-spline smoothing (``smooth_path``) and the speed profile (``velocity_profile``,
``retimed``)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

from workbench.core.geometry import densify, ranks_in_groups, segment_samples, wrap_angle
from workbench.core.trajectory import Trajectory
from workbench.core.validity import validity_checker
from workbench.errors import InputError

# --- smoothing: waypoints -> cubic B-spline -> velocity profile -> samples ---------------
#
# The B-spline's control polygon is the waypoint polyline with two extra control points
# per corner, at distance r before and after it on the adjacent segments. Four collinear
# control points give a straight curve piece, so the curve follows the (collision-checked)
# polyline exactly along segments and deviates only inside a corner, by about r/6 of the
# turn. Cutting a corner into an obstacle is repaired by shrinking r there: as r -> 0
# the curve tends to the polyline, so repair always converges to a free curve.


def clean_polyline(path_xy) -> np.ndarray:
    """Drop repeated points and collinear vertices (they carry no corner)."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) == 0 or not np.all(np.isfinite(p)):
        raise InputError("a path to smooth needs finite waypoints")
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.hypot(*np.diff(p, axis=0).T) > 1e-9
    p = p[keep]
    if len(p) < 3:
        return p
    d = np.diff(p, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = np.einsum("ij,ij->i", d[:-1], d[1:])
    turn = np.abs(np.arctan2(cross, dot))
    keep = np.ones(len(p), dtype=bool)
    keep[1:-1] = turn > 1e-4
    return p[keep]


def _corner_turns(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit directions in/out of each interior vertex, and segment lengths."""
    d = np.diff(p, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    u = d / seg[:, None]
    return u[:-1], u[1:], seg


def _control_points(p: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Control polygon for corner offsets ``r`` (one per interior vertex) and each corner's P index."""
    if len(p) == 2:
        # A straight line: 4 collinear control points.
        return np.array([p[0], p[0] + (p[1] - p[0]) / 3, p[0] + 2 * (p[1] - p[0]) / 3, p[1]]), np.zeros(0, dtype=int)
    u_in, u_out, _ = _corner_turns(p)
    mid = p[1:-1]
    corners = np.stack([mid - r[:, None] * u_in, mid, mid + r[:, None] * u_out], axis=1).reshape(-1, 2)
    ctrl = np.vstack([p[:1], corners, p[-1:]])
    return ctrl, 2 + 3 * np.arange(len(mid))


def _clamped_knots(n_ctrl: int) -> np.ndarray:
    inner = np.arange(1, n_ctrl - 3) / (n_ctrl - 3)
    return np.concatenate([np.zeros(4), inner, np.ones(4)])


def _span_params(spline: BSpline, spacing_m: float, spans: np.ndarray | None = None):
    """Curve parameters about ``spacing_m`` of curve apart within each knot span (all, or
    those listed in ``spans``), each span's left end included, and the span of each.

    A span's length is taken from chords over its quarters: its control polygon, which
    bounds it, is about three times as long on a straight (each control segment shapes
    three spans), and the chords fall short of the curve only by their sagitta."""
    knots = spline.t
    spans = np.arange(len(spline.c) - 3) if spans is None else spans
    lo, hi = knots[3 + spans], knots[4 + spans]
    quarters = spline(lo[:, None] + np.linspace(0.0, 1.0, 5)[None, :] * (hi - lo)[:, None])
    length = np.hypot(*np.diff(quarters, axis=1).transpose(2, 0, 1)).sum(axis=1)
    n = np.ceil(length / spacing_m).astype(int) + 1
    owner = np.repeat(np.arange(len(spans)), n)
    local = ranks_in_groups(n) / np.repeat(n, n)
    return lo[owner] + local * (hi - lo)[owner], spans[owner]


def _sample_curve(spline: BSpline, spacing_m: float) -> tuple[np.ndarray, ...]:
    """(u, s, xy, psi, kappa) at fixed arc-length spacing, both ends included exactly."""
    # Arc length from chords a quarter of the spacing long: the chord error at the
    # curvatures allowed here (|kappa| < 2 /m) is below 1e-4 of the spacing.
    u_dense = np.append(_span_params(spline, 0.25 * spacing_m)[0], 1.0)
    xy_dense = spline(u_dense)
    s_dense = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy_dense, axis=0).T))])
    total = s_dense[-1]
    n = max(int(np.ceil(total / spacing_m)), 1) + 1
    s = np.linspace(0.0, total, n)
    u = np.interp(s, s_dense, u_dense)
    xy = spline(u)
    xy[0], xy[-1] = spline.c[0], spline.c[-1]
    d1 = spline(u, 1)
    psi = np.arctan2(d1[:, 1], d1[:, 0])
    # Curvature as the heading's change across the neighbouring samples, not the spline's
    # pointwise value: a small bend of a dense waypoint list is rounded over a centimetre
    # or two, between two samples, and its pointwise curvature spike is missed by every
    # sample. The feedforward then never turns there and the feedback has to, with a
    # steady lateral lag of a few centimetres along the bend. The difference
    # keeps each bend's whole turn; on a wide curve it equals the pointwise value.
    return u, s, xy, psi, heading_curvature(s, psi)


def heading_curvature(s_m: np.ndarray, psi_rad: np.ndarray) -> np.ndarray:
    """Curvature of samples as their heading's change over arc length (see _sample_curve)."""
    return np.gradient(np.unwrap(psi_rad), s_m) if len(s_m) > 2 else np.zeros(len(s_m))


# Length over which curvature is averaged before its rate of change limits the speed.
_TURN_ACCEL_SIGMA_M = 0.15


def velocity_profile(s_m: np.ndarray, kappa_1pm: np.ndarray, robot, a_lat_max_mps2: float,
                     v_start_mps: float = 0.0, v_end_mps: float = 0.0, turn_rate_share: float = 1.0,
                     turn_accel_share: float = 0.0, v_cap_mps: np.ndarray | None = None) -> np.ndarray:
    """Speeds along arc length: curvature limits, then acceleration limits both ways.

    v <= v_max, v <= share_w * w_max/|kappa|, v <= sqrt(a_lat/|kappa|), and (with
    ``turn_accel_share`` > 0) v <= sqrt(share_alpha * alpha_max / |dkappa/ds|): the turn
    rate v*kappa changes at v^2*dkappa/ds, and a corner that asks more of it than the
    robot's angular acceleration is cut by every controller. The shares leave the
    tracker headroom for its feedback. ``v_cap_mps`` (per sample) caps further (a
    reference slowed to let a mover cross). Then a forward pass v_i^2 <= v_j^2 + 2 a (s_i - s_j)
    for all j <= i, written as a running minimum so it is vectorized (likewise backward
    for braking)::

        v = velocity_profile(s, kappa, config.robot, 0.8)
    """
    k = np.abs(kappa_1pm)
    with np.errstate(divide="ignore"):
        v_lim = np.minimum.reduce([
            np.full_like(k, robot.v_max_mps),
            turn_rate_share * robot.w_max_radps / k,
            np.sqrt(a_lat_max_mps2 / k),
        ])
        if turn_accel_share > 0 and len(s_m) > 2:
            # Curvature averaged over a few centimetres first: a short spike turns the
            # heading little, and the robot's lag averages it anyway.
            step = max(float(s_m[-1] - s_m[0]) / (len(s_m) - 1), 1e-6)
            smooth_k = ndimage.gaussian_filter1d(np.asarray(kappa_1pm, float), _TURN_ACCEL_SIGMA_M / step, mode="nearest")
            dk = np.abs(np.gradient(smooth_k, s_m))
            v_lim = np.minimum(v_lim, np.sqrt(turn_accel_share * robot.alpha_max_radps2 / dk))
    if v_cap_mps is not None:
        v_lim = np.minimum(v_lim, np.maximum(np.asarray(v_cap_mps, float), 0.0))
    v_lim[0] = min(v_lim[0], max(v_start_mps, 0.0))
    v_lim[-1] = min(v_lim[-1], max(v_end_mps, 0.0))
    two_a = 2.0 * robot.a_max_mps2
    fwd = two_a * s_m + np.minimum.accumulate(v_lim**2 - two_a * s_m)
    rs = s_m[-1] - s_m
    bwd = two_a * rs + np.minimum.accumulate((v_lim**2 - two_a * rs)[::-1])[::-1]
    return np.sqrt(np.maximum(np.minimum.reduce([v_lim**2, fwd, bwd]), 0.0))


def retimed(traj: Trajectory, config, v_cap_mps: np.ndarray, v_start_mps: float) -> Trajectory:
    """The same path with its speeds capped by ``v_cap_mps`` (one per sample) and the
    profile (``velocity_profile`` with the smoothing limits) and times redone from
    ``v_start_mps``; it ends at the original's last speed."""
    sm = config.smoothing
    s = traj.arc_m
    v = velocity_profile(s, traj.kappa_1pm, config.robot, sm.a_lat_max_mps2, v_start_mps=v_start_mps,
                         v_end_mps=float(traj.v_mps[-1]), turn_rate_share=sm.turn_rate_share,
                         turn_accel_share=sm.turn_accel_share, v_cap_mps=v_cap_mps)
    return Trajectory(traj.t_s[0] + _times(s, v), traj.x_m, traj.y_m, traj.psi_rad, v, traj.kappa_1pm)


def _times(s_m: np.ndarray, v_mps: np.ndarray) -> np.ndarray:
    """Arrival time at each sample for piecewise-constant acceleration (trapezoid rule)."""
    ds = np.diff(s_m)
    # Guard the (degenerate) case of two consecutive zero speeds with a crawl speed.
    mean_v = np.maximum(0.5 * (v_mps[:-1] + v_mps[1:]), 1e-3)
    return np.concatenate([[0.0], np.cumsum(ds / mean_v)])


class _RepairSamples:
    """Where the curve under repair touches, from samples kept per knot span between rounds.

    A round shrinks a few corners' offsets, which moves the control points of those corners
    only, so only the knot spans those points shape are sampled and tested again (a span
    is shaped by four consecutive control points). The tests: ``touching(xy)``, and where
    nothing touches, the footprint checker's ``collides(xy, psi)``, as the repair asks them.
    """

    def __init__(self, touching, footprint, spacing_m: float):
        self.touching, self.footprint, self.spacing_m = touching, footprint, spacing_m
        self.ctrl = None
        self.u = np.zeros(0)
        self.xy = np.zeros((0, 2))
        self.psi = np.zeros(0)
        self.span = np.zeros(0, dtype=int)
        self.touch = np.zeros(0, dtype=bool)
        self.collides = np.zeros(0, dtype=np.int8)  # -1 not asked yet

    def hit_params(self, spline: BSpline) -> np.ndarray:
        """Parameters of the samples that fail a test, on the curve of ``spline``."""
        ctrl = spline.c
        if self.ctrl is None or len(self.ctrl) != len(ctrl):
            changed = np.ones(len(ctrl) - 3, dtype=bool)
        else:
            moved = np.any(ctrl != self.ctrl, axis=1).astype(int)
            changed = np.convolve(moved, np.ones(4, dtype=int), mode="valid") > 0
        self.ctrl = ctrl.copy()
        if changed.any():
            u, span = _span_params(spline, self.spacing_m, np.flatnonzero(changed))
            xy = spline(u)
            d1 = spline(u, 1)
            keep = ~changed[self.span]
            self.u = np.concatenate([self.u[keep], u])
            self.xy = np.vstack([self.xy[keep], xy])
            self.psi = np.concatenate([self.psi[keep], np.arctan2(d1[:, 1], d1[:, 0])])
            self.span = np.concatenate([self.span[keep], span])
            self.touch = np.concatenate([self.touch[keep], self.touching(xy)])
            self.collides = np.concatenate([self.collides[keep], np.full(len(u), -1, dtype=np.int8)])
        if self.touch.any() or self.footprint is None:
            return self.u[self.touch]
        ask = self.collides < 0
        if ask.any():
            self.collides[ask] = self.footprint.collides(self.xy[ask], self.psi[ask])
        return self.u[self.collides > 0]

    def final_hits(self, xy: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """The same tests on the curve's final samples."""
        hit = self.touching(xy)
        if self.footprint is not None and not hit.any():
            hit = self.footprint.collides(xy, psi)
        return hit


# A corner offset this many cells or less keeps the curve within a hundredth of a cell
# of the polyline: shrinking it further cannot move the curve off an obstacle.
_SPENT_OFFSET_CELLS = 0.01


def _fit_curve(p: np.ndarray, fields, config, footprint, known: dict | None = None) -> tuple[np.ndarray, ...]:
    """The repaired B-spline of one cleaned polyline, sampled: (s, xy, psi, kappa).

    A corner still touching after its offset has shrunk to nothing (the polyline itself
    touches there, which only moving the corner can mend) stops the rounds once it is the
    only one left touching. ``known`` remembers such corners (by the vertex and both
    neighbours, see ``_corner_keys``) between the fits of one smoothing: a refit after
    other corners moved starts them spent instead of shrinking them through every round
    again, and the rounds go on for the other corners only."""
    sm, robot = config.smoothing, config.robot
    free = validity_checker(fields)
    grid = fields.grid
    if len(p) > 2:
        u_in, u_out, seg = _corner_turns(p)
        turn = np.abs(np.arctan2(u_in[:, 0] * u_out[:, 1] - u_in[:, 1] * u_out[:, 0], np.einsum("ij,ij->i", u_in, u_out)))
        kappa_goal = robot.w_max_radps / robot.v_max_mps
        # Offset r turns by `turn` over roughly 1.5 r of arc (measured on this control layout).
        r = np.minimum(turn / (0.75 * kappa_goal), sm.max_corner_radius_m)
        r = np.minimum(r, 0.45 * np.minimum(seg[:-1], seg[1:]))
    else:
        r = np.zeros(0)
    keys = _corner_keys(p)
    spent_m = _SPENT_OFFSET_CELLS * grid.resolution_m
    if known:
        r = np.array([min(rk, known.get(key, rk)) for rk, key in zip(r, keys)])
    # Clearance the curve must keep near each part of the polyline: what the polyline
    # itself keeps there (less a cell of rounding), at most keep_clearance_m.
    dense = densify(p, 2 * grid.resolution_m)
    poly_clear = np.minimum(grid.lookup(fields.clearance_m, dense, outside=0.0) - grid.resolution_m, sm.keep_clearance_m)
    poly_tree = cKDTree(dense)

    def touching(xy):
        """The cheap tests: off the inflated grid, and no closer than the polyline keeps."""
        _, nearest = poly_tree.query(xy)
        return ~free.points_free(xy) | (grid.lookup(fields.clearance_m, xy, outside=0.0) < poly_clear[nearest])

    checks = _RepairSamples(touching, footprint, sm.sample_spacing_m)
    for round_ in range(sm.max_repair_rounds + 1):
        ctrl, corner_idx = _control_points(p, r)
        knots = _clamped_knots(len(ctrl))
        spline = BSpline(knots, ctrl, 3, extrapolate=False)
        u_hit = checks.hit_params(spline) if len(r) else np.zeros(0)
        final = None
        if len(u_hit) == 0:
            # The samples the trajectory will have: the repair's own lie elsewhere on the curve.
            final = _sample_curve(spline, sm.sample_spacing_m)
            if len(r):
                u_hit = final[0][checks.final_hits(final[2], final[3])]
        if len(u_hit) == 0 or round_ == sm.max_repair_rounds:
            break
        # Corner k's control points A, P, B are ctrl[j-1..j+1]; together they influence
        # the parameter range [t[j-1], t[j+5]] of the clamped cubic.
        lo, hi = knots[corner_idx - 1], knots[corner_idx + 5]
        touched = np.any((u_hit[None, :] >= lo[:, None]) & (u_hit[None, :] <= hi[:, None]), axis=1)
        if not touched.any():
            touched[:] = True
        if np.all(r[touched] <= spent_m):
            break  # those corners are the polyline already: shrinking them changes nothing
        factor = sm.repair_shrink if round_ < sm.max_repair_rounds - 1 else 0.02
        r = np.where(touched, r * factor, r)
    _, s, xy, psi, kappa = final if final is not None else _sample_curve(spline, sm.sample_spacing_m)
    if known is not None:
        known.update((key, rk) for key, rk in zip(keys, r.tolist()) if rk <= spent_m)
    return s, xy, psi, kappa


def _corner_keys(p: np.ndarray) -> list[tuple[float, ...]]:
    """One key per interior vertex of a polyline: the vertex with both its neighbours,
    which together fix the corner's geometry."""
    return [tuple(p[i - 1 : i + 2].ravel().tolist()) for i in range(1, len(p) - 1)]


def push_from_obstacles(p: np.ndarray, touch_xy: np.ndarray, fields, step_m: float) -> np.ndarray | None:
    """The polyline with the points nearest to ``touch_xy`` moved up the clearance gradient.

    The polyline is densified (0.2 m) so a touch in the middle of a segment moves a point
    there, not a far vertex. None when no move keeps the polyline off inflated cells.
    """
    dense = densify(p, 0.2)
    _, idx = cKDTree(dense).query(touch_xy)
    idx = np.unique(idx)
    idx = idx[(idx > 0) & (idx < len(dense) - 1)]
    if len(idx) == 0:
        return None
    h = fields.grid.resolution_m
    pts = dense[idx]

    def look(q):
        return fields.grid.lookup(fields.clearance_m, q, outside=0.0)

    grad = np.column_stack([look(pts + [h, 0]) - look(pts - [h, 0]), look(pts + [0, h]) - look(pts - [0, h])])
    norm = np.hypot(grad[:, 0], grad[:, 1])
    ok = norm > 1e-9
    if not ok.any():
        return None
    moved = dense.copy()
    moved[idx[ok]] += step_m * grad[ok] / norm[ok, None]
    if not validity_checker(fields).polyline_free(moved):
        return None
    return moved


def _relocate_corners(p: np.ndarray, touch_xy: np.ndarray, fields, need_clearance_m: float,
                      reach_m: float = 0.8) -> np.ndarray | None:
    """The polyline with the corners nearest to ``touch_xy`` moved to where the robot can turn.

    A rectangle turning about a point sweeps at most the disc of its circumradius, so a
    corner whose clearance is at least ``need_clearance_m`` (circumradius plus rounding)
    can be driven with a tight turn whatever the headings are. For each touched corner,
    candidates on rings up to ``reach_m`` around it (one batched lookup) keep both
    adjacent segments off the inflated grid; the one adding the least length among those
    with the needed clearance wins (else the one with the most clearance, if it has more
    than the corner had). None when no corner moves.
    """
    if len(p) < 3:
        return None
    _, idx = cKDTree(p[1:-1]).query(touch_xy)
    idx = np.unique(idx) + 1
    grid = fields.grid
    res = grid.resolution_m
    radii = np.arange(res, reach_m + 1e-9, res)
    ang = np.arange(16) * (np.pi / 8)
    offsets = (radii[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)[None]).reshape(-1, 2)
    k, m = len(idx), len(offsets)
    cands = p[idx][:, None, :] + offsets[None]  # (k, m, 2)
    flat = cands.reshape(-1, 2)
    prev = np.repeat(p[idx - 1], m, axis=0)
    nxt = np.repeat(p[idx + 1], m, axis=0)
    validity = validity_checker(fields)
    free = validity.segments_free(prev, flat) & validity.segments_free(flat, nxt)
    clear = grid.lookup(fields.clearance_m, flat, outside=0.0)
    added = np.hypot(*(flat - prev).T) + np.hypot(*(nxt - flat).T)
    free, clear, added = free.reshape(k, m), clear.reshape(k, m), added.reshape(k, m)
    here = grid.lookup(fields.clearance_m, p[idx], outside=0.0)
    good = free & (clear >= need_clearance_m)
    score = np.where(good, added, np.inf)
    best = np.argmin(score, axis=1)
    fallback = np.argmax(np.where(free, clear, -np.inf), axis=1)
    rows = np.arange(k)
    use_fallback = ~np.isfinite(score[rows, best]) & free[rows, fallback] & (clear[rows, fallback] > here + 1e-9)
    choice = np.where(use_fallback, fallback, best)
    move = np.isfinite(score[rows, best]) | use_fallback
    if not move.any():
        return None
    out = p.copy()
    out[idx[move]] = cands[rows, choice][move]
    return out


def _polyline_poses(a: np.ndarray, c: np.ndarray, b: np.ndarray, spacing_m: float):
    """Poses of driving a->c, turning in place at c, then c->b: (xy (N, 2), psi (N,), owner (N,)).

    ``a``, ``c``, ``b`` are (k, 2) batches; ``owner`` tells which of the k corners a pose
    belongs to. The turn in place is 8 headings from the in- to the out-direction.
    """
    pts1, own1, _, _ = segment_samples(a, c, spacing_m)
    pts2, own2, _, _ = segment_samples(c, b, spacing_m)
    h_in = np.arctan2(*(c - a).T[::-1])
    h_out = np.arctan2(*(b - c).T[::-1])
    turn = wrap_angle(h_out - h_in)
    frac = np.linspace(0.0, 1.0, 8)
    k = len(c)
    xy = np.vstack([pts1, np.repeat(c, 8, axis=0), pts2])
    psi = np.concatenate([h_in[own1], (h_in[:, None] + frac[None] * turn[:, None]).ravel(), h_out[own2]])
    owner = np.concatenate([own1, np.repeat(np.arange(k), 8), own2])
    return xy, psi, owner


def relocate_corners_exact(p: np.ndarray, touch_xy: np.ndarray, fields, footprint,
                            reach_m: float = 0.5, step_m: float = 0.05) -> np.ndarray | None:
    """Like :func:`_relocate_corners`, but each candidate is checked with the footprint itself.

    For corners in passages too narrow for the clearance rule (the robot cannot turn
    freely anywhere there, only drive aligned with the passage), candidates are tried
    in order of added length, in batches; the first whose polyline with a turn in place
    at the corner keeps the oriented footprint off every obstacle wins. Then the B-spline
    corner only has to be tight enough, which the spline repair finds.
    """
    if len(p) < 3:
        return None
    _, idx = cKDTree(p[1:-1]).query(touch_xy)
    radii = np.arange(step_m, reach_m + 1e-9, step_m)
    ang = np.arange(16) * (np.pi / 8)
    offsets = np.vstack([[0.0, 0.0], (radii[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)[None]).reshape(-1, 2)])
    validity = validity_checker(fields)
    out = p.copy()
    moved = False
    for i in np.unique(idx) + 1:
        a, b = out[i - 1], out[i + 1]
        cands = out[i] + offsets
        ok = validity.segments_free(np.broadcast_to(a, cands.shape), cands)
        ok &= validity.segments_free(cands, b)
        cands = cands[ok]
        added = np.hypot(*(cands - a).T) + np.hypot(*(b - cands).T)
        cands = cands[np.argsort(added, kind="stable")]
        best = _first_drivable_corner(a, cands, b, footprint)
        if best is not None:
            moved |= bool(np.any(best != out[i]))
            out[i] = best
    return out if moved else None


def _first_drivable_corner(a: np.ndarray, cands: np.ndarray, b: np.ndarray, footprint) -> np.ndarray | None:
    """The first of the candidate corners ``cands`` (in order) for which driving a -> corner,
    turning in place, then corner -> b keeps the footprint off every obstacle; None if none.

    The turns in place of all candidates are tested first, in one batch: in a passage too
    narrow to turn in, most candidates fail there, before their segments' poses are
    tested. The segments of the candidates still in follow, in order, 24 candidates at a
    time, until one passes. The poses are those of testing each candidate whole, so the
    answer is the same."""
    if len(cands) == 0:
        return None
    xy, psi, owner = _polyline_poses(np.broadcast_to(a, cands.shape), cands, np.broadcast_to(b, cands.shape), 0.05)
    at_corner = np.hypot(*(xy - cands[owner]).T) < 1e-9
    bad = np.zeros(len(cands), dtype=bool)
    bad[owner[at_corner][footprint.collides(xy[at_corner], psi[at_corner])]] = True
    for lo in range(0, len(cands), 24):
        batch = np.flatnonzero(~bad[lo : lo + 24]) + lo
        if len(batch) == 0:
            continue
        test = ~at_corner & np.isin(owner, batch)
        bad[owner[test][footprint.collides(xy[test], psi[test])]] = True
        passed = batch[~bad[batch]]
        if len(passed):
            return cands[passed[0]]
    return None


def smooth_path(path_xy, fields, config, v_start_mps: float = 0.0, footprint=None) -> Trajectory:
    """Cubic B-spline through the waypoint corners, repaired against the inflated grid.

        traj = smooth_path(result.path_xy, problem.fields, config)

    The curve starts exactly at the first waypoint and ends exactly at the last. Corner
    offsets aim at curvature w_max/v_max (full speed through the turn), capped by
    ``smoothing.max_corner_radius_m`` and by 45% of the adjacent segments; a corner whose
    curve touches an inflated cell is tightened by ``repair_shrink`` per round, at most
    ``max_repair_rounds`` rounds (the last round falls back to nearly the polyline).
    The velocity profile starts at ``v_start_mps`` and stops at the goal. With a
    ``footprint`` checker (:class:`workbench.core.footprint.FootprintChecker`), corners
    where the oriented robot rectangle touches an obstacle are tightened the same way,
    and where the waypoints themselves bring it into contact, the polyline is pushed
    away from the obstacle (up the clearance gradient, 5 cm per round) and refitted.
    """
    sm = config.smoothing
    p = clean_polyline(path_xy)
    if len(p) == 1:
        # Start equals goal: a two-sample standstill reference.
        x = np.full(2, p[0, 0])
        y = np.full(2, p[0, 1])
        return Trajectory(np.array([0.0, sm.sample_spacing_m]), x, y, np.zeros(2), np.zeros(2), np.zeros(2))
    known: dict = {}
    s, xy, psi, kappa = _fit_curve(p, fields, config, footprint, known)
    if footprint is not None:
        need_m = footprint.circumradius_m + np.sqrt(2.0) * fields.grid.resolution_m
        for round_ in range(min(sm.max_repair_rounds, 6)):
            hits = footprint.collides(xy, psi)
            if not hits.any():
                break
            # Corners first (the usual contact: turning too early in a narrow passage),
            # then small pushes up the clearance gradient (contact along a segment).
            moved = _relocate_corners(p, xy[hits], fields, need_m) if round_ < 3 else None
            if moved is None:
                moved = relocate_corners_exact(p, xy[hits], fields, footprint)
            if moved is None:
                moved = push_from_obstacles(p, xy[hits], fields, 0.05)
            if moved is None:
                break
            p = clean_polyline(moved)
            s, xy, psi, kappa = _fit_curve(p, fields, config, footprint, known)
    return trajectory_along(s, xy, psi, kappa, config, v_start_mps)


def trajectory_along(s_m, xy, psi_rad, kappa_1pm, config, v_start_mps: float = 0.0) -> Trajectory:
    """The reference of a sampled curve: the smoothing's speed profile (from ``v_start_mps``
    to a stop at the end) and the times it gives."""
    sm = config.smoothing
    v = velocity_profile(s_m, kappa_1pm, config.robot, sm.a_lat_max_mps2, v_start_mps=v_start_mps,
                         turn_rate_share=sm.turn_rate_share, turn_accel_share=sm.turn_accel_share)
    return Trajectory(_times(s_m, v), xy[:, 0].copy(), xy[:, 1].copy(), psi_rad, v, kappa_1pm)
