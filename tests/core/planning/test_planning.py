"""The shared pipeline: plan -> smooth -> validate -> measure, and the planner registry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config, with_value
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning import planners as registry
from workbench.core.planning.pipeline import solve
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.reachability import reachable
from workbench.core.planning.smoothing import smooth_path
from workbench.core.planning.smoothing_stage import validate
from workbench.core.safety import reference_checker
from workbench.core.trajectory import Trajectory
from workbench.core.validity import validity_checker
from workbench.errors import InputError

CFG = Config()
START, GOAL = (1.5, 1.5), (13.5, 13.5)


def _problem(seed: int, density: float = 0.2) -> PlanProblem:
    grid = random_density_map(density, seed, size_m=(15.0, 15.0), start_xy=START, goal_xy=GOAL)
    return PlanProblem(static_fields(grid, CFG), START, GOAL)


@given(st.integers(0, 10_000), st.sampled_from([0.15, 0.25]))
@settings(max_examples=12, deadline=None)
def test_every_success_is_free_starts_at_start_and_ends_at_goal(seed, density):
    problem = _problem(seed, density)
    result = solve(problem, "ipc", CFG, np.random.default_rng(seed))
    if not reachable(problem.fields, START, GOAL):
        assert not result.success
        return
    if result.success:
        traj = result.trajectory
        assert validity_checker(problem.fields).points_free(traj.xy).all()
        assert np.allclose(traj.xy[0], START, atol=1e-9) and np.allclose(traj.xy[-1], GOAL, atol=1e-9)
        assert validate(traj, problem, CFG) == ""
        for key in ("path_length_m", "min_clearance_m", "curvature_change_rate"):
            assert np.isfinite(result.stats[key])
        assert result.stats["min_clearance_m"] > CFG.map.inflation_radius_m
        assert result.planning_time_s >= result.stats["planner_time_s"]
    else:
        assert result.reason


def test_same_seed_same_trajectory():
    problem = _problem(1)
    a = solve(problem, "ipc", CFG, np.random.default_rng(3))
    b = solve(problem, "ipc", CFG, np.random.default_rng(3))
    assert a.success and np.array_equal(a.trajectory.as_array()[:, 1:], b.trajectory.as_array()[:, 1:])


def _wall_problem():
    occ = np.zeros((60, 60), dtype=bool)
    occ[:, 30:] = True
    return PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.6, 1.0), (2.6, 5.0))


def _line(x, y0, y1, psi):
    y = np.linspace(y0, y1, 81)
    n = len(y)
    return Trajectory(np.arange(n) * 0.05, np.full(n, x), y, np.full(n, psi), np.full(n, 0.5), np.zeros(n))


def test_validation_fails_a_footprint_that_touches_a_real_obstacle():
    problem = _wall_problem()
    # 0.4 m from the wall: outside the 0.35 m inflation, so the grid check passes...
    along = _line(2.6, 1.0, 5.0, np.pi / 2)
    assert validate(along, problem, CFG) == ""
    # ...but facing the wall the 0.41 m half-length reaches it.
    facing = _line(2.6, 1.0, 5.0, 0.0)
    assert "footprint" in validate(facing, problem, CFG)


def test_validation_names_inflated_crossings_and_wrong_ends():
    problem = _wall_problem()
    bulge = _line(2.6, 1.0, 5.0, np.pi / 2)
    x = bulge.x_m.copy()
    x[30:50] = 2.8  # 0.2 m from the wall, inside the inflation
    bulge = Trajectory(bulge.t_s, x, bulge.y_m, bulge.psi_rad, bulge.v_mps, bulge.kappa_1pm)
    assert "inflated" in validate(bulge, problem, CFG)
    assert "start" in validate(_line(2.5, 1.0, 5.0, np.pi / 2), problem, CFG)


def test_unreachable_goal_fails_with_a_reason():
    occ = np.zeros((100, 100), dtype=bool)
    occ[:, 50:53] = True
    problem = PlanProblem(static_fields(OccupancyGrid(occ, 0.1), CFG), (2.0, 5.0), (8.0, 5.0))
    result = solve(problem, "ipc", CFG, np.random.default_rng(0))
    assert not result.success and "not reachable" in result.reason


def test_registry_names_and_errors():
    names = registry.planner_names()
    for name in ("ipc", "rrtstar", "hybrid-astar", "dwa", "astar", "theta-star"):
        assert name in names and name in registry.PLANNERS
    for name, entry in registry.PLANNERS.items():
        assert entry.name == name and callable(entry.plan)
        assert entry.plan.__name__.startswith("plan_")  # one entry-point name per planner module
        assert all(hasattr(CFG, section) for section in entry.sections)
    assert registry.get_planner("ipc") is registry.PLANNERS["ipc"].plan
    with pytest.raises(InputError, match="unknown planner 'nope'.*ipc"):
        registry.get_planner("nope")


def test_a_turn_the_grown_footprint_cannot_repair_is_repaired_against_the_exact_one():
    # 25% map 57: a 0.7 m passage right after the start, and a turn just past its exit
    # where only the robot's own rectangle (not the one grown by the monitor's margin)
    # can be fitted.
    cfg = CFG
    fields = static_fields(random_density_map(0.25, seed=57), cfg)
    problem = PlanProblem(fields=fields, start_xy=(2.0, 2.0), goal_xy=(55.0, 54.0), start_heading_rad=0.785)
    result = solve(problem, "ipc", cfg, np.random.default_rng(57))
    assert result.success, result.reason
    grown = smooth_path(result.path_xy, fields, cfg, footprint=reference_checker(fields, cfg))
    assert "footprint touches" in validate(grown, problem, cfg)


class _SlowClock:
    """time.perf_counter of a machine ``factor`` times slower: every read lies further ahead."""

    def __init__(self, step_s: float):
        import time

        self.real, self.step_s, self.reads = time.perf_counter, step_s, 0

    def __call__(self) -> float:
        self.reads += 1
        return self.real() + self.reads * self.step_s


@pytest.mark.parametrize("planner", ["ipc", "rrtstar", "hybrid-astar"])
def test_a_plan_does_not_depend_on_how_busy_the_machine_is(planner, monkeypatch):
    # Counts bound the work; a clock that runs 20 ms ahead at every read (a plan that
    # took seconds on a starved machine) must not change the plan.
    problem = _problem(11, 0.25)
    calm = solve(problem, planner, CFG, np.random.default_rng(4))
    monkeypatch.setattr("time.perf_counter", _SlowClock(0.02))
    busy = solve(problem, planner, CFG, np.random.default_rng(4))
    assert calm.success and busy.success, (calm.reason, busy.reason)
    assert busy.planning_time_s > calm.planning_time_s
    np.testing.assert_array_equal(busy.path_xy, calm.path_xy)
    np.testing.assert_array_equal(busy.trajectory.xy, calm.trajectory.xy)


def test_the_wall_clock_safety_net_fails_a_plan_that_outruns_it_and_says_so(monkeypatch):
    monkeypatch.setattr("time.perf_counter", _SlowClock(1.0))
    cfg = with_value(CFG, "global_planner.safety_time_limit_s", 5.0)
    result = solve(_problem(11, 0.25), "ipc", cfg, np.random.default_rng(4))
    assert not result.success
    assert "safety time limit of 5 s" in result.reason
