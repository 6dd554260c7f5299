import numpy as np
from small_maps import random_problem

from workbench.config import Config
from workbench.core.footprint import checker_for
from workbench.core.planning.metrics import segments_free
from workbench.core.planning.planners.edge_check import FootprintSpace, FreeSpace, sparse_waypoints


def test_footprint_cover_agrees_with_the_exact_rectangle():
    cfg = Config()
    problem = random_problem(3, 0.3)
    fields = problem.fields
    space = FootprintSpace(fields, cfg.robot)
    rng = np.random.default_rng(0)
    xy = rng.uniform(0.5, 14.5, (3000, 2))
    psi = rng.uniform(-np.pi, np.pi, 3000)
    clear = space.poses(xy, psi)
    assert clear.any() and not clear.all()
    checker = checker_for(fields.grid, cfg.robot, fields.clearance_m)
    exact = checker.collides(xy[clear], psi[clear])
    # Nearly conservative: the look-up rounds to cell centres, so a few poses called clear
    # touch an obstacle cell; the exact validation catches those.
    assert exact.mean() < 0.03
    # With one more cell of margin the cover is fully conservative.
    strict = space._clear(xy[..., None, :] + space.offsets_m[:, None] * np.stack([np.cos(psi), np.sin(psi)], -1)[:, None, :])
    strict_clear = (strict >= space.need_m + 0.5 * np.sqrt(2) * fields.grid.resolution_m).all(axis=1)
    assert not checker.collides(xy[strict_clear], psi[strict_clear]).any()


def test_segment_checks_match_the_shared_rule_and_footprint_is_stricter():
    problem = random_problem(3, 0.3)
    fields = problem.fields
    rng = np.random.default_rng(1)
    a = rng.uniform(0.5, 14.5, (500, 2))
    b = a + rng.normal(0, 1.5, (500, 2))
    point = FreeSpace(fields).segments(a, b)
    assert np.array_equal(point, segments_free(fields.inflated, fields.grid, a, b))
    body = FootprintSpace(fields, Config().robot).segments(a, b)
    assert not np.any(body & ~point)


def test_sparse_waypoints_stay_free_and_keep_the_ends():
    problem = random_problem(1, 0.2)
    fields = problem.fields
    free = FreeSpace(fields)
    # A dense free trace: a densely sampled valid polyline from the any-angle planner.
    from workbench.core.planning.planners.astar import plan_astar

    path = plan_astar(problem, Config(), None).path_xy
    seg = np.diff(path, axis=0)
    n = np.maximum(np.ceil(np.hypot(*seg.T) / 0.05).astype(int), 1)
    dense = np.vstack([np.vstack([p + s * (np.arange(k) / k)[:, None] for p, s, k in zip(path[:-1], seg, n)]), path[-1:]])
    sparse = sparse_waypoints(free, dense, 0.6)
    assert len(sparse) < len(dense) / 5
    assert np.allclose(sparse[0], dense[0]) and np.allclose(sparse[-1], dense[-1])
    assert free.polyline(sparse)
