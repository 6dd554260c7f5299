"""Tracking metrics on hand-made runs with known answers."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.core.trajectory import Trajectory
from workbench.sim.metrics import SETTLE_THRESHOLD_M, project_on_polyline, settle_time_s, tracking_metrics
from workbench.sim.tracking import TrackingRun


def _reference(xy, v=0.5):
    xy = np.asarray(xy, dtype=float)
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.r_[0.0, np.cumsum(seg)]
    d = np.diff(xy, axis=0)
    psi = np.arctan2(d[:, 1], d[:, 0])
    psi = np.r_[psi, psi[-1]]
    n = len(xy)
    return Trajectory(s / v + 0.0, xy[:, 0].copy(), xy[:, 1].copy(), psi, np.full(n, v), np.zeros(n))


def _run(t, x, y, psi, v_cmd=None, w_cmd=None, collided=False):
    n = len(t)
    z = np.zeros(n)
    return TrackingRun(
        t_s=np.asarray(t, float), x_m=np.asarray(x, float), y_m=np.asarray(y, float), psi_rad=np.asarray(psi, float),
        v_mps=z, w_radps=z, sensed_x_m=z, sensed_y_m=z, sensed_psi_rad=z,
        cmd_v_mps=z if v_cmd is None else np.asarray(v_cmd, float),
        cmd_w_radps=z if w_cmd is None else np.asarray(w_cmd, float),
        collided=collided, end_time_s=float(t[-1]),
    )


def test_constant_offset_from_a_straight_line():
    ref = _reference(np.column_stack([np.linspace(0, 10, 201), np.zeros(201)]))
    t = np.arange(0, 10, 0.02)
    run = _run(t, 0.5 * t, np.full(len(t), -0.1), np.full(len(t), 0.2))
    m = tracking_metrics(run, ref)
    assert m["mean_tracking_error_m"] == pytest.approx(0.1)
    assert m["max_lateral_error_m"] == pytest.approx(0.1)
    assert m["rms_heading_error_rad"] == pytest.approx(0.2)
    assert m["settle_time_s"] == math.inf  # never below 5 cm
    assert m["collided"] is False


def test_heading_error_wraps_and_follows_the_reference_direction():
    ref = _reference([(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)])  # a left turn of 90 degrees
    # psi_ref is interpolated between samples: 0 at the start, pi/2 all along the 2nd leg.
    run = _run([0.0, 1.0], [0.0, 2.0], [0.0, 1.0], [0.0, math.pi / 2 + 2 * math.pi])
    m = tracking_metrics(run, ref)
    assert m["mean_tracking_error_m"] == pytest.approx(0.0)
    assert m["rms_heading_error_rad"] == pytest.approx(0.0, abs=1e-12)


def test_lateral_error_is_signed_perpendicular_distance():
    proj = project_on_polyline(np.array([[1.0, 0.3], [1.0, -0.2], [3.0, 0.0]]), np.array([[0.0, 0.0], [2.0, 0.0]]))
    assert proj.lateral_m.tolist() == pytest.approx([0.3, -0.2, 0.0])
    assert proj.distance_m.tolist() == pytest.approx([0.3, 0.2, 1.0])  # beyond the end: Euclidean


def test_control_smoothness_is_the_sum_of_squared_increments():
    ref = _reference([(0.0, 0.0), (5.0, 0.0)])
    run = _run([0, 1, 2, 3], [0, 1, 2, 3], [0, 0, 0, 0], [0, 0, 0, 0], v_cmd=[0.0, 0.5, 0.5, 0.2], w_cmd=[0.0, 0.1, -0.1, -0.1])
    assert tracking_metrics(run, ref)["control_smoothness"] == pytest.approx(0.25 + 0.09 + 0.01 + 0.04)


def test_settle_time_is_when_the_error_stays_below_the_threshold():
    t = np.arange(10) * 0.5
    err = np.array([0.0, 0.2, 0.1, 0.04, 0.06, 0.01, 0.0, 0.0, 0.02, 0.0])
    assert settle_time_s(t, err) == pytest.approx(t[5])  # after the last sample >= 5 cm
    assert settle_time_s(t, np.zeros(10)) == 0.0
    assert SETTLE_THRESHOLD_M == 0.05


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_projection_matches_a_dense_resampling(seed):
    rng = np.random.default_rng(seed)
    poly = np.cumsum(rng.normal(size=(12, 2)), axis=0)
    pts = rng.uniform(poly.min(axis=0) - 1, poly.max(axis=0) + 1, size=(50, 2))
    proj = project_on_polyline(pts, poly)
    # Dense samples on every segment: the true distance is at most the dense one, and
    # at least it minus half the sample spacing.
    f = np.linspace(0, 1, 401)
    dense = np.vstack([a + f[:, None] * (b - a) for a, b in itertools.pairwise(poly)])
    d_dense = np.hypot(pts[:, None, 0] - dense[None, :, 0], pts[:, None, 1] - dense[None, :, 1]).min(axis=1)
    spacing = np.hypot(*np.diff(poly, axis=0).T).max() / 400
    assert np.all(proj.distance_m <= d_dense + 1e-12)
    assert np.all(proj.distance_m >= d_dense - spacing)
    assert np.all(np.abs(proj.lateral_m) <= proj.distance_m + 1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_projection_on_a_long_path_picks_the_segment_a_search_of_every_segment_picks(seed):
    # Long references take the k-d tree's shortcut: dense samples, a few long links
    # (sideways jumps), a stretch that folds back beside itself, points near and far.
    from workbench.sim.metrics import _closest_segments_everywhere

    rng = np.random.default_rng(seed)
    heading = np.cumsum(rng.normal(0.0, 0.15, size=rng.integers(100, 500)))
    steps = 0.05 * np.column_stack([np.cos(heading), np.sin(heading)])
    for k in rng.integers(1, len(steps), size=rng.integers(0, 4)):
        steps[k] += rng.uniform(-1.0, 1.0, size=2)  # a link several times the spacing
    poly = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    fold = poly[::-1][: rng.integers(20, 100)] + rng.normal(0.0, 0.1, size=2)
    poly = np.vstack([poly, fold])
    near = poly[rng.integers(0, len(poly), size=200)] + rng.normal(0.0, rng.uniform(0.01, 0.5), size=(200, 2))
    far = rng.uniform(poly.min(axis=0) - 2.0, poly.max(axis=0) + 2.0, size=(100, 2))
    pts = np.vstack([near, far])
    proj = project_on_polyline(pts, poly)
    a, d = poly[:-1], np.diff(poly, axis=0)
    length2 = np.einsum("ij,ij->i", d, d)
    every = _closest_segments_everywhere(pts, a, d, np.where(length2 > 0, length2, 1.0))
    assert np.array_equal(proj.segment, every)
