import math

import numpy as np
import pytest
from small_maps import make_config, random_problem, rect_problem

from workbench.config import Config, with_value
from workbench.core.geometry import wrap_angle
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.dubins import dubins_lengths
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.planners.hybrid_astar import plan_hybrid_astar, turn_then_straight_m
from workbench.core.validity import validity_checker


def _check(problem, result):
    assert result.success, result.reason
    xy = result.path_xy
    assert np.allclose(xy[0], problem.start_xy) and np.allclose(xy[-1], problem.goal_xy)
    assert validity_checker(problem.fields).polyline_free(xy)


def _max_turn_rate(xy):
    """Largest heading change per metre between consecutive segments (1/m)."""
    d = np.diff(xy, axis=0)
    L = np.hypot(d[:, 0], d[:, 1])
    keep = L > 1e-9
    d, L = d[keep], L[keep]
    psi = np.arctan2(d[:, 1], d[:, 0])
    dpsi = np.abs(wrap_angle(np.diff(psi)))
    return float(np.max(dpsi / (0.5 * (L[:-1] + L[1:]))))


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_paths_are_collision_free_and_respect_the_turning_radius(seed):
    problem = random_problem(seed, 0.2)
    cfg = make_config()
    r = plan_hybrid_astar(problem, cfg, None)
    _check(problem, r)
    radius = cfg.robot.v_max_mps / cfg.robot.w_max_radps
    # Waypoints are chords of arcs of radius >= r: a chord turns by its arc angle over a
    # slightly shorter length (0.6 m arcs at r = 0.8 m: 2.4 % more).
    assert _max_turn_rate(r.path_xy) <= 1.0 / radius * 1.05


def test_given_start_heading_is_the_first_direction():
    problem = rect_problem([], start=(3.0, 3.0), goal=(12.0, 12.0), start_heading_rad=math.pi)
    r = plan_hybrid_astar(problem, make_config(), None)
    _check(problem, r)
    d = r.path_xy[1] - r.path_xy[0]
    # The first chord (about one primitive, 0.6 m, long) turns by about half its arc angle
    # (0.375 rad at full curvature) away from the start heading; the goal lies behind.
    chord = float(np.hypot(*d))
    radius = 0.8
    assert chord <= 0.7
    assert abs(wrap_angle(math.atan2(d[1], d[0]) - math.pi)) <= 0.5 * 0.7 / radius


def test_deterministic():
    problem = random_problem(1, 0.2)
    a = plan_hybrid_astar(problem, make_config(), None)
    b = plan_hybrid_astar(problem, make_config(), None)
    assert np.array_equal(a.path_xy, b.path_xy)


def test_heuristic_is_the_free_heading_dubins_distance():
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-4, 4, (300, 2)), rng.uniform(0, 2 * np.pi, 300)])
    h = turn_then_straight_m(poses, (0.0, 0.0), 0.8)
    headings = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    best = np.min([dubins_lengths(poses, np.array([0.0, 0.0, a]), 0.8) for a in headings], axis=0)
    assert np.all(h <= best + 1e-6)  # a lower bound everywhere
    outside = np.hypot(poses[:, 0], poses[:, 1]) > 2 * 0.8
    assert np.allclose(h[outside], best[outside], atol=0.02)  # and exact away from the circles


def test_unreachable_goal_fails_with_a_reason():
    walled = rect_problem([(7.0, 0.0, 8.0, 15.0)])
    r = plan_hybrid_astar(walled, make_config(), None)
    assert not r.success and "not reachable" in r.reason and len(r.path_xy) == 0


def test_nodes_the_grid_heuristic_cannot_join_to_the_goal_end_the_search_with_a_reason():
    # A corner of a random-nav map (seed 36) where, facing north-east, every primitive
    # from the start ends on cells the heuristic's grid does not join to the goal: their
    # infinite heuristic once crashed the shot schedule (int(inf)).
    occ = np.zeros((60, 60), dtype=bool)
    for r0, r1, c0, c1 in [(29, 55, 11, 35), (0, 16, 33, 60), (16, 38, 40, 48), (44, 60, 46, 59)]:
        occ[r0:r1, c0:c1] = True
    config = with_value(Config(), "map.inflation_radius_m", 0.4)
    fields = static_fields(OccupancyGrid(occ, 0.1), config)
    problem = PlanProblem(fields, (1.93297302686457, 2.063682424890959), (0.45, 4.35),
                          start_heading_rad=0.7806061202019388)
    result = plan_hybrid_astar(problem, config, None)
    assert not result.success and result.reason == "open list exhausted"
