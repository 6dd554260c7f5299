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

from workbench.core.geometry import closest_sample, wrap_angle
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState


class ControllerState(Protocol):
    def telemetry(self) -> dict[str, float]: ...


class Controller(Protocol):
    """What the simulation and the supervisor call. See the module docstring."""

    name: str

    def initial_state(self, reference: Trajectory) -> ControllerState: ...

    def step(
        self, state: ControllerState, robot_state: RobotState, reference: Trajectory
    ) -> tuple[Command, ControllerState]: ...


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


def tracking_error(
    reference: Trajectory,
    robot_state: RobotState,
    prev_index: int | None = None,
    lookahead_s: float = 0.0,
) -> TrackingError:
    """The error state e = [e_y, e_psi, e_v] (eq. 1) of ``robot_state`` against ``reference``.

    On the built-in straight line along x at 1 m/s, 0.1 m to its left and 0.5 m/s slow:

    >>> from workbench.config import Config
    >>> from workbench.core.control.references import builtin_reference
    >>> err = tracking_error(builtin_reference("straight", Config()), RobotState(0.0, 1.0, 0.1, 0.0, 0.5, 0.0))
    >>> round(err.e_y, 3), round(err.e_psi, 3), round(err.e_v, 3)
    (0.1, 0.0, -0.5)
    """
    i = closest_sample(reference.x_m, reference.y_m, robot_state.x_m, robot_state.y_m, prev_index,
                       headings=reference.psi_rad)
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
