"""The hand-over of an absorbed reference jump: a planned lane change beside a planned turn.

A reference jump (a sideways step of the path, a kink, a replacement trajectory) leaves
the robot off the new reference by (e_y, e_psi). The adaptive tracker does not let its
feedback meet that error at once: it plans how the error returns to zero and feeds the
plan forward (``tracker.py``). The plan has two parts, started together:

- a *heading return*, timed: e_psi runs back to 0 along the time-optimal turn under a
  yaw-rate and yaw-acceleration cap (a turn needs time, not distance);
- a *lane change*, along the reference's arc length: e_y runs from the offset (the jump's
  and the sideways drift of that turn) to 0 over a length L. A lane change is geometry:
  at a stop it waits, and when the reference speeds up or slows down within it the
  heading it asks for stays the same (a plan timed at the speed of the moment of the jump
  would crawl after a jump at a stop and ask for steeper headings when the speed drops).

The lane change is sized for the highest reference speed of the stretch it runs over
(``plan_handover``), where its yaw rate and yaw acceleration peak.

    ho = plan_handover(e_y, e_psi, reference, index, v_ref, w_cap, alpha_cap)
    ho = ho.advanced(T, v_ref)              # once per control period
    e_y, e_psi, psi_rate = ho.plan(0.0, v_ref)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from workbench.core.trajectory import Trajectory

MAX_HANDOVER_HEADING_RAD = 0.9  # steepest approach angle a lane change plans


def lane_change_length_m(offset_m: float, v_mps: float, w_cap: float, alpha_cap: float) -> float:
    """Shortest length L of the lane change of a lateral ``offset_m`` (see :func:`lane_change`).

    The heading along the arc is two curvature triangles, so with L its peaks are: heading
    2|o|/L (small-angle), yaw rate 8|o| v / L^2, yaw acceleration 32|o| v^2 / L^3 at speed
    v. L is the least that keeps all three within their caps.

    >>> round(lane_change_length_m(0.4, 1.0, 1.05, 2.1), 3)
    1.827
    """
    o = abs(offset_m)
    v = max(v_mps, 0.0)
    return max((32.0 * o * v * v / alpha_cap) ** (1.0 / 3.0), math.sqrt(8.0 * o * v / w_cap),
               2.0 * o / MAX_HANDOVER_HEADING_RAD)


def lane_change(offset_m: float, s_m: float, length_m: float, v_mps: float) -> tuple[float, float, float]:
    """(e_y, e_psi, d e_psi/dt) ``s_m`` along the reference into the lane change of an offset.

    e_y runs from ``offset_m`` to 0 over ``length_m`` as o (1 - G(u)), u = s/L, where
    G(u) = 2 int_0^u g and g is the unit bump made of four parabola pieces (the
    time-optimal shape under a yaw-acceleration limit at constant speed). e_psi =
    atan(de_y/ds) is the heading that moves the robot so; its rate at speed v is v de_psi/ds.

    >>> lane_change(0.4, 0.0, 1.8, 1.0)
    (0.4, -0.0, -0.0)
    """
    if length_m <= 0.0 or s_m >= length_m:
        return 0.0, 0.0, 0.0
    u = max(s_m, 0.0) / length_m
    if u < 0.25:
        g, dg, big_g = 8.0 * u * u, 16.0 * u, 16.0 / 3.0 * u**3
    elif u < 0.5:
        d = 0.5 - u
        g, dg, big_g = 1.0 - 8.0 * d * d, 16.0 * d, 0.5 - 2.0 * d + 16.0 / 3.0 * d**3
    elif u < 0.75:
        d = u - 0.5
        g, dg, big_g = 1.0 - 8.0 * d * d, -16.0 * d, 0.5 + 2.0 * d - 16.0 / 3.0 * d**3
    else:
        d = 1.0 - u
        g, dg, big_g = 8.0 * d * d, -16.0 * d, 1.0 - 16.0 / 3.0 * d**3
    slope = -offset_m * 2.0 * g / length_m
    slope_rate = -offset_m * 2.0 * dg / (length_m * length_m)  # d slope / ds
    return offset_m * (1.0 - big_g), math.atan(slope), max(v_mps, 0.0) * slope_rate / (1.0 + slope * slope)


def heading_return_duration_s(heading_rad: float, w_cap: float, alpha_cap: float) -> float:
    """Shortest duration D of the return of a heading offset (see :func:`heading_return`).

    The yaw rate is one triangle (bang-bang yaw acceleration): with D its peaks are yaw
    rate 2|h|/D and yaw acceleration 4|h|/D^2; D is the least that keeps both within their caps.

    >>> round(heading_return_duration_s(0.3, 1.05, 2.1), 3)
    0.756
    """
    h = abs(heading_rad)
    return max(2.0 * h / w_cap, 2.0 * math.sqrt(h / alpha_cap))


def heading_return(heading_rad: float, tau_s: float, duration_s: float, v_mps: float) -> tuple[float, float, float]:
    """(e_y, e_psi, d e_psi/dt) planned ``tau_s`` into the return of a heading offset h to 0.

    e_psi runs from h to 0 in ``duration_s`` as h (1 - S(u)), u = tau/D, S the smooth step
    whose slope is a triangle (the time-optimal turn under a yaw-acceleration limit).
    While the heading returns the robot still drifts sideways, v h D R(u) with
    R(u) = int_u^1 (1 - S); e_y is minus that drift still to come, so the plan ends on
    the line when a lane change of v h D / 2 runs beside it (small-angle).

    >>> heading_return(0.3, 0.0, 0.8, 1.0)
    (-0.12, 0.3, -0.0)
    """
    if duration_s <= 0.0 or tau_s >= duration_s:
        return 0.0, 0.0, 0.0
    u = max(tau_s, 0.0) / duration_s
    h = heading_rad
    if u < 0.5:
        e_psi, rate, rest = h * (1.0 - 2.0 * u * u), -4.0 * h * u / duration_s, 0.5 - u + 2.0 / 3.0 * u**3
    else:
        e_psi, rate, rest = 2.0 * h * (1.0 - u) ** 2, -4.0 * h * (1.0 - u) / duration_s, 2.0 / 3.0 * (1.0 - u) ** 3
    return -v_mps * h * duration_s * rest, e_psi, rate


class Handover(NamedTuple):
    """An absorbed jump's plan: a lane change (along the arc) and a heading return (in time), started together."""

    offset_m: float = 0.0  # lateral offset the lane change hands over (the jump's and the turn's drift)
    heading_rad: float = 0.0  # heading offset the turn hands back
    travelled_m: float = 0.0  # reference arc length covered since the plan began
    elapsed_s: float = 0.0
    length_m: float = 0.0  # of the lane change
    duration_psi_s: float = 0.0  # of the heading return

    @property
    def running(self) -> bool:
        return self.travelled_m < self.length_m or self.elapsed_s < self.duration_psi_s

    def advanced(self, dt_s: float, v_mps: float) -> Handover:
        """The plan ``dt_s`` later, the reference having moved on at ``v_mps``."""
        return self._replace(travelled_m=self.travelled_m + max(v_mps, 0.0) * dt_s, elapsed_s=self.elapsed_s + dt_s)

    def plan(self, tau_s: float, v_mps: float) -> tuple[float, float, float]:
        """(e_y, e_psi, d e_psi/dt) planned ``tau_s`` after now at reference speed ``v_mps``: lane change plus turn."""
        return self.at(self.travelled_m + max(v_mps, 0.0) * tau_s, self.elapsed_s + tau_s, v_mps)

    def at(self, s_m: float, t_s: float, v_mps: float) -> tuple[float, float, float]:
        """(e_y, e_psi, d e_psi/dt) of the plan ``s_m`` along the arc and ``t_s`` after its start."""
        a = lane_change(self.offset_m, s_m, self.length_m, v_mps)
        b = heading_return(self.heading_rad, t_s, self.duration_psi_s, v_mps)
        return a[0] + b[0], a[1] + b[1], a[2] + b[2]


