import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from workbench.core.maps.grid import OccupancyGrid, merged_boxes, square_maximum
from workbench.errors import InputError


def test_world_cell_round_trip():
    g = OccupancyGrid(np.zeros((30, 40), bool), 0.1, (-1.0, 2.0))
    cells = np.array([[0, 0], [39, 29], [10, 5]])
    np.testing.assert_array_equal(g.world_to_cell(g.cell_to_world(cells)), cells)
    assert g.bounds_m == pytest.approx((-1.0, 2.0, 3.0, 5.0))


def test_lookup_and_off_map_is_occupied():
    occ = np.zeros((10, 10), bool)
    occ[2, 7] = True  # row = y index, col = x index
    g = OccupancyGrid(occ, 1.0)
    assert g.is_occupied([7.5, 2.5]) and not g.is_occupied([2.5, 7.5])
    assert g.is_occupied([-0.5, 3.0]) and g.is_occupied([3.0, 10.5])


def test_bad_grids_are_input_errors():
    with pytest.raises(InputError, match="resolution"):
        OccupancyGrid(np.zeros((3, 3), bool), 0.0)
    with pytest.raises(InputError, match="2-D"):
        OccupancyGrid(np.zeros(3, bool), 0.1)


def test_inflated_and_painting_copy():
    g = OccupancyGrid(np.zeros((20, 20), bool), 0.1)
    p = g.with_cells(np.array([10]), np.array([10]), True)
    assert not g.occupied.any() and p.occupied[10, 10]
    inf = p.inflated(0.2)
    assert inf.occupied[10, 12] and not inf.occupied[10, 13]


@given(st.integers(0, 2**31 - 1), st.floats(0.05, 0.6))
@settings(max_examples=40, deadline=None)
def test_merged_boxes_cover_exactly_the_occupied_cells(seed, density):
    occ = np.random.default_rng(seed).random((23, 31)) < density
    boxes = merged_boxes(occ)
    cover = np.zeros(occ.shape, dtype=int)
    for r0, r1, c0, c1 in boxes:
        cover[r0:r1, c0:c1] += 1
    assert np.array_equal(cover, occ.astype(int))  # every cell once, nothing else


def test_a_solid_rectangle_is_one_box():
    occ = np.zeros((20, 20), dtype=bool)
    occ[3:12, 5:9] = True
    assert merged_boxes(occ).tolist() == [[3, 12, 5, 9]]


@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.3), st.integers(0, 12), st.integers(1, 40), st.integers(1, 40))
@settings(max_examples=60, deadline=None)
def test_the_square_maximum_is_the_maximum_filter_of_its_size(seed, density, radius, rows, cols):
    rng = np.random.default_rng(seed)
    mask = rng.random((rows, cols)) < density
    assert np.array_equal(square_maximum(mask, radius), ndimage.maximum_filter(mask, size=2 * radius + 1))
    values = np.where(mask, np.inf, rng.random((rows, cols)))
    assert np.array_equal(square_maximum(values, radius),
                          ndimage.maximum_filter(values, size=2 * radius + 1, mode="nearest"))
    whole = rng.integers(-5, 5, size=(rows, cols), dtype=np.int32)  # the fields' squared distances are int32
    assert np.array_equal(square_maximum(whole, radius), ndimage.maximum_filter(whole, size=2 * radius + 1))
