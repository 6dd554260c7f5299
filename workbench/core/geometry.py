"""Small plane geometry every room uses: angles, polylines and the match of a point to one.

    wrap_angle(3 * math.pi / 2)                    # -> -pi / 2 (float in, float out)
    wrap_angle(np.array([0.0, 4.0]))               # arrays element-wise
    length = path_length_m(xy)                     # (N, 2) polyline -> metres
    dense = densify(xy, 0.05)                      # corners kept, no step longer than 5 cm
    pts, owner, first, count = segment_samples(a, b, 0.025)
    i = closest_sample(ref.x_m, ref.y_m, x, y, prev=i)                      # nearest sample
    i = closest_sample(ref.x_m, ref.y_m, x, y, prev=i, headings=ref.psi_rad)  # foot point
"""

from __future__ import annotations

import math

import numpy as np

_TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """The angle ``a`` (radians; a float or an array) in [-pi, pi).

    A float stays a float (no numpy overhead in per-sample control code); anything
    else is taken as an array.
    """
    if isinstance(a, (float, int)):
        return (a + math.pi) % _TWO_PI - math.pi
    return (np.asarray(a, dtype=float) + math.pi) % _TWO_PI - math.pi


def path_length_m(path_xy) -> float:
    """Sum of segment lengths of an (N, 2) polyline; 0 for fewer than two points."""
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def ranks_in_groups(counts: np.ndarray) -> np.ndarray:
    """For groups of ``counts`` elements laid end to end, each element's index within its
    group: ``ranks_in_groups([2, 3]) -> [0, 1, 0, 1, 2]`` (the ragged loops of sampling
    and broad phases, without a Python loop)."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)


def densify(path_xy, spacing_m: float) -> np.ndarray:
    """The polyline resampled so that consecutive points are at most ``spacing_m`` apart.

    Keeps every original vertex (so corners are not cut)::

        dense = densify([[0, 0], [1, 0]], 0.25)   # 5 points
    """
    p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    seg = np.diff(p, axis=0)
    n = np.maximum(np.ceil(np.hypot(*seg.T) / spacing_m).astype(int), 1)
    frac = ranks_in_groups(n) / np.repeat(n, n)
    # np.repeat of whole rows, not a gather by owner index: several times faster for (N, 2)
    pts = np.repeat(p[:-1], n, axis=0) + frac[:, None] * np.repeat(seg, n, axis=0)
    return np.vstack([pts, p[-1:]])


def segment_samples(a_xy, b_xy, spacing_m: float):
    """Points along k segments a -> b, each sampled at most ``spacing_m`` apart, ends included.

    Returns (points (M, 2), segment of each point (M,), index of each segment's first
    point (k,), points per segment (k,)). Segments of different lengths get different
    counts (at least 2), so the spacing holds exactly without padding::

        pts, owner, first, count = segment_samples([[0, 0]], [[1, 0]], 0.5)   # 3 points
    """
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
    d = b - a
    n = np.ceil(np.hypot(d[:, 0], d[:, 1]) / spacing_m).astype(np.int64) + 1
    n = np.maximum(n, 2)
    offsets = np.cumsum(n) - n
    idx = np.repeat(np.arange(len(a)), n)
    frac = ranks_in_groups(n) / np.repeat(n - 1, n)
    pts = np.repeat(a, n, axis=0) + frac[:, None] * np.repeat(d, n, axis=0)  # rows repeated, as in densify
    return pts, idx, offsets, n


# --- matching a point to a sampled path ------------------------------------------------

# The search looks this many samples behind / ahead of the previous match first;
# references are sampled every few centimetres, so one control period moves the match by
# a handful of samples at most.
_WINDOW_BEHIND = 10
_WINDOW_AHEAD = 120
# A windowed match farther than this from the point triggers the search of the whole
# path (the robot was teleported, or the path was replaced by one elsewhere).
_FALLBACK_DISTANCE_M = 1.0
# Among the samples about as near as the nearest one, the foot-point rule takes the one
# whose normal passes closest through the point, not merely the nearest sample: at a
# sideways step in the path (a replan) the nearest-sample rule would keep matching the
# old piece's last sample for a while.
_FOOT_SLACK_M = 0.5

_TANGENTS: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _unit_tangents(headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos/sin of a heading array, computed once per array object (a path's headings are
    read every control period)."""
    hit = _TANGENTS.get(id(headings))
    if hit is not None and hit[0] is headings:
        return hit[1], hit[2]
    if len(_TANGENTS) > 64:
        _TANGENTS.clear()
    cs, sn = np.cos(headings), np.sin(headings)
    _TANGENTS[id(headings)] = (headings, cs, sn)
    return cs, sn


def _best_in(xs, ys, tangents, x, y) -> tuple[int, float]:
    dx = x - xs
    dy = y - ys
    d2 = dx * dx + dy * dy
    if tangents is None:
        j = int(np.argmin(d2))
        return j, float(d2[j])
    cs, sn = tangents
    along = cs * dx + sn * dy
    near = d2 <= (np.sqrt(d2.min()) + _FOOT_SLACK_M) ** 2
    score = np.where(near, along * along + 1e-3 * d2, np.inf)
    j = int(np.argmin(score))
    return j, float(d2[j])


def closest_sample(xs, ys, x: float, y: float, prev: int | None = None, headings=None) -> int:
    """Index of the path sample (xs[i], ys[i]) matched to the point (x, y).

    Without ``headings`` the match is the nearest sample; with the samples' headings it
    is the foot point among the nearby samples (see ``_FOOT_SLACK_M``). With ``prev`` the
    samples from 10 behind to 120 ahead of it are searched first (cheap, and it keeps the
    match from jumping to another part of a path that passes close to itself); when the
    window's best lies farther than 1 m the whole path is searched, and when it sits at
    the window's forward edge, the rest of the path ahead::

        i = closest_sample(ref.x_m, ref.y_m, robot.x_m, robot.y_m, prev=i, headings=ref.psi_rad)
    """
    tangents = None if headings is None else _unit_tangents(headings)
    n = len(xs)
    if prev is not None and 0 <= prev < n:
        lo = max(0, prev - _WINDOW_BEHIND)
        hi = min(n, prev + _WINDOW_AHEAD)
        part = None if tangents is None else (tangents[0][lo:hi], tangents[1][lo:hi])
        j, d2 = _best_in(xs[lo:hi], ys[lo:hi], part, x, y)
        at_edge = (lo + j == hi - 1) and hi < n
        if d2 <= _FALLBACK_DISTANCE_M**2:
            if not at_edge:
                return lo + j
            # still moving forward: search the rest ahead
            rest = None if tangents is None else (tangents[0][lo:], tangents[1][lo:])
            j, _ = _best_in(xs[lo:], ys[lo:], rest, x, y)
            return lo + j
    j, _ = _best_in(xs, ys, tangents, x, y)
    return j
