import itertools

import numpy as np
import pytest
from scipy import ndimage

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.mapgen import (
    DEFAULT_CLEAR_RADIUS_M,
    ROBOT_HALF_DIAGONAL_M,
    draw_rectangles,
    random_density_map,
    rasterize,
)
from workbench.core.validity import validity_checker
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
    assert validity_checker(fields).points_free(pts).all()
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
    labels, _n = ndimage.label(grid.occupied)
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


# --- built-in maps -----------------------------------------------------------------

from pathlib import Path  # noqa: E402

from workbench.core.maps.mapgen import BUILTIN_MAPS, WAREHOUSE_NARROW_GAP_M, builtin_map, office_map, warehouse_map  # noqa: E402
from workbench.core.maps.mapio import encode_pgm, load_map  # noqa: E402
from workbench.core.planning.reachability import check_endpoints, reachable  # noqa: E402

SHIPPED = Path(__file__).resolve().parents[3] / "maps"


@pytest.mark.parametrize("name", list(BUILTIN_MAPS))
def test_builtin_endpoints_are_free_and_connected(name):
    m = BUILTIN_MAPS[name]
    fields = static_fields(m.make(), Config())
    check_endpoints(fields, m.start_xy, m.goal_xy)
    assert reachable(fields, m.start_xy, m.goal_xy)


@pytest.mark.parametrize("name", list(BUILTIN_MAPS))
def test_shipped_files_match_the_generators(name):
    grid = builtin_map(name)
    assert (SHIPPED / f"{name}.pgm").read_bytes() == encode_pgm(grid)
    loaded = load_map(SHIPPED / f"{name}.yaml")
    assert np.array_equal(loaded.occupied, grid.occupied) and loaded.resolution_m == 0.1


def test_builtin_sizes():
    assert warehouse_map().size_m == pytest.approx((40.0, 30.0))
    assert office_map().size_m == pytest.approx((30.0, 20.0))
    with pytest.raises(InputError, match="unknown built-in map"):
        builtin_map("mall")


def test_warehouse_narrow_passage_is_narrow_passable_and_needed():
    grid = warehouse_map()
    fields = static_fields(grid, Config())
    assert WAREHOUSE_NARROW_GAP_M < 1.4
    # The gap along the east wall beside a rack end (rack row at y 13.3-14.2).
    row = int(13.75 / grid.resolution_m)
    free_run = ~grid.occupied[row, int(36.0 / 0.1) : int(40.0 / 0.1)]
    assert free_run.sum() == round(WAREHOUSE_NARROW_GAP_M / grid.resolution_m)
    # Still passable for the inflated robot, all along its length.
    ys = np.arange(4.0, 25.0, 0.1)
    assert validity_checker(fields).points_free(np.column_stack([np.full_like(ys, 39.15), ys])).all()
    # And the suggested goal can only be reached through it.
    m = BUILTIN_MAPS["warehouse"]
    rows, cols = np.mgrid[40:250, 386:397]
    blocked = grid.with_cells(rows.ravel(), cols.ravel(), True)
    assert not reachable(static_fields(blocked, Config()), m.start_xy, m.goal_xy)


def test_office_doors_connect_every_room():
    fields = static_fields(office_map(), Config())
    corridor = (2.0, 10.0)
    xs = np.linspace(0.3, 23.8, 6)
    centres = [((a + b) / 2, y) for a, b in itertools.pairwise(xs) for y in (5.5, 13.0)] + [(27.0, 10.0)]
    assert all(reachable(fields, corridor, c) for c in centres)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=20, deadline=None)
@given(
    density=st.floats(0.02, 0.6),
    seed=st.integers(0, 2**32),
    w=st.floats(12.0, 25.0),
    h=st.floats(12.0, 25.0),
)
def test_density_property(density, seed, w, h):
    grid = random_density_map(density, seed=seed, size_m=(w, h), start_xy=(2, 2), goal_xy=(w - 2, h - 2))
    assert abs(grid.occupied.mean() - density) <= 0.01
    assert not grid.is_occupied([(2, 2), (w - 2, h - 2)]).any()
