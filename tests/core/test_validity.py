"""The one validity checker: states, motions, polylines and footprint poses on a grid."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from small_maps import random_problem

from workbench.config import Config
from workbench.core.footprint import checker_for
from workbench.core.geometry import densify, segment_samples
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.raster import Raster
from workbench.core.validity import ValidityChecker, validity_checker

CFG = Config()


def _block_fields():
    occ = np.zeros((50, 50), dtype=bool)
    occ[20:30, 20:30] = True  # a 1 m block at x, y in [2, 3); inflated by 0.35 m
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


BLOCK = _block_fields()
FREE = validity_checker(BLOCK)
MAP = random_problem(3, 0.3).fields


def test_points_segments_and_polylines_on_a_block_and_the_map_edge():
    assert FREE.points_free([[2.5, 2.5], [0.5, 0.5], [-1, 0], [1.8, 2.5], [np.nan, 1.0]]).tolist() == [
        False, True, False, False, False]
    ok = FREE.segments_free([[0.5, 2.5], [0.5, 0.5], [1.0, 1.0]], [[4.5, 2.5], [4.5, 0.5], [6.0, 1.0]])
    assert ok.tolist() == [False, True, False]
    assert FREE.polyline_free([[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]])
    assert not FREE.polyline_free([[0.5, 0.5], [4.5, 4.5]])
    assert FREE.polyline_free([[0.5, 0.5]]) and not FREE.polyline_free([[2.5, 2.5]])
    assert FREE.segments_free(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)


def test_one_end_point_serves_every_segment():
    a = np.array([[0.5, 0.5], [0.5, 4.5], [4.5, 4.5]])
    assert FREE.segments_free(a, [4.5, 0.5]).tolist() == FREE.segments_free(a, np.tile([4.5, 0.5], (3, 1))).tolist()


def test_state_free_agrees_with_points_free():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1.0, 6.0, (2000, 2))
    expected = FREE.points_free(pts)
    assert expected.any() and not expected.all()
    assert [FREE.state_free(x, y) for x, y in pts] == expected.tolist()
    assert not FREE.state_free(np.nan, 1.0)
    # The same rule as the fields' cells: on the map and not inflated.
    inside = BLOCK.grid.in_bounds(pts)
    assert np.array_equal(expected, inside & ~BLOCK.grid.lookup(BLOCK.inflated, pts, outside=True))


@st.composite
def _polylines(draw):
    n = draw(st.integers(1, 6))
    coords = st.floats(-0.5, 5.5, allow_nan=False)
    return np.array([[draw(coords), draw(coords)] for _ in range(n)])


@given(_polylines())
@settings(max_examples=200, deadline=None)
def test_a_free_polyline_has_every_half_cell_sample_off_the_inflated_grid(path):
    dense = densify(path, 0.5 * BLOCK.grid.resolution_m)
    on_inflated = BLOCK.grid.lookup(BLOCK.inflated, dense, outside=True)
    assert FREE.polyline_free(path) == (not on_inflated.any())


@given(_polylines().filter(lambda p: len(p) >= 2))
@settings(max_examples=200, deadline=None)
def test_a_segment_is_free_exactly_when_all_its_points_are(path):
    a, b = path[:-1], path[1:]
    ok = FREE.segments_free(a, b)
    for i in range(len(a)):
        pts, _, _, _ = segment_samples(a[i:i + 1], b[i:i + 1], FREE.spacing_m)
        assert ok[i] == FREE.points_free(pts).all()


def test_without_a_robot_poses_are_their_centres():
    rng = np.random.default_rng(2)
    xy = rng.uniform(0.0, 5.0, (500, 2))
    psi = rng.uniform(-np.pi, np.pi, 500)
    assert np.array_equal(FREE.poses_free(xy, psi), FREE.points_free(xy))
    with pytest.raises(ValueError):
        FREE.poses_free_exact(xy, psi)


def test_footprint_cover_nearly_agrees_with_the_exact_rectangle():
    body = validity_checker(MAP, CFG.robot)
    rng = np.random.default_rng(0)
    xy = rng.uniform(0.5, 14.5, (3000, 2))
    psi = rng.uniform(-np.pi, np.pi, 3000)
    clear = body.poses_free(xy, psi)
    assert clear.any() and not clear.all()
    exact = body.poses_free_exact(xy, psi)
    assert np.array_equal(exact, ~checker_for(MAP.grid, CFG.robot, MAP.clearance_m).collides(xy, psi))
    # Nearly conservative: the look-up rounds to cell centres, so a few poses called clear
    # touch an obstacle cell; the exact validation catches those.
    assert (~exact[clear]).mean() < 0.03
    # With one more half cell diagonal of margin the cover is fully conservative.
    centres = body.cover_centres(xy, psi)
    strict = (body.clearance_m(centres) >= body.need_m + 0.5 * np.sqrt(2) * MAP.grid.resolution_m).all(axis=-1)
    assert strict.any() and exact[strict].all()


def test_body_motions_are_stricter_than_centre_motions():
    body = validity_checker(MAP, CFG.robot)
    centre = validity_checker(MAP)
    rng = np.random.default_rng(1)
    a = rng.uniform(0.5, 14.5, (500, 2))
    b = a + rng.normal(0, 1.5, (500, 2))
    point_ok = centre.segments_free(a, b)
    body_ok = body.segments_free(a, b)
    assert body_ok.any() and (point_ok & ~body_ok).any()
    assert not np.any(body_ok & ~point_ok)


def test_clearance_reads_the_edt_and_zero_off_the_map():
    pts = np.array([[1.05, 1.05], [2.5, 2.5], [-1.0, 1.0]])
    assert FREE.clearance_m(pts) == pytest.approx(BLOCK.clearance_at(pts))
    assert FREE.clearance_m(pts)[2] == 0.0


def test_one_checker_per_fields_and_robot():
    assert validity_checker(BLOCK) is FREE
    body = validity_checker(BLOCK, CFG.robot)
    assert body is validity_checker(BLOCK, CFG.robot) and body is not FREE
    assert validity_checker(_block_fields()) is not FREE
    assert isinstance(body, ValidityChecker) and body.robot is CFG.robot


def test_raster_matches_the_grid_lookup_everywhere():
    grid = BLOCK.grid
    values = np.arange(grid.occupied.size, dtype=float).reshape(grid.shape)
    raster = Raster(grid, values, outside=-1.0)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 6, size=(500, 2))
    assert np.array_equal(raster(pts), grid.lookup(values, pts, outside=-1.0))
    assert raster(np.array([np.nan, 1.0])) == -1.0 and raster(np.array([np.inf, 1.0])) == -1.0
    on_map = rng.uniform(0.0, 4.999, size=(500, 2))
    assert np.array_equal(raster.at_cells(raster.cells(on_map)), raster(on_map))
