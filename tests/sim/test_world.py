"""The pymunk world: merged boxes, local rebuild, contacts, no wall penetration."""

import numpy as np
import pymunk
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config
from workbench.core.maps.grid import OccupancyGrid, merged_boxes
from workbench.core.types import Command
from workbench.errors import InputError
from workbench.sim.contacts import STATIC_OBSTACLE
from workbench.sim.disturbances import disturbances_off
from workbench.sim.movers import MoverSpec
from workbench.sim.robot import Robot
from workbench.sim.world import World, open_field_grid

CFG = disturbances_off(Config())
RES = 0.05


def _cover(boxes, shape):
    count = np.zeros(shape, dtype=int)
    for r0, r1, c0, c1 in boxes:
        count[r0:r1, c0:c1] += 1
    return count


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_merged_boxes_cover_exactly_the_occupied_cells(h, w, seed, density):
    occ = np.random.default_rng(seed).random((h, w)) < density
    count = _cover(merged_boxes(occ), occ.shape)
    assert np.array_equal(count, occ.astype(int))  # every occupied cell once, nothing else


def test_rectangles_merge_into_few_boxes():
    occ = np.zeros((40, 60), dtype=bool)
    occ[5:25, 10:30] = True  # one rectangle -> one box
    occ[30:35, 0:60] = True  # a wall
    boxes = merged_boxes(occ)
    assert len(boxes) == 2
    world = World(OccupancyGrid(occ, RES), CFG, tile_cells=32)
    # Tiles split the boxes at tile edges, but they stay far fewer than the cells.
    assert world.static_box_count <= 8
    assert world.static_box_count * 50 < occ.sum()


def _static_shapes_at(world, xy):
    hits = world.space.point_query(tuple(xy), 0.0, shape_filter=pymunk.ShapeFilter())
    return [h.shape for h in hits if h.shape.collision_type == STATIC_OBSTACLE]


def test_set_cells_rebuilds_only_the_touched_tiles():
    occ = np.zeros((64, 64), dtype=bool)
    occ[2:10, 2:10] = True  # tile (0, 0)
    occ[40:50, 40:50] = True  # tile (1, 1)
    world = World(OccupancyGrid(occ, RES), CFG, tile_cells=32)
    far_tile_shapes = list(world._tile_shapes[(1, 1)])

    rows, cols = np.array([20, 20, 21]), np.array([5, 6, 5])
    rebuilt = world.set_cells(rows, cols, True)
    assert rebuilt == 1
    assert world._tile_shapes[(1, 1)] == far_tile_shapes  # same shape objects: untouched
    cell_centre = np.array([5.5, 20.5]) * RES
    assert _static_shapes_at(world, cell_centre)
    assert world.grid.occupied[20, 5]

    world.set_cells([5], [5], False)  # erase a cell inside the first block
    assert not _static_shapes_at(world, np.array([5.5, 5.5]) * RES)
    assert _static_shapes_at(world, np.array([6.5, 5.5]) * RES)
    expected = occ.copy()
    expected[rows, cols] = True
    expected[5, 5] = False
    assert np.array_equal(world.grid.occupied, expected)

    with pytest.raises(InputError):
        world.set_cells([64], [0], True)


def _wall_world():
    occ = np.zeros((60, 120), dtype=bool)
    occ[:, 100:104] = True  # a wall at x = 5.0 m
    return World(OccupancyGrid(occ, RES), CFG)


def test_driving_into_a_wall_is_a_collision_and_does_not_penetrate():
    world = _wall_world()
    robot = Robot(world.space, CFG.robot, 2.0, 1.5, 0.0)
    front_max = []
    for _ in range(1600):  # 8 s at full speed into the wall, pushing all the time
        robot.actuate(Command(CFG.robot.v_max_mps, 0.0), world.dt_s)
        if world.collision:  # once at the wall, push on top of the drive
            robot.body.apply_force_at_local_point((1000.0, 0.0), (0.0, 0.0))
        world.step()
        front_max.append(robot.footprint_corners()[:, 0].max())
    hit = world.collision
    assert hit is not None and hit.kind == "static"
    # The front reaches x = 5.0 after travelling 5.0 - 2.0 - 0.41 m.
    assert 2.0 < hit.t_s < 4.5
    assert abs(hit.point_xy[0] - 5.0) < 0.02
    assert max(front_max) < 5.0 + 0.01  # not into the wall, even when pushed


def test_the_map_border_is_a_wall():
    world = World(open_field_grid(np.array([[0.0, 0.0], [2.0, 0.0]]), margin_m=1.0), CFG)
    robot = Robot(world.space, CFG.robot, 1.0, 0.0, np.pi)  # drive towards x = -1
    for _ in range(800):
        robot.actuate(Command(1.0, 0.0), world.dt_s)
        world.step()
    assert world.collision is not None and world.collision.kind == "border"
    assert robot.footprint_corners()[:, 0].min() > -1.0 - 0.01


def test_a_mover_hitting_the_robot_is_a_mover_collision():
    world = World(open_field_grid(np.array([[0.0, 0.0], [6.0, 0.0]]), margin_m=2.0), CFG)
    world.add_mover(MoverSpec.bounce((5.0, 0.0), (0.0, 0.0), 0.6, radius_m=0.3))
    robot = Robot(world.space, CFG.robot, 1.0, 0.0, 0.0)
    for _ in range(1200):
        robot.actuate(Command(0.0, 0.0), world.dt_s)
        world.step()
        if world.collision:
            break
    hit = world.collision
    assert hit is not None and hit.kind == "mover" and hit.mover_index == 0
    # Contact when the disc's edge meets the robot's front at x = 1.41: (5 - 0.3 - 1.41) / 0.6 s.
    assert hit.t_s == pytest.approx((5.0 - 0.3 - 1.41) / 0.6, abs=0.03)
