"""Angles, polylines and the match of a point to a sampled path."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.core.geometry import closest_sample, densify, path_length_m, segment_samples, wrap_angle

_finite = st.floats(-1e3, 1e3, allow_nan=False)


def test_wrap_angle_of_floats_and_arrays():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert isinstance(wrap_angle(1.0), float)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)  # [-pi, pi)
    out = wrap_angle([0.0, 2 * math.pi + 0.5, -7.0])
    assert isinstance(out, np.ndarray)
    assert out == pytest.approx([0.0, 0.5, -7.0 + 2 * math.pi])


@given(_finite)
def test_wrap_angle_lands_in_range_and_keeps_the_direction(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    # The scalar and the array form are the same arithmetic.
    assert wrap_angle(np.array([a]))[0] == w


def test_path_length_of_known_polyline():
    assert path_length_m([[0, 0], [3, 4], [3, 10]]) == pytest.approx(11.0)
    assert path_length_m([[1, 1]]) == 0.0


@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=2, max_size=8), st.floats(0.05, 2.0))
@settings(max_examples=50, deadline=None)
def test_densify_keeps_vertices_length_and_spacing(points, spacing):
    p = np.array(points)
    d = densify(p, spacing)
    assert path_length_m(d) == pytest.approx(path_length_m(p), abs=1e-9)
    assert np.all(np.hypot(*np.diff(d, axis=0).T) <= spacing + 1e-9)
    for v in p:
        assert np.min(np.hypot(*(d - v).T)) < 1e-9


def test_segment_samples_cover_each_segment_end_to_end():
    a = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    b = np.array([[1.0, 0.0], [1.0, 1.0], [2.0, 0.5]])
    pts, owner, first, count = segment_samples(a, b, 0.25)
    assert count.tolist() == [5, 2, 7]  # ceil(L / spacing) + 1, at least 2
    assert first.tolist() == [0, 5, 7]
    assert owner.tolist() == [0] * 5 + [1] * 2 + [2] * 7
    assert np.allclose(pts[first], a) and np.allclose(pts[first + count - 1], b)
    assert np.all(np.hypot(*np.diff(pts[owner == 2], axis=0).T) <= 0.25 + 1e-12)


def _line(n=200, spacing=0.05):
    x = np.arange(n) * spacing
    return x, np.zeros(n), np.zeros(n)


def test_closest_sample_is_the_nearest_sample_without_headings():
    x, y, _ = _line()
    assert closest_sample(x, y, 3.01, 0.4) == 60
    assert closest_sample(x, y, 3.01, 0.4, prev=55) == 60


def test_closest_sample_looks_in_its_window_first():
    # A hairpin: out along y = 0, back along y = 0.3; the way back passes near the start.
    out = np.arange(0.0, 5.0, 0.05)
    xs = np.concatenate([out, out[::-1]])
    ys = np.concatenate([np.zeros_like(out), np.full_like(out, 0.3)])
    near_start = (0.5, 0.16)  # nearer to the way back (0.14) than to the way out (0.16)
    assert closest_sample(xs, ys, *near_start) > len(out)
    assert closest_sample(xs, ys, *near_start, prev=8) == 10  # still on the way out

    # A window whose best match lies farther than a metre falls back to the whole path.
    out = np.arange(0.0, 10.0, 0.05)
    xs = np.concatenate([out, out[::-1]])
    ys = np.concatenate([np.zeros_like(out), np.full_like(out, 3.0)])
    j = closest_sample(xs, ys, 1.0, 2.9, prev=0)
    assert (xs[j], ys[j]) == pytest.approx((1.0, 3.0))


def test_closest_sample_searches_ahead_from_the_window_edge():
    x, y, _ = _line(400)
    # The window of prev = 0 ends at sample 119; the point is ahead of it, within 1 m.
    assert closest_sample(x, y, 6.5, 0.0, prev=0) == 130


def test_closest_sample_foot_point_rule_prefers_the_sample_beside_the_point():
    # A sideways step: a piece ending at (2, 0), the next starting at (2, 0.4).
    xs = np.concatenate([np.arange(0.0, 2.01, 0.05), np.arange(2.0, 4.0, 0.05)])
    ys = np.concatenate([np.zeros(41), np.full(40, 0.4)])
    psi = np.zeros(len(xs))
    # At (2.15, 0.05) the nearest sample is the old piece's last (2, 0); the foot point is
    # the new piece's sample straight above the point.
    assert closest_sample(xs, ys, 2.15, 0.05) == 40
    j = closest_sample(xs, ys, 2.15, 0.05, headings=psi)
    assert (xs[j], ys[j]) == pytest.approx((2.15, 0.4))
