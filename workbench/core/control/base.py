"""The controller protocol, the tracking-error state of eq. 1 and the controller factory.

Every controller (the adaptive tracker and each baseline) is a small object with two
methods and an immutable state value that it threads through time::

    ctrl = make_controller("adaptive", cfg)
    state = ctrl.initial_state(reference)
    for each control period:
        command, state = ctrl.step(state, robot_state, reference)   # Command(v_mps, w_radps)
        log(state.telemetry())                                      # {"e_y": ..., "V": ...}

``robot_state`` is what the sensors report (noisy, late). ``reference`` is a
:class:`~workbench.core.trajectory.Trajectory`; it may be *replaced* by a new object
between two calls (a replan). Controllers notice that by identity (``is``) and handle the
jump in the error that comes with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState


# The closest-sample search looks this many samples behind / ahead of the previous match
# first; references are sampled every few centimetres, so one control period moves the
# match by a handful of samples at most.
_WINDOW_BEHIND = 10
_WINDOW_AHEAD = 120
# A windowed match farther than this from the robot triggers the global search (the
# robot was teleported, or the reference was replaced by one elsewhere).
_FALLBACK_DISTANCE_M = 1.0


class ControllerState(Protocol):
    def telemetry(self) -> dict[str, float]: ...


class Controller(Protocol):
    """What the simulation and the supervisor call. See the module docstring."""

    name: str

    def initial_state(self, reference: Trajectory) -> ControllerState: ...

    def step(
        self, state: ControllerState, robot_state: RobotState, reference: Trajectory
    ) -> tuple[Command, ControllerState]: ...


def wrap_angle(a: float) -> float:
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class TrackingError:
    """Eq. 1 against the closest reference sample, plus what the feedforward needs.

    ``e_y`` > 0 means the robot is to the left of the reference (seen along its heading),
    ``e_psi`` = robot heading - reference heading (wrapped), ``e_v`` = v - v_ref.
    ``v_ahead``/``kappa_ahead`` are the reference ``lookahead_s`` later (used to lead the
    actuator lag).
    """

    index: int
    e_y: float
    e_psi: float
    e_v: float
    x_ref: float
    y_ref: float
    psi_ref: float
    v_ref: float
    kappa_ref: float
    v_ahead: float
    kappa_ahead: float


# Among the samples about as near as the nearest one, the match is the one whose normal
# passes closest through the robot (the foot point), not merely the nearest sample: at a
# sideways step in the reference (a replan) the nearest-sample rule would keep matching the
# old piece's last sample for a while.
_FOOT_SLACK_M = 0.5


def _best_in(xs, ys, cs, sn, x_m, y_m):
    dx = x_m - xs
    dy = y_m - ys
    d2 = dx * dx + dy * dy
    along = cs * dx + sn * dy
    near = d2 <= (np.sqrt(d2.min()) + _FOOT_SLACK_M) ** 2
    score = np.where(near, along * along + 1e-3 * d2, np.inf)
    j = int(np.argmin(score))
    return j, float(d2[j])


def closest_index(reference: Trajectory, x_m: float, y_m: float, prev_index: int | None = None) -> int:
    """Index of the reference sample matched to (x, y): the foot point among the nearby samples.

    With ``prev_index`` it searches a window around it first (cheap, and it keeps the
    match from jumping to another part of a path that passes close to itself); it falls
    back to the whole reference when the window's best is far away or sits at the
    window's forward edge.
    """
    xs, ys = reference.x_m, reference.y_m
    cs, sn = _unit_tangents(reference)
    n = len(xs)
    if prev_index is not None and 0 <= prev_index < n:
        lo = max(0, prev_index - _WINDOW_BEHIND)
        hi = min(n, prev_index + _WINDOW_AHEAD)
        j, d2 = _best_in(xs[lo:hi], ys[lo:hi], cs[lo:hi], sn[lo:hi], x_m, y_m)
        at_edge = (lo + j == hi - 1) and hi < n
        if d2 <= _FALLBACK_DISTANCE_M**2 and not at_edge:
            return lo + j
        if at_edge and d2 <= _FALLBACK_DISTANCE_M**2:
            # still moving forward: search the rest ahead of us
            j, _ = _best_in(xs[lo:], ys[lo:], cs[lo:], sn[lo:], x_m, y_m)
            return lo + j
    j, _ = _best_in(xs, ys, cs, sn, x_m, y_m)
    return j


_TANGENT_CACHE: dict[int, tuple[object, np.ndarray, np.ndarray]] = {}


def _unit_tangents(reference: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """cos/sin of the reference headings, computed once per reference object."""
    key = id(reference)
    hit = _TANGENT_CACHE.get(key)
    if hit is not None and hit[0] is reference:
        return hit[1], hit[2]
    if len(_TANGENT_CACHE) > 64:
        _TANGENT_CACHE.clear()
    cs, sn = np.cos(reference.psi_rad), np.sin(reference.psi_rad)
    _TANGENT_CACHE[key] = (reference, cs, sn)
    return cs, sn


def tracking_error(
    reference: Trajectory,
    robot_state: RobotState,
    prev_index: int | None = None,
    lookahead_s: float = 0.0,
) -> TrackingError:
    """The error state e = [e_y, e_psi, e_v] (eq. 1) of ``robot_state`` against ``reference``.

    >>> err = tracking_error(ref, RobotState(0.0, 1.0, 0.1, 0.0, 0.5, 0.0))
    >>> err.e_y, err.e_psi, err.e_v
    """
    i = closest_index(reference, robot_state.x_m, robot_state.y_m, prev_index)
    xr = float(reference.x_m[i])
    yr = float(reference.y_m[i])
    pr = float(reference.psi_rad[i])
    c, s = math.cos(pr), math.sin(pr)
    dx, dy = robot_state.x_m - xr, robot_state.y_m - yr
    e_y = -s * dx + c * dy  # offset along the reference's left normal; exact on straight pieces
    e_psi = wrap_angle(robot_state.psi_rad - pr)
    v_ref = float(reference.v_mps[i])
    if lookahead_s > 0.0:
        t_target = reference.t_s[i] + lookahead_s
        j = min(int(np.searchsorted(reference.t_s, t_target)), len(reference) - 1)
    else:
        j = i
    return TrackingError(
        index=i,
        e_y=e_y,
        e_psi=e_psi,
        e_v=robot_state.v_mps - v_ref,
        x_ref=xr,
        y_ref=yr,
        psi_ref=pr,
        v_ref=v_ref,
        kappa_ref=float(reference.kappa_1pm[i]),
        v_ahead=float(reference.v_mps[j]),
        kappa_ahead=float(reference.kappa_1pm[j]),
    )


def clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x
