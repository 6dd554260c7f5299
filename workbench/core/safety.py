"""What the collision monitor guarantees, as figures the planners plan for.

The monitor (:mod:`workbench.core.navigation.monitor`) enforces these; the planning
pipeline and the speed profile read them so that a reference never asks for what the
monitor would refuse. Both sides import this module, so global planning never needs the
runtime monitor itself::

    gap_m = wall_margin_m(config)           # footprint-to-wall gap the monitor keeps
    grown = reference_checker(fields, config)
"""

from __future__ import annotations

from workbench.config import Config
from workbench.core.footprint import FootprintChecker, checker_for
from workbench.core.maps.fields import StaticFields


def wall_margin_m(config: Config) -> float:
    """The gap the monitor keeps between the footprint and walls: ``supervisor.stop_margin_m``
    plus where the sensed pose may be off (2 sigma of position, and of heading at the half
    length), or sensing noise walks the robot into walls."""
    ds, rb = config.disturbance, config.robot
    noise_m = 2.0 * (ds.pose_noise_xy_m + 0.5 * rb.length_m * ds.pose_noise_psi_rad) if ds.enabled else 0.0
    return config.supervisor.stop_margin_m + noise_m


def command_hold_s(config: Config) -> float:
    """How long a command acts before the next one can replace it, counted from the
    sensed state: one control period plus the sensed state's age (latency and jitter)."""
    ds = config.disturbance
    age_s = ds.sensor_latency_s + ds.sampling_jitter_s if ds.enabled else 0.0
    return 1.0 / config.sim.control_hz + age_s


def reference_checker(fields: StaticFields, config: Config) -> FootprintChecker:
    """The footprint references are smoothed against: the robot grown by the collision
    monitor's wall margin. A reference that passes a wall closer than the monitor lets
    the robot come would be one the robot is stopped on (it then stands at the wall,
    where pushes finish it). Where the smoother cannot keep that margin (a passage
    barely wider than the robot), validation still only asks for the exact footprint."""
    return checker_for(fields.grid, config.robot, fields.clearance_m, margin_m=wall_margin_m(config))
