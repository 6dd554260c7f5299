import numpy as np
from scipy import ndimage

from workbench.config import Config
from workbench.core.maps.fields import Mover, dynamic_risk, risk_field, static_fields
from workbench.core.maps.grid import OccupancyGrid


def random_grid(seed=0, n=200, boxes=120):
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), bool)
    for _ in range(boxes):
        x, y = rng.integers(0, n, 2)
        w, h = rng.integers(5, 30, 2)
        occ[y : y + h, x : x + w] = True
    return OccupancyGrid(occ, 0.1)


def test_clearance_and_inflation():
    occ = np.zeros((100, 100), bool)
    occ[50, 50] = True
    f = static_fields(OccupancyGrid(occ, 0.1), Config())
    assert f.clearance_m[50, 50] == 0
    assert np.isclose(f.clearance_m[50, 55], 0.5)
    assert f.inflated[50, 53] and not f.inflated[50, 54]  # 0.3 m inside, 0.4 m outside 0.35 m
    assert f.occupancy_risk[50, 50] == 1.0 and f.occupancy_risk[50, 25] < 0.05


def test_map_edge_counts_as_a_wall():
    f = static_fields(OccupancyGrid(np.zeros((50, 60), bool), 0.1), Config())
    assert np.isclose(f.clearance_m[0, 30], 0.1) and np.isclose(f.clearance_m[25, 59], 0.1)
    assert f.inflated[2, 30] and not f.inflated[25, 30]


def test_narrow_passage_costs_more_than_open_space():
    occ = np.zeros((100, 100), bool)
    occ[40:60, :45] = True
    occ[40:60, 56:] = True  # a 1.1 m gap between x = 4.5 m and 5.6 m
    f = static_fields(OccupancyGrid(occ, 0.1), Config())
    assert f.passage_risk[50, 50] > 0.1
    assert f.passage_risk[22, 50] == 0.0


def test_each_field_is_its_formula_of_the_clearance():
    # The fields are read from per-value tables; here each one is worked out on the map.
    grid, cfg = random_grid(3), Config()
    f = static_fields(grid, cfg)
    r, inflation = cfg.risk, cfg.map.inflation_radius_m
    free = np.maximum(f.clearance_m - inflation, 0.0)
    assert np.array_equal(f.inflated, f.clearance_m <= inflation + 1e-9)
    assert np.array_equal(f.occupancy_risk, np.where(f.inflated, 1.0, np.exp(-free / r.occupancy_decay_m)))
    band = np.clip(1.0 - free / r.boundary_band_m, 0.0, 1.0)
    window = int(round(r.narrow_passage_width_m / grid.resolution_m)) | 1
    ridge = ndimage.maximum_filter(f.clearance_m, size=window, mode="nearest")
    narrow = np.clip(1.0 - 2.0 * ridge / (r.narrow_passage_width_m + 2 * inflation), 0.0, 1.0)
    assert np.array_equal(f.passage_risk, np.where(f.inflated, 1.0, np.maximum(band, narrow)))
    walled = np.pad(grid.occupied, 1, constant_values=True)
    edt = ndimage.distance_transform_edt(~walled)[1:-1, 1:-1] * grid.resolution_m
    assert np.array_equal(f.clearance_m, np.minimum(edt, f.clearance_m.max()))


def test_local_update_equals_full_recompute():
    grid, cfg = random_grid(), Config()
    before = static_fields(grid, cfg)
    for rows, cols, value in ((*np.mgrid[90:96, 120:124], True), (*np.mgrid[90:96, 120:124], False),
                              (*np.mgrid[0:4, 190:200], True)):  # the last one touches two map edges
        rows, cols = rows.ravel(), cols.ravel()
        painted = grid.with_cells(rows, cols, value)
        local = before.updated(painted, rows, cols, cfg)
        full = static_fields(painted, cfg)
        for name in ("inflated", "clearance_m", "occupancy_risk", "passage_risk"):
            np.testing.assert_array_equal(getattr(local, name), getattr(full, name), err_msg=name)


def test_dynamic_risk_follows_predicted_motion():
    grid = OccupancyGrid(np.zeros((100, 200), bool), 0.1)
    cfg = Config().risk
    d = dynamic_risk(grid, [Mover((5.0, 5.0), (1.0, 0.0))], cfg)
    ahead, behind = d[50, 65], d[50, 35]  # 1.5 m ahead and behind
    assert d.max() <= 1.0 and ahead > 0.3 and ahead > 5 * behind


def test_risk_field_weights():
    grid = random_grid(1, n=80, boxes=20)
    f = static_fields(grid, Config())
    movers = [Mover((4.0, 4.0), (0.5, 0.5))]
    base = Config().risk
    from dataclasses import replace

    phi = risk_field(f, movers, base)
    no_dyn = risk_field(f, movers, replace(base, lambda2=0.0))
    expected = base.lambda2 * dynamic_risk(grid, movers, base)
    np.testing.assert_allclose(phi - no_dyn, expected)
