"""Small value types shared by the tracker, the local planner and the simulation."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RobotState:
    """Pose and body-frame velocities as the controller sees them (possibly noisy, late)."""

    t_s: float
    x_m: float
    y_m: float
    psi_rad: float
    v_mps: float
    w_radps: float


@dataclass(frozen=True)
class Command:
    """Unicycle command: linear and angular velocity set-points."""

    v_mps: float
    w_radps: float
