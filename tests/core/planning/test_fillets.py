"""The smoothing stage may improve a path, never lose it: every raw path the robot can
drive (segments heading along them, corners turned in place) becomes a valid trajectory."""

import dataclasses

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from workbench.config import Config, with_value
from workbench.core.maps.fields import static_fields
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning import planners as registry
from workbench.core.planning.fillets import drivable, fillet_curve
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.smoothing import heading_curvature, trajectory_along
from workbench.core.planning.smoothing_stage import smoothed, validate
from workbench.core.planning.stages import StageClock
from workbench.core.validity import validity_checker

CFG = Config()
# Paths planned with this much inflation keep the footprint's circumradius plus the
# grid's rounding from every obstacle, so the robot can drive them and turn anywhere.
WIDE = with_value(CFG, "map.inflation_radius_m", 0.62)
START, GOAL = (1.5, 1.5), (13.5, 13.5)


def _raw_path(seed: int, density: float, planner: str, detours: int, rng_seed: int):
    grid = random_density_map(density, seed, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    wide = static_fields(grid, WIDE)
    raw = registry.get_planner(planner)(PlanProblem(wide, START, GOAL), WIDE, np.random.default_rng(rng_seed))
    assume(raw.success)
    path = np.asarray(raw.path_xy, dtype=float)
    # Detours: a free point inserted after a random vertex (U-turns and zig-zags around
    # one corner, the shapes a repair of the B-spline finds hardest).
    rng = np.random.default_rng(rng_seed)
    free = validity_checker(wide)
    for _ in range(detours):
        i = int(rng.integers(0, len(path) - 1))
        q = path[i] + rng.uniform(-2.0, 2.0, 2)
        candidate = np.insert(path, i + 1, q, axis=0)
        if free.polyline_free(candidate[i:i + 3]):
            path = candidate
    return grid, path


@given(st.integers(0, 10_000), st.sampled_from([0.1, 0.2, 0.3]), st.sampled_from(["astar", "theta-star", "rrtstar"]),
       st.integers(0, 4), st.integers(0, 1000))
@settings(max_examples=25, deadline=None)
# an arc whose footprint touches a cell corner between two of its densely checked poses
@example(seed=437, density=0.2, planner="rrtstar", detours=0, rng_seed=903)
def test_every_drivable_raw_path_becomes_a_valid_trajectory(seed, density, planner, detours, rng_seed):
    grid, path = _raw_path(seed, density, planner, detours, rng_seed)
    fields = static_fields(grid, CFG)
    assume(drivable(path, fields, CFG.robot) == "")
    problem = PlanProblem(fields, START, GOAL)
    _, reason, curve, _ = smoothed(path, problem, CFG, StageClock())
    assert reason == "", (curve, reason)
    # The fallback alone is valid too, whatever the B-spline did.
    arcs = fillet_curve(path, fields, CFG)
    assert arcs is not None
    traj = trajectory_along(arcs.s_m, arcs.xy, arcs.psi_rad, heading_curvature(arcs.s_m, arcs.psi_rad), CFG)
    assert validate(traj, problem, CFG) == ""


def test_the_fallback_is_used_and_reported_when_the_b_spline_cannot_be_repaired(monkeypatch):
    import workbench.core.planning.smoothing_stage as smoothing_stage
    from workbench.core.planning.smoothing import smooth_path

    grid = random_density_map(0.2, 7, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    wide = static_fields(grid, WIDE)
    path = registry.get_planner("astar")(PlanProblem(wide, START, GOAL), WIDE, np.random.default_rng(0)).path_xy
    fields = static_fields(grid, CFG)
    problem = PlanProblem(fields, START, GOAL)
    assert drivable(path, fields, CFG.robot) == "" and len(path) > 3
    # A B-spline that cuts every corner (no repairs, the start joined to the goal).
    monkeypatch.setattr(smoothing_stage, "smooth_path", lambda p, *a, **k: smooth_path(np.array([p[0], p[-1]]), *a, **k))
    traj, reason, curve, _ = smoothed(path, problem, CFG, StageClock())
    assert validate(smooth_path(np.array([path[0], path[-1]]), fields, CFG), problem, CFG) != ""
    assert (reason, curve) == ("", "arc fillets")
    assert np.allclose(traj.xy[0], START) and np.allclose(traj.xy[-1], GOAL)


def test_a_corner_arc_is_tangent_and_keeps_the_corner_turn():
    grid = random_density_map(0.01, 0, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    fields = static_fields(grid, CFG)
    path = np.array([[2.0, 2.0], [10.0, 2.0], [10.0, 10.0]])
    arcs = fillet_curve(path, fields, CFG)
    assert arcs is not None and arcs.radii_m[0] > 0.5
    assert np.allclose(arcs.xy[0], path[0]) and np.allclose(arcs.xy[-1], path[-1])
    step = np.hypot(*np.diff(arcs.xy, axis=0).T)
    assert np.allclose(step, step[0], rtol=1e-3)  # uniform arc length (chords of the arc a hair shorter)
    assert np.isclose(np.unwrap(arcs.psi_rad)[-1] - arcs.psi_rad[0], np.pi / 2)


def test_a_spot_no_curve_can_pass_is_planned_around_and_reported(monkeypatch):
    import workbench.core.planning.pipeline as pipeline

    grid = random_density_map(0.15, 4, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    problem = PlanProblem(static_fields(grid, CFG), START, GOAL)
    first = pipeline.solve(problem, "astar", CFG, np.random.default_rng(0))
    assert first.success and first.stats["reroutes"] == 0
    spot = first.path_xy[len(first.path_xy) // 2]
    real = pipeline.smoothed

    def fails_near_spot(path_xy, attempt, config, clock):
        # As if no curve could pass the middle of the first path.
        traj, reason, curve, where = real(path_xy, attempt, config, clock)
        near = np.hypot(*(traj.xy - spot).T).min() < 0.3
        return (traj, "no curve passes here", "none", spot) if near else (traj, reason, curve, where)

    monkeypatch.setattr(pipeline, "smoothed", fails_near_spot)
    result = pipeline.solve(problem, "astar", CFG, np.random.default_rng(0))
    assert result.success, result.reason
    assert result.stats["reroutes"] >= 1 and result.stats["stage_times_s"]["reroute"] >= 0
    assert np.hypot(*(result.trajectory.xy - spot).T).min() >= 0.3
    assert validate(result.trajectory, problem, CFG) == ""  # valid on the original map


@pytest.mark.parametrize("planner", ["ipc", "astar"])
def test_a_spot_at_the_start_is_not_blocked_and_the_same_map_is_searched_again_by_a_randomized_planner(
        monkeypatch, planner):
    import workbench.core.planning.pipeline as pipeline

    grid = random_density_map(0.15, 4, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    problem = PlanProblem(static_fields(grid, CFG), START, GOAL)
    real = pipeline.smoothed
    seen = []

    def stuck(path_xy, attempt, config, clock):
        seen.append(attempt)
        return real(path_xy, attempt, config, clock)[0], "stuck at the start", "none", np.array(START)

    monkeypatch.setattr(pipeline, "smoothed", stuck)
    # the searches only: the footprint lattice after them has tests of its own (test_lattice.py)
    monkeypatch.setitem(registry.PLANNERS, planner, dataclasses.replace(registry.PLANNERS[planner], footprint_lattice=False))
    result = pipeline.solve(problem, planner, CFG, np.random.default_rng(0))
    assert not result.success and result.reason == "stuck at the start"
    assert all(attempt is problem for attempt in seen)  # the start stays free
    # A* would give the same path, and the same failure, again: it is not asked twice. ipc
    # is, once more than it has reroute attempts (the first failure's own search again).
    searches = 2 + CFG.global_planner.reroute_attempts if registry.planner_entry(planner).randomized else 1
    assert len(seen) == searches and result.stats["reroutes"] == searches - 1


def test_a_spot_in_the_only_passage_is_searched_through_again_not_blocked(monkeypatch):
    import workbench.core.planning.pipeline as pipeline
    from workbench.core.maps.grid import OccupancyGrid

    occupied = np.zeros((150, 150), dtype=bool)
    occupied[:, 70:80] = True
    occupied[60:76, 70:80] = False  # the one gap, 1.6 m wide
    problem = PlanProblem(static_fields(OccupancyGrid(occupied, 0.1), CFG), START, GOAL)
    real = pipeline.smoothed
    calls = []

    def fails_once_in_the_gap(path_xy, attempt, config, clock):
        calls.append(attempt)
        traj, reason, curve, where = real(path_xy, attempt, config, clock)
        return (traj, "no curve passes here", "none", np.array([7.5, 6.8])) if len(calls) == 1 else (traj, reason, curve, where)

    monkeypatch.setattr(pipeline, "smoothed", fails_once_in_the_gap)
    result = pipeline.solve(problem, "ipc", CFG, np.random.default_rng(0))
    assert result.success, result.reason
    assert result.stats["reroutes"] == 1 and calls[1] is problem  # blocking the gap would cut the goal off
    assert validate(result.trajectory, problem, CFG) == ""


def test_a_randomized_planner_searches_the_same_map_again_before_it_blocks_the_first_spot(monkeypatch):
    import workbench.core.planning.pipeline as pipeline

    grid = random_density_map(0.15, 4, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    problem = PlanProblem(static_fields(grid, CFG), START, GOAL)
    real = pipeline.smoothed
    spots = [np.array([6.0, 7.0]), np.array([9.0, 5.0])]
    for failures in (1, 2):
        calls = []

        def fails_first(path_xy, attempt, config, clock, failures=failures, calls=calls):
            calls.append(attempt)
            traj, reason, curve, where = real(path_xy, attempt, config, clock)
            k = len(calls) - 1
            return (traj, "no curve passes here", "none", spots[k]) if k < failures else (traj, reason, curve, where)

        monkeypatch.setattr(pipeline, "smoothed", fails_first)
        result = pipeline.solve(problem, "ipc", CFG, np.random.default_rng(0))
        assert result.success, result.reason
        assert result.stats["reroutes"] == failures
        assert calls[1] is problem  # the first failure costs a second search of the same map, no block
        if failures == 2:
            # that one failed too: the FIRST failure's spot is blocked, as without the second search
            (c, r), = calls[2].fields.grid.world_to_cell(spots[0][None])
            (c2, r2), = calls[2].fields.grid.world_to_cell(spots[1][None])
            assert calls[2].fields.grid.occupied[r, c] and not calls[2].fields.grid.occupied[r2, c2]
            assert not problem.fields.grid.occupied[r, c]
        assert validate(result.trajectory, problem, CFG) == ""
