import math

import numpy as np
import pytest
from small_maps import GOAL, START, make_config, random_problem, rect_problem

from workbench.core.geometry import path_length_m
from workbench.core.planning.planners.astar import plan_astar, plan_theta_star
from workbench.core.validity import validity_checker

SEEDS = [0, 1, 5, 7]


def _check(problem, result):
    assert result.success, result.reason
    xy = result.path_xy
    assert np.allclose(xy[0], problem.start_xy) and np.allclose(xy[-1], problem.goal_xy)
    assert validity_checker(problem.fields).polyline_free(xy)


@pytest.mark.parametrize("seed", SEEDS)
def test_astar_and_any_angle_paths_are_valid_and_any_angle_is_never_longer(seed):
    problem = random_problem(seed, 0.3)
    cfg = make_config()
    a = plan_astar(problem, cfg, np.random.default_rng(0))
    t = plan_theta_star(problem, cfg, np.random.default_rng(0))
    _check(problem, a)
    _check(problem, t)
    straight = math.dist(START, GOAL)
    assert straight - 1e-9 <= path_length_m(t.path_xy) <= path_length_m(a.path_xy) + 1e-9


def test_astar_is_optimal_on_an_open_grid():
    problem = rect_problem([], start=(1.05, 1.05), goal=(11.05, 6.05))
    a = plan_astar(problem, make_config(), None)
    _check(problem, a)
    # 8-connected optimum between cell centres: 50 diagonal + 50 straight steps of 0.1 m.
    assert path_length_m(a.path_xy) == pytest.approx(5.0 * math.sqrt(2) + 5.0)
    t = plan_theta_star(problem, make_config(), None)
    assert path_length_m(t.path_xy) == pytest.approx(math.dist((1.05, 1.05), (11.05, 6.05)))
    assert len(t.path_xy) == 2


def test_any_angle_goes_round_a_wall_tightly():
    # A wall from x=5 to 6 up to y=10: the taut path touches the inflated corner.
    problem = rect_problem([(5.0, 0.0, 6.0, 10.0)], start=(2.0, 2.0), goal=(10.0, 2.0))
    t = plan_theta_star(problem, make_config(), None)
    a = plan_astar(problem, make_config(), None)
    _check(problem, t)
    corner = (5.0 - 0.35, 10.0 + 0.35)
    lower = math.dist((2, 2), corner) + 1.0 + math.dist((6.35, 10.35), (10, 2))
    assert lower - 0.3 <= path_length_m(t.path_xy) <= path_length_m(a.path_xy)
    assert path_length_m(t.path_xy) < 0.98 * path_length_m(a.path_xy)


def test_unreachable_goal_and_blocked_start_fail_with_a_reason():
    walled = rect_problem([(7.0, 0.0, 8.0, 15.0)])
    r = plan_astar(walled, make_config(), None)
    assert not r.success and "not reachable" in r.reason and len(r.path_xy) == 0
    assert not plan_theta_star(walled, make_config(), None).success
    blocked = rect_problem([(1.0, 1.0, 2.0, 2.0)])
    r = plan_astar(blocked, make_config(), None)
    assert not r.success and "start" in r.reason