NO_HANDOVER = Handover()


def plan_handover(e_y: float, e_psi: float, reference: Trajectory, index: int, v_ref: float, w_cap: float,
                  alpha_cap: float) -> Handover:
    """The hand-over of the error (``e_y``, ``e_psi``) a jump leaves, from sample ``index`` on.

    The plan starts from the whole error, not from the jump's part of it: a heading the
    robot already had towards the new line is used, not fought by the feedback; a
    running plan's rest is planned again with it.

    ``w_cap``/``alpha_cap`` bound the plan's own yaw rate and yaw acceleration (its share
    of the robot's limits). The lane change's yaw rate grows with the speed it is driven
    at, so it is sized at the highest reference speed over the stretch it runs: a jump at
    a stop, sized at the crawl of that moment, would ask for several times its caps once
    the reference has sped up. The stretch is read twice: over the length a sizing at the
    present speed gives (or the heading return's run, if longer), then over the length
    that re-sizing gives.
    """
    duration = heading_return_duration_s(e_psi, w_cap, alpha_cap)
    offset = e_y + 0.5 * v_ref * e_psi * duration  # the turn's drift still to come
    length = lane_change_length_m(offset, v_ref, w_cap, alpha_cap)
    arc = reference.arc_m  # a cumulative sum over the whole reference: once, not per reading
    for _ in range(2):
        v_peak = max(v_ref, peak_speed(reference.v_mps, arc, index, max(length, v_ref * duration)))
        length = lane_change_length_m(offset, v_peak, w_cap, alpha_cap)
    return Handover(offset, e_psi, 0.0, 0.0, length, duration)


def peak_speed(v_mps: np.ndarray, arc_m: np.ndarray, index: int, length_m: float) -> float:
    """The highest of the speeds ``v_mps`` over ``length_m`` of the arc ``arc_m`` from sample ``index`` on."""
    end = int(np.searchsorted(arc_m, arc_m[index] + length_m, side="right"))
    return float(v_mps[index:max(end, index + 1)].max())
