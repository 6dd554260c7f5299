"""The farthest free pair: a start and goal for maps that bring none."""

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.endpoints import farthest_free_pair
from workbench.core.planning.reachability import reachable
from workbench.errors import InputError


def _fields(occ):
    return static_fields(OccupancyGrid(occ, 0.1), Config())


def _walled(h, w):
    occ = np.zeros((h, w), bool)
    occ[:3, :] = occ[-3:, :] = True
    occ[:, :3] = occ[:, -3:] = True
    return occ


def test_the_pair_is_geodesic_not_straight_line():
    # A U: both arms' tips are the nearest points in a straight line across the divider,
    # yet the farthest apart along any path (around the bottom of the U).
    occ = _walled(100, 100)  # 10 m x 10 m
    occ[30:, 48:52] = True  # divider from y = 3 m up to the top wall
    fields = _fields(occ)
    start, goal = farthest_free_pair(fields, body_radius_m=0.55)
    assert reachable(fields, start, goal)
    assert start[1] > 8.0 and goal[1] > 8.0, (start, goal)  # both up in the arms
    assert (start[0] < 4.8) != (goal[0] < 4.8)  # one in each arm


def test_the_pair_lies_in_the_largest_region_with_room_to_turn():
    occ = _walled(80, 200)
    occ[:, 50:54] = True  # a small room on the left, a large one on the right
    fields = _fields(occ)
    start, goal = farthest_free_pair(fields, body_radius_m=0.55)
    assert start[0] > 5.4 and goal[0] > 5.4
    for xy in (start, goal):
        assert fields.clearance_at(np.array([xy]))[0] >= 0.55
    assert abs(start[0] - goal[0]) > 12.0  # the two ends of the long room


def test_a_map_without_room_for_the_robot_is_refused():
    with pytest.raises(InputError, match="no free space"):
        farthest_free_pair(_fields(np.ones((20, 20), bool)), body_radius_m=0.55)
