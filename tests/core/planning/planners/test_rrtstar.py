import numpy as np
import pytest
from small_maps import make_config, random_problem, rect_problem

from workbench.core.geometry import path_length_m
from workbench.core.planning.planners.rrtstar import plan_rrtstar
from workbench.core.validity import validity_checker


def _check(problem, result):
    assert result.success, result.reason
    xy = result.path_xy
    assert np.allclose(xy[0], problem.start_xy) and np.allclose(xy[-1], problem.goal_xy)
    assert validity_checker(problem.fields).polyline_free(xy)


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_paths_are_collision_free_and_join_start_to_goal(seed):
    problem = random_problem(seed, 0.2)
    cfg = make_config()
    r = plan_rrtstar(problem, cfg, np.random.default_rng(seed))
    _check(problem, r)
    assert r.stats["nodes"] <= cfg.global_planner.max_nodes
    assert r.tree_edges.shape == (r.stats["nodes"] - 1, 2, 2)
    # Every tree edge is itself collision-free (they are all checked before insertion).
    edges = r.tree_edges

    assert validity_checker(problem.fields).segments_free(edges[:, 0], edges[:, 1]).all()


def test_same_seed_same_path_other_seed_other_path():
    problem = random_problem(1, 0.2)
    cfg = make_config()
    a = plan_rrtstar(problem, cfg, np.random.default_rng(7))
    b = plan_rrtstar(problem, cfg, np.random.default_rng(7))
    c = plan_rrtstar(problem, cfg, np.random.default_rng(8))
    assert np.array_equal(a.path_xy, b.path_xy)
    assert not np.array_equal(a.path_xy, c.path_xy)


def test_first_solution_mode_stops_early_and_refinement_does_not_lengthen():
    problem = random_problem(5, 0.2)
    first = plan_rrtstar(problem, make_config(**{"rrtstar.continue_after_solution": False}), np.random.default_rng(3))
    full = plan_rrtstar(problem, make_config(), np.random.default_rng(3))
    _check(problem, first)
    _check(problem, full)
    assert first.stats["stop"] == "first solution"
    assert first.stats["nodes"] <= full.stats["nodes"]
    # Same random stream: the refined tree contains the first solution's tree, rewiring only shortens.
    assert path_length_m(full.path_xy) <= path_length_m(first.path_xy) + 1e-9


def test_rewiring_finds_a_near_straight_path_in_open_space():
    problem = rect_problem([], start=(1.0, 1.0), goal=(13.0, 1.0))
    r = plan_rrtstar(problem, make_config(**{"global_planner.converge_iterations": 2000}), np.random.default_rng(0))
    _check(problem, r)
    assert path_length_m(r.path_xy) < 1.1 * 12.0


def test_node_cap_and_failure_reason():
    walled = rect_problem([(7.0, 0.0, 8.0, 15.0)])
    cfg = make_config(**{"global_planner.max_nodes": 300})
    r = plan_rrtstar(walled, cfg, np.random.default_rng(0))
    assert not r.success and "no path" in r.reason and len(r.path_xy) == 0
    assert r.stats["nodes"] <= 300
    blocked = rect_problem([(1.0, 1.0, 2.0, 2.0)])
    assert "start" in plan_rrtstar(blocked, cfg, np.random.default_rng(0)).reason
