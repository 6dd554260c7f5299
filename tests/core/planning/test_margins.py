"""Side margins of references (workbench.core.planning.margins)."""

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.margins import (
    centred_waypoints,
    clearance_deficit,
    footprint_gap,
    footprint_gap_below,
    surface_distance,
)
from workbench.core.planning.smoothing import smooth_path
from workbench.core.trajectory import Trajectory

CFG = Config()


def _corridor(lower_top_m=2.0, upper_bottom_m=3.2, length_cells=120):
    """A straight corridor along x between two walls (surfaces at the given y)."""
    occ = np.zeros((52, length_cells), bool)
    occ[: int(round(lower_top_m / 0.1)), :] = True
    occ[int(round(upper_bottom_m / 0.1)):, :] = True
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


def _straight(y, x0=0.5, x1=11.5, n=221):
    x = np.linspace(x0, x1, n)
    return Trajectory((x - x0) / 1.0, x, np.full(n, y), np.zeros(n), np.ones(n), np.zeros(n))


def test_surface_distance_measures_to_the_wall_surface_not_to_cell_centres():
    f = _corridor()
    d = surface_distance(f, np.array([[5.0, 2.37], [5.0, 2.6], [5.0, 2.83]]))
    assert d == pytest.approx([0.37, 0.6, 0.37], abs=1e-9)


def test_an_off_centre_reference_in_a_narrow_corridor_moves_to_the_middle():
    f = _corridor(upper_bottom_m=2.9)  # 0.9 m wide: centred, the robot has 0.16 m per side
    ref = _straight(2.36)  # 0.07 m between the robot's side and the lower wall
    pts = centred_waypoints(ref, f, CFG)
    assert pts is not None
    np.testing.assert_allclose(pts[0], ref.xy[0])  # starts at the robot
    np.testing.assert_allclose(pts[-1], ref.xy[-1])  # ends at the goal
    arc = pts[:, 0] - pts[0, 0]
    middle = (arc > CFG.supervisor.centre_ramp_m + 1.0) & (arc < arc[-1] - 1.0)
    # to the centre line (2.45), never past it, nowhere worse than before
    assert np.all(np.abs(pts[middle, 1] - 2.45) < 0.015) and np.all(pts[:, 1] <= 2.45 + 0.01)
    assert np.all(pts[:, 1] >= 2.36 - 1e-9)
    moved = smooth_path(pts, f, CFG)
    before, _ = clearance_deficit(ref, f, CFG)
    after, _ = clearance_deficit(moved, f, CFG)
    assert after < before
    inside = (moved.x_m > 3.0) & (moved.x_m < 10.0)
    gap = footprint_gap(f, moved.xy[inside], moved.psi_rad[inside], CFG)
    assert gap.min() > footprint_gap(f, np.array([5.0, 2.36]), np.float64(0.0), CFG) + 0.06


def test_where_the_passage_is_wide_enough_the_shift_stops_at_the_preferred_clearance():
    f = _corridor()  # 1.2 m wide
    pts = centred_waypoints(_straight(2.42), f, CFG)
    arc = pts[:, 0] - pts[0, 0]
    middle = (arc > CFG.supervisor.centre_ramp_m + 1.0) & (arc < arc[-1] - 1.0)
    gap = footprint_gap(f, pts[middle], np.zeros(middle.sum()), CFG)
    target = CFG.global_planner.preferred_clearance_m - 0.05 - np.hypot(0.82 / 6, 0.29)
    assert np.all(np.abs(gap - target) < 0.015)  # there, not beyond (the centre is 2.6)
    assert np.all(pts[middle, 1] < 2.55)


def test_a_reference_with_room_to_spare_is_left_alone():
    f = _corridor(lower_top_m=0.5, upper_bottom_m=4.7)
    assert centred_waypoints(_straight(2.6), f, CFG) is None


def test_the_shift_never_crosses_an_obstacle_into_another_passage():
    # A thin wall 0.45 m beside the path: the free space beyond it is not reachable sideways.
    occ = np.zeros((52, 120), bool)
    occ[:20, :] = True  # lower wall surface at y = 2.0
    occ[27:28, :] = True  # thin wall at y = 2.7 .. 2.8
    f = static_fields(OccupancyGrid(occ, 0.1), CFG)
    ref = _straight(2.35)
    pts = centred_waypoints(ref, f, CFG)
    assert pts is None or np.all(pts[:, 1] < 2.7 - CFG.map.inflation_radius_m + 1e-6)


def test_movers_discs_count_as_obstacles():
    f = _corridor(lower_top_m=0.5, upper_bottom_m=4.7)
    ref = _straight(2.6)
    # a mover disc just above the path: the path moves down, away from it
    pts = centred_waypoints(ref, f, CFG, discs=np.array([[6.0, 3.2, 0.3]]))
    assert pts is not None
    k = int(np.argmin(np.abs(pts[:, 0] - 6.0)))
    assert pts[k, 1] < 2.6 - 0.05
    gap = footprint_gap(f, pts[k], np.float64(0.0), CFG, np.array([[6.0, 3.2, 0.3]]))
    assert gap > footprint_gap(f, ref.xy[110], np.float64(0.0), CFG, np.array([[6.0, 3.2, 0.3]]))



@pytest.mark.parametrize("density", [0.15, 0.35])
def test_the_bounded_gap_test_answers_as_the_exact_gap(density):
    # Poses on, beside and off a random map, floors from well below to well above their
    # gaps: the clearance bounds must never decide otherwise than the exact distances.
    from workbench.core.maps.mapgen import random_density_map

    grid = random_density_map(density, 8, size_m=(12.0, 9.0), start_xy=(1.0, 1.0), goal_xy=(11.0, 8.0))
    fields = static_fields(grid, CFG)
    rng = np.random.default_rng(4)
    xy = rng.uniform([-0.5, -0.5], [12.5, 9.5], (4000, 2))
    psi = rng.uniform(-np.pi, np.pi, 4000)
    gap = footprint_gap(fields, xy, psi, CFG)
    floor = gap + rng.normal(0.0, 0.1, 4000)
    floor[::7] = gap[::7]  # exactly at the gap: strictly below is False
    below = footprint_gap_below(fields, xy, psi, CFG, floor)
    np.testing.assert_array_equal(below, gap < floor)
    assert 0 < below.sum() < len(below)
