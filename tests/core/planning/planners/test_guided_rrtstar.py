"""The IPC planner: guided-sampling RRT* with the eq. 10 cost."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config, load_config, with_value
from workbench.core.geometry import densify
from workbench.core.maps.fields import risk_field, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning.planners import cost, guides, refinement
from workbench.core.planning.planners import guided_rrtstar as G
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.reachability import reachable
from workbench.core.validity import validity_checker

CFG = Config()
REPO_ROOT = Path(__file__).resolve().parents[4]
START, GOAL = (1.5, 1.5), (13.5, 13.5)


def _problem(seed: int, density: float = 0.2) -> PlanProblem:
    grid = random_density_map(density, seed, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    return PlanProblem(static_fields(grid, CFG), START, GOAL)


def _density(problem):
    return cost.cost_density(problem.fields, risk_field(problem.fields, [], CFG.risk), CFG.global_planner)


def test_finds_a_free_path_from_start_to_goal_with_tree_and_stats():
    problem = _problem(1)
    result = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(0))
    assert result.success, result.reason
    p = result.path_xy
    assert np.allclose(p[0], START) and np.allclose(p[-1], GOAL)
    assert validity_checker(problem.fields).polyline_free(p)
    assert result.tree_edges.ndim == 3 and result.tree_edges.shape[1:] == (2, 2)
    assert result.stats["nodes"] == len(result.tree_edges) + 1 <= CFG.global_planner.max_nodes
    assert result.stats["first_solution_s"] is not None
    assert result.stats["best_cost"] <= result.stats["tree_cost"] + 1e-9


def test_same_seed_same_path():
    problem = _problem(1)
    a = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(5))
    b = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(5))
    assert a.success and np.array_equal(a.path_xy, b.path_xy)
    assert np.array_equal(a.tree_edges, b.tree_edges)


def test_node_cap_is_respected():
    cfg = with_value(CFG, "global_planner.max_nodes", 40)
    result = G.plan_guided_rrtstar(_problem(3), cfg, np.random.default_rng(0))
    assert result.stats["nodes"] <= 40


def test_samples_take_the_goal_at_its_bias_and_follow_the_frontier_as_it_moves():
    fields = static_fields(OccupancyGrid(np.zeros((150, 150), bool), 0.1), CFG)
    gp = with_value(CFG, "global_planner.eta", 1.0).global_planner  # every other sample guided
    sampler = G.GuidedSampler(fields, GOAL, gp, np.random.default_rng(0))
    guide = np.array([[1.0, 7.5], [14.0, 7.5]])
    sampler.set_guide(guide, follow=True)
    dense = densify(guide, 0.5 * gp.guide_sigma_m)
    w = sampler.window()

    def draw(n):
        points = np.array([sampler() for _ in range(n)])
        at_goal = (points == GOAL).all(axis=1)
        return at_goal.mean(), points[~at_goal]

    goal_share, guided = draw(3000)
    assert abs(goal_share - gp.goal_bias) < 0.02
    assert abs(guided[:, 0].mean() - dense[: w + 1, 0].mean()) < 0.4
    # The frontier moves on: the very next guided samples are about the new window (the
    # batch keeps random numbers, not points about the old frontier).
    sampler.reached(dense[2 * w - 2])
    lo = sampler.frontier
    assert lo >= 2 * w - 2
    _, guided = draw(300)
    assert abs(guided[:, 0].mean() - dense[lo : lo + w + 1, 0].mean()) < 0.4


def test_cost_density_is_infinite_on_inflated_cells_and_the_map_edge():
    problem = _problem(4)
    d = _density(problem)
    f = problem.fields
    assert np.all(np.isinf(d[f.inflated]))
    assert np.all(np.isinf(d[0, :])) and np.all(np.isinf(d[:, -1]))
    finite = np.isfinite(d)
    assert np.all(d[finite] >= CFG.global_planner.alpha)


def test_coarse_guide_connects_start_and_goal():
    problem = _problem(5)
    guide = guides.coarse_guide(problem.fields, _density(problem), START, GOAL, 0.3)
    if guide is None:  # only passages narrower than a coarse cell: the pooled guide finds them
        guide = guides.coarse_guide(problem.fields, _density(problem), START, GOAL, 0.3, pooled=True)
    assert guide is not None
    assert np.allclose(guide[0], START) and np.allclose(guide[-1], GOAL)
    assert np.all(np.hypot(*np.diff(guide[1:-1], axis=0).T) <= 0.3 * np.sqrt(2) + 1e-9)


@given(st.integers(0, 10_000))
@settings(max_examples=15, deadline=None)
def test_refinement_never_raises_the_cost_and_stays_free(seed):
    problem = _problem(seed % 50)
    if not reachable(problem.fields, START, GOAL):
        return
    density = _density(problem)
    guide = guides.coarse_guide(problem.fields, density, START, GOAL, 0.3)
    edge_cost = cost.EdgeCost(problem.fields.grid, density)
    if guide is None or not np.isfinite(cost.path_cost(guide, edge_cost, CFG.global_planner.gamma)):
        return
    gamma = CFG.global_planner.gamma
    refined = refinement.refine_path(guide, edge_cost, gamma, CFG.global_planner.shortcut_window)
    assert cost.path_cost(refined, edge_cost, gamma) <= cost.path_cost(guide, edge_cost, gamma) + 1e-9
    assert np.allclose(refined[0], START) and np.allclose(refined[-1], GOAL)
    assert validity_checker(problem.fields).polyline_free(refined)


def test_blocked_goal_fails_with_a_reason():
    occ = np.zeros((100, 100), dtype=bool)
    occ[40:60, 40:60] = True
    problem = PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (1.0, 1.0), (5.0, 5.0))
    result = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(0))
    assert not result.success and "goal" in result.reason


def test_walled_off_goal_fails_within_the_node_cap():
    occ = np.zeros((100, 100), dtype=bool)
    occ[:, 50:53] = True  # a full wall
    cfg = with_value(CFG, "global_planner.max_nodes", 300)
    problem = PlanProblem(static_fields(OccupancyGrid(occ, 0.1), cfg), (2.0, 5.0), (8.0, 5.0))
    result = G.plan_guided_rrtstar(problem, cfg, np.random.default_rng(0))
    assert not result.success and "not reachable" in result.reason


def _door_problem(first_row: int, door_cells: int) -> PlanProblem:
    """A wall across a 10 m x 6 m map with one door of ``door_cells`` cells from ``first_row``."""
    occ = np.zeros((60, 100), dtype=bool)
    occ[:, 48:52] = True
    occ[first_row : first_row + door_cells, 48:52] = False
    return PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.0, 3.0), (8.0, 3.0))


def test_a_passage_narrower_than_a_coarse_cell_is_found_by_the_corridor_guide():
    # Inflated, the 0.8 m door leaves rows 35-36 free; the 0.3 m coarse cells sample rows 34 and 37.
    problem = _door_problem(32, 8)
    f = problem.fields
    density = _density(problem)
    assert guides.coarse_guide(f, density, (2.0, 3.0), (8.0, 3.0), CFG.global_planner.guide_cell_m) is None
    pooled = guides.coarse_guide(f, density, (2.0, 3.0), (8.0, 3.0), CFG.global_planner.guide_cell_m, pooled=True)
    band = guides.corridor_guide(f, density, (2.0, 3.0), (8.0, 3.0), pooled, CFG.global_planner.corridor_half_width_m)
    whole = guides.coarse_guide(f, density, (2.0, 3.0), (8.0, 3.0), f.grid.resolution_m)
    assert band is not None and validity_checker(f).polyline_free(band)
    # Within the band the full-resolution search finds the same shortest path as on the whole map.
    assert np.hypot(*np.diff(band, axis=0).T).sum() == pytest.approx(np.hypot(*np.diff(whole, axis=0).T).sum())
    result = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(0))
    assert result.success and result.stats["guide"] == "corridor"
    assert validity_checker(f).polyline_free(result.path_xy)


def test_a_closed_door_is_proved_unreachable_before_any_tree_growth():
    problem = _door_problem(30, 6)  # a 0.6 m door: closed once inflated by 0.35 m on both sides
    assert not reachable(problem.fields, (2.0, 3.0), (8.0, 3.0))
    result = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(0))
    assert not result.success and "not reachable" in result.reason
    assert result.stats["nodes"] == 1


# --- the length-bounded first guide ------------------------------------------------------


def _wall_with_gap(gap_m: float) -> PlanProblem:
    """A 20 x 20 m map with a wall across x = 10 that is open above y = 17 and has a gap
    of ``gap_m`` at y = 11.5 (off the straight line): through the gap the route is about
    16.3 m, round the wall about 23 m."""
    occ = np.zeros((200, 200), dtype=bool)
    occ[:170, 95:105] = True
    half = int(round(gap_m / 0.1)) // 2
    occ[115 - half:115 + half, 95:105] = False
    return PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.0, 10.0), (18.0, 10.0))


def _first_guide(problem, cfg=CFG):
    gp = cfg.global_planner
    density = cost.cost_density(problem.fields, risk_field(problem.fields, [], cfg.risk), gp)
    start, goal = np.asarray(problem.start_xy), np.asarray(problem.goal_xy)
    guide, _ = guides.first_guide(problem.fields, density, start, goal, gp)
    return density, cost.EdgeCost(problem.fields.grid, density), guide


def test_a_narrow_gap_beats_a_far_longer_way_round_that_the_cost_alone_prefers():
    from workbench.core.geometry import path_length_m

    problem = _wall_with_gap(0.9)  # clearance 0.45 m in the gap: cells of the ring round the inflated wall
    gp = CFG.global_planner
    density, edge_cost, guide = _first_guide(problem)
    assert path_length_m(guide) > 1.3 * 16.0  # the eq. 10 cost alone goes round the wall
    bounded, which, _ = guides.length_bounded_guide(problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost, gp)
    assert which == "length"
    assert path_length_m(bounded) < 1.1 * 16.0
    assert validity_checker(problem.fields).polyline_free(bounded)
    result = G.plan_guided_rrtstar(problem, CFG, np.random.default_rng(0))
    assert result.success and result.stats["guide_route"] == "length"
    assert path_length_m(result.path_xy) < 1.1 * 16.0
    assert validity_checker(problem.fields).polyline_free(result.path_xy)


def _small_robot_config():
    """The 0.51 x 0.43 m platform the small-map benchmarks plan for."""
    return load_config(REPO_ROOT / "results" / "planning-small-and-halls" / "small-robot.toml")


def test_the_plan_keeps_to_the_length_bound_where_the_tree_settles_on_the_detour():
    # A small map (0.05 m cells, a 0.51 x 0.43 m robot) where the length bound takes the
    # route through a passage one or two cells wide for the centre, which the tree's
    # 1.5 m steps do not thread: its search settles on the way round, 1.24x the route.
    from workbench.core.geometry import path_length_m

    small = _small_robot_config()
    start, goal = (1.0, 1.0), (6.5, 15.0)
    grid = random_density_map(0.2, seed=8320283, size_m=(7.5, 16.0), resolution_m=0.05, start_xy=start, goal_xy=goal)
    problem = PlanProblem(static_fields(grid, small), start, goal)
    result = G.plan_guided_rrtstar(problem, small, np.random.default_rng([83, 8320283, 0]))
    assert result.success and result.stats["guide_route"] == "length"
    assert result.stats["raw"] == "length-bound route"
    assert path_length_m(result.path_xy) < 1.08 * 16.6  # the route pulled taut is 16.6 m
    assert validity_checker(problem.fields).polyline_free(result.path_xy)


def test_the_plan_is_never_costlier_than_its_guides_route():
    # A small map where the tree, searching around the cost's guide, settles on paths up
    # to six times the guide's cost: the guide's route, refined, is the plan then.
    small = _small_robot_config()
    start, goal = (1.0, 1.0), (6.5, 15.0)
    grid = random_density_map(0.15, seed=7315223, size_m=(7.5, 16.0), resolution_m=0.05, start_xy=start, goal_xy=goal)
    problem = PlanProblem(static_fields(grid, small), start, goal)
    gp = small.global_planner
    density, edge_cost, _ = cost.cost_of(problem, small)
    guide, _ = guides.first_guide(problem.fields, density, start, goal, gp)
    route = guides.length_bounded_guide(problem.fields, density, start, goal, guide, edge_cost, gp, None, small).taut
    route_cost = cost.path_cost(route, edge_cost, gp.gamma)
    raws = set()
    for k in range(3):
        result = G.plan_guided_rrtstar(problem, small, np.random.default_rng([73, k]))
        assert result.success and result.stats["guide_route"] == "cost"
        assert result.stats["best_cost"] <= route_cost + 1e-9
        assert result.stats["best_cost"] == pytest.approx(cost.path_cost(result.path_xy, edge_cost, gp.gamma))
        assert validity_checker(problem.fields).polyline_free(result.path_xy)
        raws.add(result.stats.get("raw"))
    assert "guide route" in raws


def test_within_the_budget_the_cost_still_chooses_the_route():
    problem = _wall_with_gap(0.9)
    cfg = with_value(CFG, "global_planner.detour_budget", 2.0)  # the way round is 1.5x: within this budget
    density, edge_cost, guide = _first_guide(problem, cfg)
    bounded, which, _ = guides.length_bounded_guide(problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost,
                                            cfg.global_planner)
    assert which == "cost" and bounded is guide
    result = G.plan_guided_rrtstar(problem, cfg, np.random.default_rng(0))
    assert result.success and result.stats["guide_route"] == "cost"
    assert np.max(result.path_xy[:, 1]) > 16.0  # round the wall, as the cost asks


def test_a_wide_gap_is_taken_by_the_cost_itself():
    problem = _wall_with_gap(2.0)
    density, edge_cost, guide = _first_guide(problem)
    bounded, which, _ = guides.length_bounded_guide(problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost,
                                            CFG.global_planner)
    assert which == "cost" and bounded is guide


def test_a_gap_the_footprint_cannot_drive_does_not_replace_the_cheapest_route():
    problem = _wall_with_gap(0.9)
    wide_robot = with_value(CFG, "robot.width_m", 1.0)  # wider than the gap, which the inflated grid lets the centre through
    density, edge_cost, guide = _first_guide(problem, wide_robot)
    args = (problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost, wide_robot.global_planner)
    assert guides.length_bounded_guide(*args)[1] == "length"  # without the footprint: the gap
    bounded, which, _ = guides.length_bounded_guide(*args, None, wide_robot)
    assert which == guides.SHORTER_UNDRIVABLE and bounded is guide


def test_a_spot_on_every_route_is_no_reason_to_keep_the_far_longer_one(monkeypatch):
    # The start sits in a room whose one door every route leaves by. Say the shorter
    # route's curve cannot pass the door: blocking the door leaves no route at all, the
    # guide's round the wall included, so the door cannot decide between them.
    from workbench.core.geometry import path_length_m

    occ = _wall_with_gap(0.9).fields.grid.occupied.copy()
    room = np.zeros_like(occ)
    room[77:124, 0:44] = True
    room[80:121, 0:41] = False  # the room's inside, 4 x 4 m round the start
    room[94:107, 41:44] = False  # its door, 1.2 m at y = 10 on the east wall
    problem = PlanProblem(static_fields(OccupancyGrid(occ | room, 0.1), CFG), (2.0, 10.0), (18.0, 10.0))
    density, edge_cost, guide = _first_guide(problem)
    door = np.array([4.25, 10.0])
    monkeypatch.setattr(guides, "undrivable_poses", lambda path, fields, robot: door[None, :])
    monkeypatch.setattr(guides, "smoothed", lambda path, prob, cfg, clock: (None, "no curve passes the door", "none", door))
    args = (problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost, CFG.global_planner)
    assert path_length_m(guide) > 1.3 * 16.3  # the cost alone goes round the wall
    bounded, which, _ = guides.length_bounded_guide(*args, None, CFG)
    assert which == "length" and path_length_m(bounded) < 1.15 * 16.3


def test_the_length_bound_tries_as_many_routes_as_it_is_given(monkeypatch):
    # Two narrow gaps in the wall; say the footprint cannot pass the nearer one. With one
    # route allowed the length bound keeps the cost's way round the wall; with two it
    # blocks that gap and takes the other.
    from workbench.core.geometry import path_length_m

    occ = _wall_with_gap(0.9).fields.grid.occupied.copy()
    occ[56:64, 95:105] = False  # a second 0.8 m gap at y = 6
    problem = PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.0, 10.0), (18.0, 10.0))
    density, edge_cost, guide = _first_guide(problem)
    blocked_gap = np.array([10.0, 11.5])

    def fails_in_the_gap(path):
        near = np.hypot(*(densify(np.asarray(path), 0.05) - blocked_gap).T) < 0.5
        return blocked_gap[None, :] if near.any() else np.zeros((0, 2))

    monkeypatch.setattr(guides, "undrivable_poses", lambda path, fields, robot: fails_in_the_gap(path))
    monkeypatch.setattr(guides, "smoothed", lambda path, prob, cfg, clock: (
        None, "no curve passes the gap" if len(fails_in_the_gap(path)) else "", "none",
        blocked_gap if len(fails_in_the_gap(path)) else None))
    args = (problem.fields, density, problem.start_xy, problem.goal_xy, guide, edge_cost)
    one = with_value(CFG, "global_planner.length_bound_routes", 1)
    assert guides.length_bounded_guide(*args, one.global_planner, None, one)[1] == guides.SHORTER_UNDRIVABLE
    two = with_value(CFG, "global_planner.length_bound_routes", 2)
    bounded, which, _ = guides.length_bounded_guide(*args, two.global_planner, None, two)
    assert which == "length" and len(fails_in_the_gap(bounded)) == 0
    assert path_length_m(bounded) < 1.2 * 16.3


def test_a_later_route_whose_corners_cannot_be_turned_in_place_is_taken_where_its_curve_clears(monkeypatch):
    # Both gaps fail the polyline test (turning in place); the smoothing stage's curve
    # clears the farther gap only. The second route is judged by the same two tests as
    # the first, so it is taken.
    from workbench.core.geometry import path_length_m

    occ = _wall_with_gap(0.9).fields.grid.occupied.copy()
    occ[56:64, 95:105] = False  # a second 0.8 m gap at y = 6
    problem = PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.0, 10.0), (18.0, 10.0))
    density, edge_cost, guide = _first_guide(problem)
    near_gap, far_gap = np.array([10.0, 11.5]), np.array([10.0, 6.0])

    def through(path, gap):
        return bool((np.hypot(*(densify(np.asarray(path), 0.05) - gap).T) < 0.5).any())

    def polyline_fails(path, fields, robot):
        spots = [g for g in (near_gap, far_gap) if through(path, g)]
        return np.array(spots) if spots else np.zeros((0, 2))

    monkeypatch.setattr(guides, "undrivable_poses", polyline_fails)
    monkeypatch.setattr(guides, "smoothed", lambda path, prob, cfg, clock: (
        (None, "no curve passes the gap", "none", near_gap) if through(path, near_gap) else (None, "", "b-spline", None)))
    two = with_value(CFG, "global_planner.length_bound_routes", 2)
    bounded, which, _ = guides.length_bounded_guide(problem.fields, density, problem.start_xy, problem.goal_xy, guide,
                                                 edge_cost, two.global_planner, None, two)
    assert which == "length" and through(bounded, far_gap) and not through(bounded, near_gap)
    assert path_length_m(bounded) < 1.2 * 16.3
