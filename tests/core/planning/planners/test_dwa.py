import numpy as np
from small_maps import make_config, rect_problem

from workbench.core.maps.fields import Mover
from workbench.core.planning.metrics import min_clearance_m
from workbench.core.planning.planners.dwa import plan_dwa
from workbench.core.validity import validity_checker


def _check(problem, result):
    assert result.success, result.reason
    xy = result.path_xy
    assert np.allclose(xy[0], problem.start_xy) and np.allclose(xy[-1], problem.goal_xy)
    assert validity_checker(problem.fields).polyline_free(xy)


def test_drives_to_the_goal_past_obstacles_near_the_guide():
    problem = rect_problem([(3.0, 6.0, 5.0, 8.0), (9.0, 6.0, 10.0, 8.0)])
    cfg = make_config()
    r = plan_dwa(problem, cfg, None)
    _check(problem, r)
    assert r.stats["sim_time_s"] > 0
    # The executed track keeps the rollout safety distance from the real obstacles.
    assert min_clearance_m(r.path_xy, problem.fields) >= cfg.map.inflation_radius_m


def test_goes_round_a_box_on_the_straight_line():
    problem = rect_problem([(6.5, 6.0, 7.5, 7.0)])  # the line start->goal crosses this box
    r = plan_dwa(problem, make_config(), None)
    _check(problem, r)


def test_a_wall_across_the_map_ends_stuck_not_in_a_hang():
    walled = rect_problem([(0.0, 7.0, 15.0, 7.5)])
    r = plan_dwa(walled, make_config(), None)
    assert not r.success and "stuck" in r.reason and len(r.path_xy) == 0


def test_runs_with_movers_and_is_deterministic():
    mover = Mover((7.0, 4.0), (0.0, 0.3), 0.3)
    problem = rect_problem([], movers=(mover,))
    a = plan_dwa(problem, make_config(), None)
    b = plan_dwa(problem, make_config(), None)
    _check(problem, a)
    assert np.array_equal(a.path_xy, b.path_xy)
