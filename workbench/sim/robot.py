"""The Table 5 robot: a 0.82 x 0.58 m, 38 kg box driven as a unicycle through traction.

The body is never given a velocity. A kinematic "control body" carries the wanted
velocity and is joined to the robot by a PivotJoint (linear) and a GearJoint (angular),
both with ``max_bias = 0`` (no position correction, only velocity matching) and with
force / torque limits from friction, the pattern of pymunk's tank example:

- pivot ``max_force`` = adhesion * mu * m * g (longitudinal traction and lateral grip),
- gear ``max_force`` (a torque) = that force times a lever of a quarter of the footprint.

So the robot follows the command as long as the ground can carry the force; beyond that
it slips (pushed by a mover, hit by a lateral pulse, on a low-adhesion patch) and a wall
stops it like any rigid body. Between the command and the control body sit the actuator
model: clipping to v_max / w_max, a first-order lag (``actuator_tau_s``) and the
acceleration limits::

    robot = Robot(world.space, config.robot, x_m=0, y_m=0, psi_rad=0)
    robot.actuate(Command(0.8, 0.0), dt_s=0.005)   # every physics step, before space.step
    robot.pose()                                   # (x, y, psi)
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from workbench.config import RobotConfig
from workbench.core.geometry import wrap_angle
from workbench.core.types import Command, RobotState
from workbench.sim.contacts import ROBOT

GRAVITY_MPS2 = 9.81


def state_from_raw(t_s: float, raw: tuple[float, float, float, float, float, float]) -> RobotState:
    """The RobotState (wrapped heading, body-frame speed) of a ``Robot.raw_state()`` tuple."""
    x, y, angle, vx, vy, w = raw
    c, s = math.cos(angle), math.sin(angle)
    return RobotState(t_s, x, y, wrap_angle(angle), vx * c + vy * s, w)


class Robot:
    def __init__(self, space: pymunk.Space, cfg: RobotConfig, x_m: float, y_m: float, psi_rad: float, v0_mps: float = 0.0):
        self.cfg = cfg
        mass = cfg.mass_kg
        size = (cfg.length_m, cfg.width_m)
        self.body = pymunk.Body(mass, pymunk.moment_for_box(mass, size))
        self.body.position = (float(x_m), float(y_m))
        self.body.angle = float(psi_rad)
        self.shape = pymunk.Poly.create_box(self.body, size)
        self.shape.collision_type = ROBOT
        self.shape.friction = 0.5

        self.control_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.control_body.position = self.body.position
        self.control_body.angle = self.body.angle
        self.pivot = pymunk.PivotJoint(self.control_body, self.body, (0.0, 0.0), (0.0, 0.0))
        self.pivot.max_bias = 0.0
        self.gear = pymunk.GearJoint(self.control_body, self.body, 0.0, 1.0)
        self.gear.max_bias = 0.0
        space.add(self.body, self.shape, self.control_body, self.pivot, self.gear)

        self.grip_force_n = cfg.friction_mu * mass * GRAVITY_MPS2
        # A quarter of the footprint (length + width) / 4: where the wheels' traction acts
        # against yaw, between half the track width and half the length.
        self.grip_lever_m = 0.25 * (cfg.length_m + cfg.width_m)
        self.adhesion = 1.0
        self.set_adhesion(1.0)

        # Actuator state: the velocity set-points after lag and rate limits.
        self.v_act_mps = float(v0_mps)
        self.w_act_radps = 0.0
        c, s = math.cos(psi_rad), math.sin(psi_rad)
        self.body.velocity = (v0_mps * c, v0_mps * s)
        self._lag_dt_s = None
        self._lag_alpha = 1.0

    # --- actuation --------------------------------------------------------------------
    def set_adhesion(self, factor: float) -> None:
        """Scale the traction limits (1 = full grip mu*m*g; 0.3 = a slippery patch)."""
        self.adhesion = float(factor)
        self.pivot.max_force = self.adhesion * self.grip_force_n
        self.gear.max_force = self.adhesion * self.grip_force_n * self.grip_lever_m

    def actuate(self, command: Command, dt_s: float) -> None:
        """Advance the actuator model by ``dt_s`` and set the control body from it."""
        cfg = self.cfg
        if dt_s != self._lag_dt_s:
            self._lag_dt_s = dt_s
            self._lag_alpha = 1.0 - math.exp(-dt_s / cfg.actuator_tau_s) if cfg.actuator_tau_s > 0 else 1.0
        v_goal = min(max(command.v_mps, -cfg.v_max_mps), cfg.v_max_mps)
        w_goal = min(max(command.w_radps, -cfg.w_max_radps), cfg.w_max_radps)
        dv_max = cfg.a_max_mps2 * dt_s
        dw_max = cfg.alpha_max_radps2 * dt_s
        dv = min(max(self._lag_alpha * (v_goal - self.v_act_mps), -dv_max), dv_max)
        dw = min(max(self._lag_alpha * (w_goal - self.w_act_radps), -dw_max), dw_max)
        self.v_act_mps += dv
        self.w_act_radps += dw
        # Drive along the robot's actual heading: lateral velocity is held at zero by the
        # same friction-limited joint, which is what makes a wheeled robot non-holonomic.
        # Only velocities matter: with max_bias = 0 and both anchors at the centres of
        # gravity, where the control body is does not enter the joints.
        angle = self.body.angle
        cb = self.control_body
        cb.velocity = (self.v_act_mps * math.cos(angle), self.v_act_mps * math.sin(angle))
        cb.angular_velocity = self.w_act_radps

    def apply_lateral_force(self, force_n: float, offset_m: float = 0.0) -> None:
        """Push sideways (body +y) at ``offset_m`` ahead of the centre, for this step only."""
        self.body.apply_force_at_local_point((0.0, float(force_n)), (float(offset_m), 0.0))

    # --- state ------------------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        p = self.body.position
        return float(p.x), float(p.y), wrap_angle(float(self.body.angle))

    def raw_state(self) -> tuple[float, float, float, float, float, float]:
        """(x, y, angle unwrapped, vx, vy, yaw rate) in the world frame: cheap to record."""
        b = self.body
        (x, y), (vx, vy) = b.position, b.velocity
        return x, y, b.angle, vx, vy, b.angular_velocity

    def body_velocity(self) -> tuple[float, float, float]:
        """(forward, lateral, yaw rate) in the body frame: lateral != 0 means slip."""
        angle = self.body.angle
        vx, vy = self.body.velocity
        c, s = math.cos(angle), math.sin(angle)
        return vx * c + vy * s, -vx * s + vy * c, float(self.body.angular_velocity)

    def footprint_corners(self) -> np.ndarray:
        """(4, 2) world corners of the footprint, counter-clockwise from front-left."""
        x, y, psi = self.pose()
        hl, hw = 0.5 * self.cfg.length_m, 0.5 * self.cfg.width_m
        local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
        c, s = math.cos(psi), math.sin(psi)
        return local @ np.array([[c, s], [-s, c]]) + (x, y)
