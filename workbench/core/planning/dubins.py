"""Dubins paths: shortest forward paths of bounded curvature between two poses.

A Dubins path is one of six words of three segments, L (left arc at radius r),
R (right arc) and S (straight): LSL, RSR, LSR, RSL, RLR, LRL (Dubins 1957; the closed
forms below are those of Shkel & Lumelsky 2001 in the frame where the start-goal line
is the x axis and lengths are divided by r). All six are evaluated with array operations,
so many start/goal pairs cost one call::

    length_m = dubins_lengths(np.array([[0, 0, 0]]), np.array([4, 0, np.pi]), 1.0)
    path = shortest_dubins((0, 0, 0), (4, 0, np.pi), 1.0)
    poses = path.sample(0.05)              # (N, 3) x, y, psi from start to goal
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TURN = {"L": 1.0, "S": 0.0, "R": -1.0}


def _mod2pi(a):
    return np.mod(a, TWO_PI)


def word_segments(q0, q1, radius_m: float) -> np.ndarray:
    """Normalised segment lengths (t, p, q) of all six words, shape (..., 6, 3); NaN if infeasible.

    ``q0`` and ``q1`` are poses (..., 3) = (x, y, psi) and broadcast against each other.
    Multiply by ``radius_m`` for metres (arc segments are angles, S is a distance / r).
    """
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    dx = q1[..., 0] - q0[..., 0]
    dy = q1[..., 1] - q0[..., 1]
    dist = np.hypot(dx, dy)
    d = dist / radius_m
    # Coincident positions: any base direction works; take the start heading (keeps 0 -> 0).
    theta = np.where(dist > 1e-12, np.arctan2(dy, dx), q0[..., 2])
    a = _mod2pi(q0[..., 2] - theta)
    b = _mod2pi(q1[..., 2] - theta)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    nan = np.full(np.shape(d), np.nan)
    out = []
    with np.errstate(invalid="ignore"):
        # LSL
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
        tmp = np.arctan2(cb - ca, d + sa - sb)
        out.append((_mod2pi(tmp - a), np.sqrt(np.maximum(p2, 0.0)), _mod2pi(b - tmp)))
        # RSR
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
        tmp = np.arctan2(ca - cb, d - sa + sb)
        out.append((_mod2pi(a - tmp), np.sqrt(np.maximum(p2, 0.0)), _mod2pi(tmp - b)))
        # LSR
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
        p = np.where(p2 >= 0, np.sqrt(np.maximum(p2, 0.0)), nan)
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        out.append((_mod2pi(tmp - a), p, _mod2pi(tmp - b)))
        # RSL
        p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
        p = np.where(p2 >= 0, np.sqrt(np.maximum(p2, 0.0)), nan)
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        out.append((_mod2pi(a - tmp), p, _mod2pi(b - tmp)))
        # RLR
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        p = np.where(np.abs(c) <= 1.0, _mod2pi(TWO_PI - np.arccos(np.clip(c, -1, 1))), nan)
        t = _mod2pi(a - np.arctan2(ca - cb, d - sa + sb) + p / 2.0)
        out.append((t, p, _mod2pi(a - b - t + p)))
        # LRL
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
        p = np.where(np.abs(c) <= 1.0, _mod2pi(TWO_PI - np.arccos(np.clip(c, -1, 1))), nan)
        t = _mod2pi(-a - np.arctan2(ca - cb, d + sa - sb) + p / 2.0)
        out.append((t, p, _mod2pi(b - a - t + p)))
    segs = np.stack([np.stack(w, axis=-1) for w in out], axis=-2)
    # An infeasible word has NaN in p; make the whole row NaN.
    return np.where(np.isnan(segs).any(axis=-1, keepdims=True), np.nan, segs)


def dubins_lengths(q0, q1, radius_m: float) -> np.ndarray:
    """Length (m) of the shortest Dubins path for each broadcast pair of poses (..., 3)."""
    segs = word_segments(q0, q1, radius_m)
    return np.nanmin(segs.sum(axis=-1), axis=-1) * radius_m


@dataclass(frozen=True)
class DubinsPath:
    start: tuple[float, float, float]
    word: str  # e.g. "LSR"
    lengths_m: tuple[float, float, float]  # length of each segment
    radius_m: float

    @property
    def length_m(self) -> float:
        return float(sum(self.lengths_m))

    def sample(self, step_m: float) -> np.ndarray:
        """Poses (N, 3) along the path at most ``step_m`` apart, both ends included."""
        total = self.length_m
        n = max(int(np.ceil(total / step_m)), 1) + 1
        return self.poses_at(np.linspace(0.0, total, n))

    def poses_at(self, s_m: np.ndarray) -> np.ndarray:
        """Poses (len(s), 3) at arc lengths ``s_m`` from the start (clipped to the path)."""
        s = np.clip(np.asarray(s_m, dtype=float), 0.0, self.length_m)
        out = np.empty((len(s), 3))
        pose = np.asarray(self.start, dtype=float)
        begin = 0.0
        for k, (letter, seg) in enumerate(zip(self.word, self.lengths_m)):
            last = k == 2
            mask = (s >= begin) & ((s < begin + seg) | last)
            out[mask] = advance(pose, _TURN[letter], s[mask] - begin, self.radius_m)
            pose = advance(pose, _TURN[letter], np.array([seg]), self.radius_m)[0]
            begin += seg
        return out


def advance(pose, turn: float, s_m: np.ndarray, radius_m: float) -> np.ndarray:
    """Poses (len(s), 3) after driving ``s_m`` from ``pose`` with curvature ``turn / radius_m``.

    ``turn`` is +1 (left), -1 (right) or 0 (straight); exact arcs, no integration error.
    """
    x0, y0, psi0 = float(pose[0]), float(pose[1]), float(pose[2])
    s = np.asarray(s_m, dtype=float)
    if turn == 0.0:
        return np.column_stack([x0 + s * np.cos(psi0), y0 + s * np.sin(psi0), np.full(s.shape, psi0)])
    psi = psi0 + turn * s / radius_m
    x = x0 + turn * radius_m * (np.sin(psi) - np.sin(psi0))
    y = y0 - turn * radius_m * (np.cos(psi) - np.cos(psi0))
    return np.column_stack([x, y, psi])


def shortest_dubins(q0, q1, radius_m: float) -> DubinsPath:
    """The shortest of the six Dubins words from pose ``q0`` to pose ``q1`` (x, y, psi)."""
    segs = word_segments(np.asarray(q0, dtype=float), np.asarray(q1, dtype=float), radius_m)
    totals = segs.sum(axis=-1)
    k = int(np.nanargmin(totals))
    lengths = tuple(float(v) * radius_m for v in segs[k])
    return DubinsPath(tuple(float(v) for v in q0), WORDS[k], lengths, float(radius_m))


def all_dubins(q0, q1, radius_m: float) -> list[DubinsPath]:
    """Every feasible word from ``q0`` to ``q1``, shortest first."""
    segs = word_segments(np.asarray(q0, dtype=float), np.asarray(q1, dtype=float), radius_m)
    totals = segs.sum(axis=-1)
    order = [k for k in np.argsort(totals) if np.isfinite(totals[k])]
    return [DubinsPath(tuple(float(v) for v in q0), WORDS[k], tuple(float(v) * radius_m for v in segs[k]), float(radius_m))
            for k in order]
