"""Moving obstacles: bounce between points, bounce at walls, waypoint loops, planner view."""

import math

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.maps.fields import Mover
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.types import Command
from workbench.errors import InputError
from workbench.sim.disturbances import disturbances_off
from workbench.sim.movers import MoverSpec
from workbench.sim.robot import Robot
from workbench.sim.scenario import MoverSpec as ScenarioMover
from workbench.sim.world import World, open_field_grid

CFG = disturbances_off(Config())
RES = 0.05


def _positions(world, steps, index=0):
    out = []
    for _ in range(steps):
        world.step()
        out.append(world.mover_states()[index].position_xy)
    return np.array(out)


def _empty_world(size=(8.0, 4.0)):
    return World(open_field_grid(np.array([[0.0, 0.0], size]), margin_m=0.5, resolution_m=RES), CFG)


def test_bounce_goes_back_and_forth_between_its_points_at_its_speed():
    world = _empty_world()
    world.add_mover(MoverSpec.bounce((1.0, 1.0), (3.0, 1.0), 0.5))
    p = _positions(world, 2400)  # 12 s: 6 m of travel, three legs of 2 m
    assert p[:, 0].min() >= 1.0 - 1e-9 and p[:, 0].max() <= 3.0 + 1e-9
    assert np.allclose(p[:, 1], 1.0)
    speed = np.hypot(*np.diff(p, axis=0).T) / world.dt_s
    assert speed == pytest.approx(0.5, abs=1e-6)
    assert p[-1, 0] == pytest.approx(3.0 - 0.0, abs=0.01)  # 6 m = a->b->a->b
    assert p[800, 0] == pytest.approx(3.0, abs=0.01)  # at b after 4 s
    assert p[1600, 0] == pytest.approx(1.0, abs=0.01)  # back at a after 8 s


def test_straight_mover_turns_round_at_a_wall_and_at_the_map_edge():
    occ = np.zeros((40, 100), dtype=bool)
    occ[:, 70:72] = True  # a wall at x = 3.5 m
    world = World(OccupancyGrid(occ, RES), CFG)
    radius = 0.3
    world.add_mover(MoverSpec.straight((2.0, 1.0), (0.6, 0.0), radius_m=radius))
    p = _positions(world, 3000)
    assert p[:, 0].max() <= 3.5 - radius + 1e-9  # never overlaps the wall
    assert p[:, 0].max() > 3.5 - radius - 0.01  # but gets there
    assert p[:, 0].min() >= radius - 1e-9  # and turns at the map's left edge x = 0
    assert p[:, 0].min() < radius + 0.01


def test_loop_visits_its_waypoints_and_comes_back():
    world = _empty_world()
    square = [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0)]
    world.add_mover(MoverSpec.loop(square, 0.8))
    steps = int(round(8.0 / 0.8 / world.dt_s))  # one lap of 8 m
    p = _positions(world, steps)
    assert p[-1] == pytest.approx([1.0, 1.0], abs=1e-6)
    for corner in square:
        assert np.hypot(*(p - corner).T).min() < 0.005


def test_planners_see_a_disc_with_the_mover_velocity():
    world = _empty_world()
    world.add_mover(MoverSpec.bounce((1.0, 1.0), (3.0, 3.0), 0.4, radius_m=0.25))
    world.add_mover(MoverSpec.bounce((5.0, 1.0), (7.0, 1.0), 0.3, box_size_m=(0.6, 0.8)))
    for _ in range(10):
        world.step()
    disc, box = world.mover_states()
    assert isinstance(disc, Mover)
    assert disc.radius_m == 0.25
    assert disc.velocity_xy == pytest.approx((0.4 / math.sqrt(2), 0.4 / math.sqrt(2)))
    assert box.radius_m == pytest.approx(0.5)  # half the 0.6 x 0.8 diagonal
    assert box.velocity_xy == pytest.approx((0.3, 0.0))


def test_scenario_movers_are_accepted():
    world = _empty_world()
    world.add_mover(ScenarioMover((2.0, 2.0), (0.0, 0.5), 0.3))
    world.add_mover(ScenarioMover((1.0, 1.0), radius_m=0.2, waypoints_xy=((3.0, 1.0), (3.0, 2.0)), speed_mps=0.6))
    for _ in range(20):
        world.step()
    straight, loop = world.mover_states()
    assert straight.velocity_xy == pytest.approx((0.0, 0.5))
    assert loop.velocity_xy == pytest.approx((0.6, 0.0))
    assert loop.radius_m == 0.2


def test_bad_mover_specs_are_input_errors():
    with pytest.raises(InputError):
        MoverSpec.bounce((0.0, 0.0), (0.0, 0.0), 0.5)
    with pytest.raises(InputError):
        MoverSpec.bounce((0.0, 0.0), (1.0, 0.0), -0.5)
    with pytest.raises(InputError):
        MoverSpec.loop([(0.0, 0.0)], 0.5)
    with pytest.raises(InputError):
        MoverSpec(((0.0, 0.0), (1.0, 0.0)), 0.5, mode="teleport")


def test_a_mover_backs_off_the_robot_instead_of_crushing_it_into_a_wall():
    occ = np.zeros((60, 120), dtype=bool)
    occ[:, 100:104] = True  # a wall at x = 5.0 m, the robot's front 0.6 m from it
    world = World(OccupancyGrid(occ, RES), CFG)
    robot = Robot(world.space, CFG.robot, 4.0, 1.5, 0.0)
    world.add_mover(MoverSpec.bounce((2.0, 1.5), (5.5, 1.5), 0.5, radius_m=0.3))  # aims through the robot
    front = []
    for _ in range(1600):
        robot.actuate(Command(0.0, 0.0), world.dt_s)
        world.step()
        front.append(robot.footprint_corners()[:, 0].max())
    assert world.collision is not None and world.collision.kind == "mover"
    assert max(front) < 5.0  # never squeezed into the wall
    assert world.movers[0].position_xy[0] < 4.0 - 0.41 - 0.3 + 0.05  # it turned round at the robot


def test_a_loop_mover_waits_while_it_touches_the_robot():
    world = _empty_world()
    robot = Robot(world.space, CFG.robot, 3.0, 1.0, 0.0)
    world.add_mover(MoverSpec.loop([(1.0, 1.0), (6.0, 1.0), (6.0, 3.0), (1.0, 3.0)], 0.5, radius_m=0.25))
    for _ in range(1000):
        robot.actuate(Command(0.0, 0.0), world.dt_s)
        world.step()
    assert world.collision is not None and world.collision.kind == "mover"
    assert world.movers[0].velocity_xy == (0.0, 0.0)
    # Only the impact's nudge: 0.5 m/s taken out by the tyres' grip (mu g = 7.8 m/s^2) is 1.6 cm.
    assert abs(robot.pose()[0] - 3.0) < 0.03
