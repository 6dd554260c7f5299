import math

import numpy as np
import pytest

from workbench.core.geometry import wrap_angle
from workbench.core.planning.dubins import WORDS, all_dubins, dubins_lengths, shortest_dubins, word_segments


def test_straight_ahead_is_the_distance():
    p = shortest_dubins((0, 0, 0), (4, 0, 0), 1.0)
    assert p.length_m == pytest.approx(4.0)
    assert p.word in ("LSL", "RSR") and p.lengths_m[0] == pytest.approx(0) and p.lengths_m[2] == pytest.approx(0)


def test_half_circle_to_the_left():
    p = shortest_dubins((0, 0, 0), (0, 2, math.pi), 1.0)
    assert p.length_m == pytest.approx(math.pi)
    assert p.word[0] == "L"


def test_turn_on_the_spot_costs_seven_thirds_pi():
    # Reversing the heading without moving: the classic CCC answer 7*pi/3 * r.
    assert dubins_lengths(np.zeros((1, 3)), np.array([0.0, 0.0, math.pi]), 1.0)[0] == pytest.approx(7 * math.pi / 3)
    assert shortest_dubins((0, 0, 0), (0, 0, math.pi), 2.0).length_m == pytest.approx(14 * math.pi / 3)


def test_lsr_known_case():
    # Left quarter turn, straight, right quarter turn: a lane change around (0, 0) -> (2, 4, 0).
    p = next(q for q in all_dubins((0, 0, 0), (2, 4, 0), 1.0) if q.word == "LSR")
    assert p.lengths_m == pytest.approx((math.pi / 2, 2.0, math.pi / 2))


def test_every_word_ends_at_the_goal_pose():
    rng = np.random.default_rng(3)
    for _ in range(300):
        q0 = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi)]
        q1 = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi)]
        r = rng.uniform(0.3, 2.0)
        paths = all_dubins(q0, q1, r)
        assert paths, "LSL and RSR are always feasible"
        for p in paths:
            end = p.sample(0.02)[-1]
            assert np.hypot(*(end[:2] - q1[:2])) < 1e-6
            assert abs(wrap_angle(end[2] - q1[2])) < 1e-6


def test_shortest_is_the_minimum_and_at_least_euclidean():
    rng = np.random.default_rng(4)
    q0 = np.column_stack([rng.uniform(-5, 5, (200, 2)), rng.uniform(-3, 3, 200)])
    q1 = np.array([1.0, -2.0, 0.7])
    lengths = dubins_lengths(q0, q1, 0.8)
    segs = word_segments(q0, q1, 0.8)
    assert segs.shape == (200, len(WORDS), 3)
    totals = np.nanmin(segs.sum(axis=-1), axis=-1) * 0.8
    assert np.allclose(lengths, totals)
    assert np.all(lengths >= np.hypot(q0[:, 0] - 1.0, q0[:, 1] + 2.0) - 1e-9)
    for i in range(0, 200, 25):
        assert shortest_dubins(q0[i], q1, 0.8).length_m == pytest.approx(lengths[i])


def test_samples_respect_the_turning_radius():
    p = shortest_dubins((0, 0, 0.3), (-1, 3, -2.0), 0.8)
    poses = p.sample(0.01)
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    turn = np.abs(np.diff(np.unwrap(poses[:, 2])))
    assert np.all(turn <= step / 0.8 + 1e-6)
