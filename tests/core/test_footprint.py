"""Exact footprint validation: merged boxes and oriented-rectangle queries with fcl."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import RobotConfig
from workbench.core.footprint import FootprintChecker, checker_for, rectangle_box_gap
from workbench.core.maps.grid import OccupancyGrid


def _wall_grid():
    occ = np.zeros((60, 60), dtype=bool)
    occ[:, 30:] = True  # everything at x >= 3.0 m is a wall
    return OccupancyGrid(occ, 0.1)


def test_heading_decides_whether_the_rectangle_touches_a_wall():
    checker = FootprintChecker(_wall_grid(), RobotConfig(length_m=0.82, width_m=0.58))
    # Centre 0.35 m from the wall: half-width 0.29 clears it, half-length 0.41 does not.
    xy = [[2.65, 3.0], [2.65, 3.0]]
    hits = checker.collides(xy, [np.pi / 2, 0.0])
    assert hits.tolist() == [False, True]


def test_far_poses_skip_fcl_and_off_map_poses_collide():
    checker = FootprintChecker(_wall_grid())
    assert checker.collides([[1.0, 3.0]], [0.3]).tolist() == [False]
    assert checker.collides([[0.1, 3.0]], [0.0]).tolist() == [True]  # sticks out over the map edge


def test_min_distance_to_a_wall():
    checker = FootprintChecker(_wall_grid())
    # Heading along the wall, centre 0.5 m from it: the side is 0.5 - 0.29 = 0.21 m away.
    d = checker.min_distance([[2.5, 3.0], [2.0, 3.0]], [np.pi / 2, np.pi / 2])
    assert d == pytest.approx(0.21, abs=1e-6)
    assert checker.min_distance([[2.65, 3.0]], [0.0]) == 0.0


def test_checker_is_built_once_per_grid():
    grid = _wall_grid()
    assert checker_for(grid, RobotConfig()) is checker_for(grid, RobotConfig())


@given(st.integers(0, 2**31 - 1))
@settings(max_examples=10, deadline=None)
def test_the_disc_cover_pre_filter_never_hides_a_contact(seed):
    """collides() must equal a plain fcl query of every pose (the pre-filter only skips)."""
    import fcl

    from workbench.core.footprint import _transform

    rng = np.random.default_rng(seed)
    occ = rng.random((50, 50)) < 0.03
    checker = FootprintChecker(OccupancyGrid(occ, 0.1))
    xy = rng.uniform(0.6, 4.4, size=(200, 2))
    psi = rng.uniform(-np.pi, np.pi, size=200)
    exact = np.zeros(200, dtype=bool)
    for i in range(200):
        checker._robot.setTransform(_transform(xy[i, 0], xy[i, 1], psi[i]))
        data = fcl.CollisionData()
        checker.manager.collide(checker._robot, data, fcl.defaultCollisionCallback)
        exact[i] = data.result.is_collision
    assert np.array_equal(checker.collides(xy, psi), exact)
    assert 0 < exact.sum() < 200  # both outcomes occur


def test_the_separating_axis_gap_of_a_rectangle_and_a_box():
    # A 0.82 x 0.58 rectangle at the origin and a 0.2 m square: along x at heading 0 the
    # gap is the distance between their faces; turned by 90 degrees the rectangle's long
    # axis lies along y, so the same box is nearer by the difference of the half sizes.
    a, b = 0.41, 0.29
    assert rectangle_box_gap(1.0, 0.0, 0.1, 0.1, 1.0, 0.0, a, b) == pytest.approx(1.0 - 0.1 - a)
    assert rectangle_box_gap(1.0, 0.0, 0.1, 0.1, 0.0, 1.0, a, b) == pytest.approx(1.0 - 0.1 - b)
    # At 45 degrees a box off the rectangle's corner is separated along the rectangle's
    # own length axis, not the world's: its projection there is (x + y) / sqrt(2).
    c = s = np.sqrt(0.5)
    gap = rectangle_box_gap(0.7, 0.7, 0.05, 0.05, c, s, a, b)
    assert gap == pytest.approx(max(0.7 * np.sqrt(2) - a - 0.1 * c, 0.7 - 0.05 - (a + b) * c))
    assert rectangle_box_gap(0.0, 0.0, 0.05, 0.05, c, s, a, b) < 0  # overlapping


def test_the_broad_phase_lists_every_box_a_pose_can_meet():
    # Boxes of every size on a random grid, poses on and off the map: each box whose extent
    # overlaps the pose's reach must be among its pairs (the walls too), as brute force finds.
    from workbench.core.footprint import _obstacles
    from workbench.core.maps.mapgen import random_density_map

    grid = random_density_map(0.3, 11, size_m=(12.0, 9.0), start_xy=(1.0, 1.0), goal_xy=(11.0, 8.0))
    obstacles = _obstacles(grid)
    centres, sizes = obstacles.centres_sizes
    rng = np.random.default_rng(2)
    xy = rng.uniform([-1.0, -1.0], [13.0, 10.0], (300, 2))
    reach_x, reach_y = rng.uniform(0.0, 1.5, 300), rng.uniform(0.0, 1.5, 300)
    pose, box = obstacles.pairs_near(xy, reach_x, reach_y)
    listed = set(zip(pose.tolist(), box.tolist()))
    meets = ((np.abs(centres[None, :, 0] - xy[:, None, 0]) <= reach_x[:, None] + 0.5 * sizes[None, :, 0])
             & (np.abs(centres[None, :, 1] - xy[:, None, 1]) <= reach_y[:, None] + 0.5 * sizes[None, :, 1]))
    expected = set(zip(*map(np.ndarray.tolist, np.nonzero(meets))))
    assert expected <= listed
    assert len(expected) > 300  # poses among boxes, not only beside the walls
