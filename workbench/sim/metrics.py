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


@dataclass(frozen=True, eq=False)
class PolylineProjection:
    distance_m: np.ndarray  # Euclidean distance to the closest point of the polyline
    lateral_m: np.ndarray  # signed offset from the closest segment's line, + = left of it
    segment: np.ndarray  # index i of the closest segment (samples i, i+1)
    fraction: np.ndarray  # position along that segment in [0, 1]


def project_on_polyline(points_xy: np.ndarray, polyline_xy: np.ndarray) -> PolylineProjection:
    """Closest points of a polyline (M, 2) to points (N, 2), exact, in chunks of points.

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
    n = len(pts)
    dist = np.empty(n)
    lateral = np.empty(n)
    seg = np.empty(n, dtype=np.int64)
    frac = np.empty(n)
    step = max(1, _CHUNK_ELEMENTS // max(len(a), 1))
    for i0 in range(0, n, step):
        p = pts[i0 : i0 + step]
        rel = p[:, None, :] - a[None, :, :]  # (n, m, 2)
        t = np.clip(np.einsum("nmk,mk->nm", rel, d) / safe2, 0.0, 1.0)
        diff = rel - t[:, :, None] * d[None, :, :]
        d2 = np.einsum("nmk,nmk->nm", diff, diff)
        j = np.argmin(d2, axis=1)
        rows = np.arange(len(p))
        dist[i0 : i0 + step] = np.sqrt(d2[rows, j])
        seg[i0 : i0 + step] = j
        frac[i0 : i0 + step] = t[rows, j]
        dj = d[j]
        cross = dj[:, 0] * rel[rows, j, 1] - dj[:, 1] * rel[rows, j, 0]
        norm = np.sqrt(length2[j])
        # On a zero-length segment the perpendicular is undefined: use the distance.
        lateral[i0 : i0 + step] = np.where(norm > 0, cross / np.where(norm > 0, norm, 1.0), dist[i0 : i0 + step])
    return PolylineProjection(distance_m=dist, lateral_m=lateral, segment=seg, fraction=frac)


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
