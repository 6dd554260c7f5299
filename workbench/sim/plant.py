"""The simulated plant: world + robot + movers + disturbances, advanced in sim time.

One object that a control loop talks to once per control period; the tracking episode
(workbench.sim.tracking) and the closed-loop episode both drive it::

    plant = Plant(grid, config, start=(x, y, psi), seed=3, movers=[MoverSpec.bounce(...)])
    while not plant.collision:
        sensed = plant.sense()                 # RobotState: noisy, late (config.disturbance)
        plant.advance(Command(0.8, 0.1))       # clock.steps_per_control physics steps
    plant.time_s, plant.true_state(), plant.world.mover_states()

Per physics step: actuator model -> adhesion under the robot -> lateral pulse ->
movers -> pymunk step -> true state into the sensor delay line. Everything random comes
from ``np.random.default_rng(seed)``; pymunk is deterministic for the same sequence of
calls, so the same seed gives the same run bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from workbench.config import Config
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.types import Command, RobotState
from workbench.sim.clock import SimClock
from workbench.sim.contacts import Collision
from workbench.sim.disturbances import Disturbances, SensorDelayLine
from workbench.sim.movers import MoverSpec
from workbench.sim.robot import Robot, state_from_raw
from workbench.sim.world import World


class Plant:
    def __init__(
        self,
        grid: OccupancyGrid,
        config: Config,
        start: tuple[float, float, float],
        seed: int,
        movers: Iterable[MoverSpec] = (),
        v0_mps: float = 0.0,
        t0_s: float = 0.0,
    ):
        self.config = config
        self.clock = SimClock.from_config(config.sim, t0_s=t0_s)
        self.world = World(grid, config, t0_s=t0_s)
        for spec in movers:
            self.world.add_mover(spec)
        x, y, psi = start
        self.robot = Robot(self.world.space, config.robot, x, y, psi, v0_mps=v0_mps)
        self.disturbances = Disturbances(config.disturbance, np.random.default_rng(seed), config.sim.physics_dt_s)
        self.delay_line = SensorDelayLine(self.disturbances.max_age_steps)
        # Without latency the controller reads the current state: nothing to record.
        self._record_history = self.disturbances.max_age_steps > 0
        self.delay_line.push(self.true_state())
        self._half_length_m = 0.5 * config.robot.length_m
        # Without regions the grip is the same everywhere: set it once, look nothing up.
        self._adhesion_varies = self.disturbances.enabled and len(self.disturbances.regions) > 0
        self.robot.set_adhesion(self.disturbances.adhesion_at(x, y))

    # --- state --------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.world.time_s

    @property
    def step_count(self) -> int:
        return self.world.step_count

    @property
    def collision(self) -> Collision | None:
        return self.world.collision

    def true_state(self) -> RobotState:
        return state_from_raw(self.time_s, self.robot.raw_state())

    def sense(self) -> RobotState:
        """What the controller gets now (see workbench.sim.disturbances)."""
        if not self._record_history:
            self.delay_line.push(self.true_state())
        return self.disturbances.sense(self.delay_line, self.time_s)

    # --- stepping -------------------------------------------------------------------------
    def physics_step(self, command: Command) -> None:
        robot, dist = self.robot, self.disturbances
        dt = self.clock.physics_dt_s
        robot.actuate(command, dt)
        if self._adhesion_varies:
            x, y = robot.body.position
            adhesion = dist.adhesion_at(x, y)
            if adhesion != robot.adhesion:
                robot.set_adhesion(adhesion)
        if dist.enabled:
            force_n, offset_m = dist.pulse_at(self.time_s, self._half_length_m)
            if force_n:
                robot.apply_lateral_force(force_n, offset_m)
        self.world.step()
        if self._record_history:
            self.delay_line.push_raw(self.time_s, robot.raw_state())

    def advance(self, command: Command, steps: int | None = None) -> None:
        """Hold ``command`` for one control period (or ``steps`` physics steps).

        Stops early after the physics step in which the robot first touches something.
        """
        n = self.clock.steps_per_control if steps is None else steps
        already = self.world.collision is not None
        for _ in range(n):
            self.physics_step(command)
            if not already and self.world.collision is not None:
                return
