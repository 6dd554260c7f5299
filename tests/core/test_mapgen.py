import numpy as np
import pytest
from scipy import ndimage

from workbench.config import Config
from workbench.core.fields import static_fields
from workbench.core.mapgen import (
    DEFAULT_CLEAR_RADIUS_M,
    ROBOT_HALF_DIAGONAL_M,
    draw_rectangles,
    random_density_map,
    rasterize,
)
from workbench.errors import InputError

SMALL = dict(size_m=(20.0, 20.0), start_xy=(2.0, 2.0), goal_xy=(18.0, 17.0))


@pytest.mark.parametrize("density", [0.15, 0.25, 0.35, 0.55])
def test_density_within_one_percent(density):
    grid = random_density_map(density, seed=4, **SMALL)
    assert abs(grid.occupied.mean() - density) <= 0.01


def test_paper_size_map_hits_density_and_shape():
    grid = random_density_map(0.25, seed=0)
    assert grid.shape == (600, 600)
    assert grid.resolution_m == pytest.approx(0.1)
    assert abs(grid.occupied.mean() - 0.25) <= 0.01


def test_same_seed_same_map_other_seed_other_map():
    a = random_density_map(0.3, seed=11, **SMALL)
    b = random_density_map(0.3, seed=11, **SMALL)
    c = random_density_map(0.3, seed=12, **SMALL)
    assert np.array_equal(a.occupied, b.occupied)
    assert not np.array_equal(a.occupied, c.occupied)


def test_generator_argument_is_used():
    a = random_density_map(0.2, seed=np.random.default_rng(5), **SMALL)
    b = random_density_map(0.2, seed=5, **SMALL)
    assert np.array_equal(a.occupied, b.occupied)


@pytest.mark.parametrize("seed", range(5))
def test_start_and_goal_clear_for_the_inflated_robot(seed):
    grid = random_density_map(0.45, seed=seed, **SMALL)
    fields = static_fields(grid, Config())
    pts = np.array([SMALL["start_xy"], SMALL["goal_xy"]])
    # Free in the inflated grid, and the footprint fits in any orientation.
    assert fields.is_free(pts).all()
    assert (fields.clearance_at(pts) >= ROBOT_HALF_DIAGONAL_M).all()
    assert (fields.clearance_at(pts) >= DEFAULT_CLEAR_RADIUS_M - grid.resolution_m).all()


def test_rectangle_sides_in_range():
    rng = np.random.default_rng(0)
    rects = draw_rectangles(rng, 2000, (400, 400), 0.1)
    assert rects.side_m.min() >= 0.5 and rects.side_m.max() <= 3.0
    inside = (rects.r0 > 0) & (rects.c0 > 0) & (rects.r1 < 400) & (rects.c1 < 400)
    w = (rects.c1 - rects.c0)[inside]
    h = (rects.r1 - rects.r0)[inside]
    assert w.min() >= 5 and w.max() <= 30 and h.min() >= 5 and h.max() <= 30
    # Uniform sides: the mean is near the middle of the range.
    assert abs(rects.side_m.mean() - 1.75) < 0.05


def test_isolated_obstacles_are_rectangles_of_the_right_size():
    grid = random_density_map(0.03, seed=2, size_m=(40.0, 40.0), start_xy=None, goal_xy=None)
    labels, n = ndimage.label(grid.occupied)
    sides = []
    for idx, sl in enumerate(ndimage.find_objects(labels), start=1):
        on_border = sl[0].start == 0 or sl[1].start == 0 or sl[0].stop == grid.height or sl[1].stop == grid.width
        blob = labels[sl] == idx
        if blob.all() and not on_border:  # a lone, unclipped rectangle
            sides.extend(blob.shape)
    assert len(sides) >= 20
    sides = np.array(sides)
    assert sides.max() <= 30  # 3 m at 0.1 m cells
    # 0.5 m at 0.1 m cells; the last rectangle may be cut by rows to hit the density.
    assert (sides < 5).sum() <= 1


def test_rasterize_counts_union():
    rng = np.random.default_rng(1)
    rects = draw_rectangles(rng, 50, (60, 80), 0.1)
    slow = np.zeros((60, 80), bool)
    for r0, r1, c0, c1 in zip(rects.r0, rects.r1, rects.c0, rects.c1):
        slow[r0:r1, c0:c1] = True
    assert np.array_equal(rasterize(rects, (60, 80)), slow)


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.0, float("nan")])
def test_bad_density_rejected(bad):
    with pytest.raises(InputError, match="density"):
        random_density_map(bad, seed=0, **SMALL)


def test_start_off_map_rejected():
    with pytest.raises(InputError, match="start"):
        random_density_map(0.2, seed=0, size_m=(20, 20), start_xy=(25, 2), goal_xy=(5, 5))
