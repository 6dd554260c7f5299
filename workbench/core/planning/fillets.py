"""The fallback curve that is valid by construction: the polyline with its corners rounded
by circular arcs, each as large as the robot's footprint allows there.

    curve = fillet_curve(path_xy, fields, config)     # None where no radii clear the footprint
    curve.s_m, curve.xy, curve.psi_rad, curve.radii_m

Why it cannot fail where the polyline is drivable: an arc of radius R at a corner
replaces the corner by a turn that stays within R * (1/cos(theta/2) - 1) of it, and as
R -> 0 the arc's poses tend to the poses of turning in place at the corner. So if the
robot can drive every segment heading along it and turn in place at every corner
(:func:`drivable`), shrinking each colliding corner's radius ends with a free curve; a
corner that still collides at R = 0 is a turn the polyline itself cannot make. The one
exception is sampling: a segment's pose between two checked ones may graze an obstacle,
and where that spot is beyond any arc's reach the curve fails although `drivable` passed.
The shrinking is counted (``SHRINK_ROUNDS``), never timed.

The B-spline of :mod:`workbench.core.planning.smoothing` is smoother (its curvature is
continuous) and comes first; this is what the pipeline uses when its repairs fail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.geometry import ranks_in_groups, segment_samples
from workbench.core.planning.smoothing import clean_polyline, push_from_obstacles, relocate_corners_exact
from workbench.core.validity import validity_checker

# Corner radii shrink by this factor per round; below MIN_RADIUS_M a corner turns in place.
SHRINK = 0.35
SHRINK_ROUNDS = 8
MIN_RADIUS_M = 0.01
# The poses checked along a turn: at most this far apart in arc length and in heading.
CHECK_SPACING_M = 0.05
CHECK_SPACING_RAD = 0.05


@dataclass(frozen=True)
class FilletCurve:
    s_m: np.ndarray      # (N,) arc length of the samples
    xy: np.ndarray       # (N, 2)
    psi_rad: np.ndarray  # (N,) heading
    radii_m: np.ndarray  # (K,) the arc radius used at each interior corner (0: turn in place)


def _corners(p: np.ndarray):
    """Per interior vertex: heading in, signed turn, and the adjacent segments' lengths."""
    d = np.diff(p, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = (np.diff(heading) + np.pi) % (2 * np.pi) - np.pi
    return heading, turn, seg


def _pieces(p: np.ndarray, radii: np.ndarray):
    """Lines and arcs of the filleted polyline: start xy (M, 2), start heading, curvature, length.

    Pieces alternate line, arc, line, ..., line (an arc of radius 0 has length 0 and
    turns in place). Each tangent length R tan(|theta|/2) must fit its segments."""
    heading, turn, _ = _corners(p)
    tangent = radii * np.tan(0.5 * np.abs(turn))
    u = np.column_stack([np.cos(heading), np.sin(heading)])
    arc_start = p[1:-1] - tangent[:, None] * u[:-1]
    arc_end = p[1:-1] + tangent[:, None] * u[1:]
    line_start = np.vstack([p[:1], arc_end])
    line_end = np.vstack([arc_start, p[-1:]])
    line_len = np.hypot(*(line_end - line_start).T)
    k = len(turn)
    m = 2 * k + 1
    start = np.empty((m, 2))
    start[0::2], start[1::2] = line_start, arc_start
    h0 = np.empty(m)
    h0[0::2], h0[1::2] = heading, heading[:-1]
    curv = np.zeros(m)
    with np.errstate(divide="ignore", invalid="ignore"):
        curv[1::2] = np.where(radii > 0, np.sign(turn) / radii, 0.0)
    length = np.empty(m)
    length[0::2], length[1::2] = line_len, radii * np.abs(turn)
    return start, h0, curv, length, turn


def _poses_along(start, h0, curv, length, piece: np.ndarray, sigma: np.ndarray):
    """Poses at arc length ``sigma`` into pieces ``piece`` (closed-form lines and arcs)."""
    h = h0[piece]
    c = curv[piece]
    straight = np.abs(c) < 1e-12
    safe = np.where(straight, 1.0, c)
    h_end = h + c * sigma
    dx = np.where(straight, sigma * np.cos(h), (np.sin(h_end) - np.sin(h)) / safe)
    dy = np.where(straight, sigma * np.sin(h), (np.cos(h) - np.cos(h_end)) / safe)
    return start[piece] + np.column_stack([dx, dy]), h_end


def _turn_poses(p, radii, corners: np.ndarray):
    """Poses along the arcs of ``corners`` (dense in length and heading), and their corner."""
    start, h0, curv, length, turn = _pieces(p, radii)
    n = np.maximum(np.ceil(np.maximum(length[2 * corners + 1] / CHECK_SPACING_M,
                                      np.abs(turn[corners]) / CHECK_SPACING_RAD)).astype(int), 1) + 1
    owner = np.repeat(corners, n)
    frac = ranks_in_groups(n) / np.repeat(n - 1, n)
    piece = 2 * owner + 1
    sigma = frac * length[piece]
    xy, psi = _poses_along(start, h0, curv, length, piece, sigma)
    # A turn in place (R = 0): the heading sweeps from in to out at the corner.
    in_place = radii[owner] == 0
    psi = np.where(in_place, h0[piece] + frac * turn[owner], psi)
    return xy, psi, owner


def undrivable_poses(path_xy, fields, robot) -> np.ndarray:
    """(M, 2) centres of the poses where driving the polyline (every segment heading along
    it, every corner turned in place) brings the robot's centre onto the inflated grid or
    its exact footprint (python-fcl) onto an obstacle; empty when the robot can drive it."""
    p = np.asarray(path_xy, dtype=float)
    validity = validity_checker(fields, robot)
    heading, _, _ = _corners(p)
    pts, owner, _, _ = segment_samples(p[:-1], p[1:], CHECK_SPACING_M)
    bad = ~validity.points_free(pts) | ~validity.poses_free_exact(pts, heading[owner])
    if len(p) > 2:
        xy, psi, _ = _turn_poses(p, np.zeros(len(p) - 2), np.arange(len(p) - 2))
        return np.vstack([pts[bad], xy[~validity.poses_free_exact(xy, psi)]])
    return pts[bad]


def drivable(path_xy, fields, robot) -> str:
    """'' when the robot can drive the polyline (see :func:`undrivable_poses`), else where not."""
    if len(path_xy) < 2:
        return "a path needs at least two points"
    bad = undrivable_poses(path_xy, fields, robot)
    return f"the robot cannot drive the path at ({bad[0, 0]:.2f}, {bad[0, 1]:.2f})" if len(bad) else ""


def made_drivable(path_xy, fields, config, rounds: int = 6) -> np.ndarray:
    """The polyline moved, at most ``rounds`` times, where the robot cannot drive it: corners
    where it cannot turn in place to where it can
    (:func:`workbench.core.planning.smoothing.relocate_corners_exact`), else the points
    beside a touch up the clearance gradient (``push_from_obstacles``, 5 cm a round).
    Check the result with :func:`drivable`.

    A planner that searches for the robot's centre on the inflated grid leaves corners
    closer to walls than the footprint's circumradius, and segments that scrape a wall
    (the inflation is measured between cell centres, so its margin over the robot's
    half-width is less than a cell's rounding); this moves them off."""
    p = clean_polyline(path_xy)
    exact = validity_checker(fields, config.robot).exact
    for _ in range(rounds):
        bad = undrivable_poses(p, fields, config.robot)
        if len(bad) == 0:
            break
        moved = relocate_corners_exact(p, bad, fields, exact)
        if moved is None:
            moved = push_from_obstacles(p, bad, fields, 0.05)
        if moved is None:
            break
        p = clean_polyline(moved)
    return p


def fillet_curve(path_xy, fields, config) -> FilletCurve | None:
    """The polyline with every corner rounded by the largest arc the footprint clears there
    (see the module notes); None when some corner has no such arc.

    The polyline's segments need not be drivable up to their corners: where the robot,
    heading along a segment, touches an obstacle near its end, an arc whose tangent point
    comes before that spot skips it. So each corner gets a lower bound on its radius
    (skip the bad samples near it) and an upper one (its tangents fit in 45% of each
    adjacent segment), and radii are tried from the upper bound down, ``SHRINK`` per
    round, each corner until its arc is free.
    """
    p = clean_polyline(path_xy)
    robot, sm = config.robot, config.smoothing
    validity = validity_checker(fields, robot)
    heading, turn, seg = _corners(p)
    pts, owner, _, _ = segment_samples(p[:-1], p[1:], CHECK_SPACING_M)
    bad = ~validity.points_free(pts) | ~validity.poses_free_exact(pts, heading[owner])
    along = np.hypot(*(pts - p[owner]).T)
    to_end = seg[owner] - along
    near_end = to_end <= along
    # A bad sample must be cut by the arc of the corner it is nearest to.
    first_seg_start = bad & ~near_end & (owner == 0)
    last_seg_end = bad & near_end & (owner == len(seg) - 1)
    reach = 0.45 * seg[owner]
    if np.any(first_seg_start | last_seg_end | (bad & (np.minimum(along, to_end) > reach))):
        return None
    k = len(turn)
    need = np.zeros(k)
    at_end = bad & near_end
    np.maximum.at(need, owner[at_end], to_end[at_end] + CHECK_SPACING_M)
    at_start = bad & ~near_end
    np.maximum.at(need, owner[at_start] - 1, along[at_start] + CHECK_SPACING_M)
    half_turn = np.tan(0.5 * np.abs(turn))
    with np.errstate(divide="ignore", invalid="ignore"):
        r_lo = np.where(need > 0, need / half_turn, 0.0)
        r_hi = np.minimum(0.45 * np.minimum(seg[:-1], seg[1:]) / half_turn, sm.max_corner_radius_m)
    if np.any(r_lo > r_hi):
        return None
    radii = r_hi.copy()
    todo = np.arange(k)
    for round_ in range(SHRINK_ROUNDS + 1):
        # Each arc is checked densely in length and heading, and the curve as it will be
        # sampled is checked whole: the footprint may touch between two poses checked
        # free, and the sampled poses are the ones the pipeline validates.
        corner = np.zeros(0, dtype=int)
        if len(todo):
            xy, psi, corner = _turn_poses(p, radii, todo)
            corner = corner[~validity.points_free(xy) | ~validity.poses_free_exact(xy, psi)]
        curve, piece = _sampled(p, radii, sm.sample_spacing_m)
        sample_hit = ~validity.points_free(curve.xy) | ~validity.poses_free_exact(curve.xy, curve.psi_rad)
        if np.any(sample_hit & (piece % 2 == 0)):
            return None  # a line touches between the polyline's checked poses: no radius mends it
        failed = np.union1d(corner, (piece[sample_hit] - 1) // 2)
        if len(failed) == 0:
            return curve
        if np.any(radii[failed] <= r_lo[failed]) or round_ == SHRINK_ROUNDS:
            return None  # no radius between the bounds clears this corner
        # Shrink toward the lower bound; the last round tries it exactly (a turn in place
        # where nothing forces a curve).
        shrunk = np.where(radii[failed] * SHRINK < MIN_RADIUS_M, 0.0, radii[failed] * SHRINK)
        radii[failed] = r_lo[failed] if round_ == SHRINK_ROUNDS - 1 else np.maximum(shrunk, r_lo[failed])
        todo = failed
    return None


def _sampled(p: np.ndarray, radii: np.ndarray, spacing_m: float) -> tuple[FilletCurve, np.ndarray]:
    """The filleted polyline sampled at ``spacing_m`` of arc length, both ends exact, and
    the piece of each sample (even: a line, odd: corner (piece - 1) / 2's arc)."""
    start, h0, curv, length, _ = _pieces(p, radii)
    total = float(length.sum())
    n = max(int(np.ceil(total / spacing_m)), 1) + 1
    s = np.linspace(0.0, total, n)
    ends = np.cumsum(length)
    piece = np.minimum(np.searchsorted(ends, s, side="right"), len(length) - 1)
    sigma = np.clip(s - (ends[piece] - length[piece]), 0.0, length[piece])
    xy, psi = _poses_along(start, h0, curv, length, piece, sigma)
    xy[0], xy[-1] = p[0], p[-1]
    return FilletCurve(s_m=s, xy=xy, psi_rad=psi, radii_m=radii.copy()), piece
