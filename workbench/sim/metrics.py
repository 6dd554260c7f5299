"""Tracking metrics, defined once for ``workbench track``, the PSO and the benchmarks.

All errors are measured from the TRUE robot position (not the sensed one) to the
reference polyline (its samples joined by straight segments), at every control tick:

- ``mean_tracking_error_m``: mean Euclidean distance to the closest point of the
  reference (the paper's "average tracking error").
- ``max_lateral_error_m``: peak |signed distance perpendicular to the reference|,
  measured against the line of the closest segment (the paper's "maximum lateral error").
- ``rms_heading_error_rad``: RMS of wrap(psi - psi_ref), psi_ref interpolated at the
  closest point.
- ``control_smoothness``: sum over ticks of (dv)^2 + (dw)^2 of the commands, in
  (m/s)^2 + (rad/s)^2: smaller is smoother.
- ``settle_time_s``: time from the start after which the tracking error stays below
  ``SETTLE_THRESHOLD_M`` (0.05 m) until the end; 0 if it never exceeds it, inf if it is
  still above it at the end (printed as null in JSON).
- ``collided``: the robot touched an obstacle.

    metrics = tracking_metrics(run, reference)
    metrics["mean_tracking_error_m"]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.core.geometry import wrap_angle
from workbench.core.trajectory import Trajectory

SETTLE_THRESHOLD_M = 0.05
# Points x segments handled at once by the nearest-point search (bounds the memory).
_CHUNK_ELEMENTS = 1_000_000
# Vertices the nearest-point search reads around each point, and how much longer than
# the median a segment must be to be tried for every point (see _closest_segments).
_NEAR_VERTICES = 16
_LONG_SEGMENT_FACTOR = 3.0


@dataclass(frozen=True, eq=False)
class PolylineProjection:
    distance_m: np.ndarray  # Euclidean distance to the closest point of the polyline
    lateral_m: np.ndarray  # signed offset from the closest segment's line, + = left of it
    segment: np.ndarray  # index i of the closest segment (samples i, i+1)
    fraction: np.ndarray  # position along that segment in [0, 1]


def project_on_polyline(points_xy: np.ndarray, polyline_xy: np.ndarray) -> PolylineProjection:
    """Closest points of a polyline (M, 2) to points (N, 2), exact.

    >>> p = project_on_polyline(np.array([[1.0, 0.5]]), np.array([[0.0, 0.0], [2.0, 0.0]]))
    >>> float(p.distance_m[0]), float(p.lateral_m[0])
    (0.5, 0.5)
    """
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    poly = np.asarray(polyline_xy, dtype=float).reshape(-1, 2)
    a = poly[:-1]
    d = poly[1:] - a
    length2 = np.einsum("ij,ij->i", d, d)
    safe2 = np.where(length2 > 0, length2, 1.0)  # repeated samples: a zero-length segment
    seg = _closest_segments(pts, poly, d, length2, safe2)
    rel = pts - a[seg]
    dj = d[seg]
    t = np.clip(np.einsum("nk,nk->n", rel, dj) / safe2[seg], 0.0, 1.0)
    diff = rel - t[:, None] * dj
    dist = np.sqrt(np.einsum("nk,nk->n", diff, diff))
    cross = dj[:, 0] * rel[:, 1] - dj[:, 1] * rel[:, 0]
    norm = np.sqrt(length2[seg])
    # On a zero-length segment the perpendicular is undefined: use the distance.
    lateral = np.where(norm > 0, cross / np.where(norm > 0, norm, 1.0), dist)
    return PolylineProjection(distance_m=dist, lateral_m=lateral, segment=seg, fraction=t)


def _segment_d2(pts: np.ndarray, a: np.ndarray, d: np.ndarray, safe2: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """(N, C) squared distances of points (N, 2) to their candidate segments ``cand`` (N, C)."""
    rel = pts[:, None, :] - a[cand]
    dc = d[cand]
    t = np.clip(np.einsum("nck,nck->nc", rel, dc) / safe2[cand], 0.0, 1.0)
    diff = rel - t[:, :, None] * dc
    return np.einsum("nck,nck->nc", diff, diff)


def _closest_segments(pts, poly, d, length2, safe2) -> np.ndarray:
    """(N,) the index of each point's closest segment, the lowest one among equals.

    Exact without trying every segment: a point of segment j within the distance r of
    the nearest vertex lies within L_j / 2 of one of j's ends, so only the segments next
    to the vertices within r + L_max / 2 can hold the closest point, with L_max over the
    ordinary segments; the few long ones (a jump's link, a sparse stretch) are tried for
    every point. The ``_NEAR_VERTICES`` nearest vertices come from a k-d tree; a point
    with more vertices inside that radius (a path that folds back close to itself) is
    searched over every segment.
    """
    from scipy.spatial import cKDTree

    a = poly[:-1]
    m = len(a)
    k = min(_NEAR_VERTICES, len(poly))
    if m <= 2 * _NEAR_VERTICES or len(pts) == 0:
        return _closest_segments_everywhere(pts, a, d, safe2)
    length = np.sqrt(length2)
    long_cut = _LONG_SEGMENT_FACTOR * float(np.median(length))
    long_segments = np.flatnonzero(length > long_cut)
    short_max = float(length[length <= long_cut].max())
    dist_k, vertex_k = cKDTree(poly).query(pts, k=k)
    cand = np.concatenate([vertex_k - 1, vertex_k, np.broadcast_to(long_segments, (len(pts), len(long_segments)))], axis=1)
    cand = np.sort(np.clip(cand, 0, m - 1), axis=1)  # ascending: argmin keeps the lowest of equals
    seg = cand[np.arange(len(pts)), np.argmin(_segment_d2(pts, a, d, safe2, cand), axis=1)]
    crowded = np.flatnonzero(dist_k[:, -1] <= dist_k[:, 0] + 0.5 * short_max)
    if len(crowded):
        seg[crowded] = _closest_segments_everywhere(pts[crowded], a, d, safe2)
    return seg


def _closest_segments_everywhere(pts, a, d, safe2) -> np.ndarray:
    """(N,) each point's closest segment, every segment tried, in chunks of points."""
    seg = np.empty(len(pts), dtype=np.int64)
    every = np.arange(len(a))
    step = max(1, _CHUNK_ELEMENTS // max(len(a), 1))
    for i0 in range(0, len(pts), step):
        p = pts[i0 : i0 + step]
        seg[i0 : i0 + step] = np.argmin(_segment_d2(p, a, d, safe2, np.broadcast_to(every, (len(p), len(a)))), axis=1)
    return seg


def heading_errors_rad(psi_rad: np.ndarray, reference: Trajectory, proj: PolylineProjection) -> np.ndarray:
    """wrap(psi - psi_ref) with psi_ref interpolated (the short way round) at the closest point."""
    i = proj.segment
    psi_a = reference.psi_rad[i]
    psi_b = reference.psi_rad[i + 1]
    psi_ref = psi_a + proj.fraction * wrap_angle(psi_b - psi_a)
    return wrap_angle(np.asarray(psi_rad) - psi_ref)


def settle_time_s(t_s: np.ndarray, error_m: np.ndarray, threshold_m: float = SETTLE_THRESHOLD_M) -> float:
    """Time from t_s[0] after which ``error_m`` stays below ``threshold_m`` (see module doc)."""
    above = np.flatnonzero(np.asarray(error_m) >= threshold_m)
    if len(above) == 0:
        return 0.0
    last = int(above[-1])
    if last == len(t_s) - 1:
        return math.inf
    return float(t_s[last + 1] - t_s[0])


def tracking_metrics(run, reference: Trajectory, settle_threshold_m: float = SETTLE_THRESHOLD_M) -> dict:
    """The metrics of one TrackingRun (workbench.sim.tracking) against its reference."""
    if len(run.t_s) == 0:
        nan = math.nan
        return {"mean_tracking_error_m": nan, "max_lateral_error_m": nan, "rms_heading_error_rad": nan,
                "control_smoothness": 0.0, "settle_time_s": nan, "collided": bool(run.collided),
                "reached_end": bool(run.reached_end), "duration_s": 0.0}
    proj = project_on_polyline(np.column_stack([run.x_m, run.y_m]), reference.xy)
    e_psi = heading_errors_rad(run.psi_rad, reference, proj)
    dv = np.diff(run.cmd_v_mps)
    dw = np.diff(run.cmd_w_radps)
    return {
        "mean_tracking_error_m": float(np.mean(proj.distance_m)),
        "max_lateral_error_m": float(np.max(np.abs(proj.lateral_m))),
        "rms_heading_error_rad": float(np.sqrt(np.mean(e_psi * e_psi))),
        "control_smoothness": float(np.sum(dv * dv) + np.sum(dw * dw)),
        "settle_time_s": settle_time_s(run.t_s, proj.distance_m, settle_threshold_m),
        "collided": bool(run.collided),
        "collision_time_s": float(run.collision_time_s),
        "reached_end": bool(run.reached_end),
        "duration_s": float(run.duration_s),
    }
