"""OMPL's RRT* and BIT* as peers in the planning benchmark (optional: ``pip install -e ".[peers]"``).

They run through OMPL's Python bindings on the same problem as every other planner:
the same map, the same validity checker (:mod:`workbench.core.validity`: a state is
valid on the map off the inflated cells; motions checked at half a cell), the same
wall-clock limit (``safety_time_limit_s``: OMPL's planners are bounded by time), and
their waypoints go through the same smoothing and validation pipeline. Both stop at
their first solution (cost threshold infinite), which is how OMPL's planners are
usually timed.
"""

from __future__ import annotations

import time

import numpy as np

from workbench.core.planning.planners.base import PlanProblem, PlanResult
from workbench.core.validity import validity_checker
from workbench.errors import InputError


def ompl_modules():
    """OMPL's (base, geometric, util) modules; InputError naming the install command where they are missing."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        raise InputError("OMPL is not installed: pip install -e '.[peers]'") from None
    ou.setLogLevel(ou.LOG_WARN)
    return ob, og, ou


_seeded = False


def _seed_once(ou, rng: np.random.Generator) -> None:
    """Seed OMPL's process-wide generator from ours, once: OMPL accepts a seed only before
    its first random number, so the first plan of a process is repeatable and later ones
    follow from it (a benchmark worker's sequence of plans is then repeatable as a whole)."""
    global _seeded
    if not _seeded:
        ou.RNG.setSeed(int(rng.integers(1, 2**31 - 1)))
        _seeded = True


def available() -> bool:
    try:
        ompl_modules()
    except InputError:
        return False
    return True


def _plan(problem: PlanProblem, config, rng: np.random.Generator, planner_name: str) -> PlanResult:
    ob, og, ou = ompl_modules()
    t0 = time.perf_counter()
    _seed_once(ou, rng)
    grid = problem.fields.grid
    free = validity_checker(problem.fields)
    xmin, ymin, xmax, ymax = grid.bounds_m
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin)
    bounds.setLow(1, ymin)
    bounds.setHigh(0, xmax - 1e-6)
    bounds.setHigh(1, ymax - 1e-6)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: free.state_free(state[0], state[1]))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(free.spacing_m / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = problem.start_xy
    goal[0], goal[1] = problem.goal_xy
    setup.setStartAndGoalStates(start, goal, config.global_planner.goal_tolerance_m)
    objective = ob.PathLengthOptimizationObjective(info)
    objective.setCostThreshold(ob.Cost(float("inf")))  # stop at the first solution
    setup.setOptimizationObjective(objective)
    planner = og.RRTstar(info) if planner_name == "rrtstar" else og.BITstar(info)
    if planner_name == "rrtstar":
        planner.setRange(config.global_planner.step_m)
        planner.setGoalBias(config.global_planner.goal_bias)
    setup.setPlanner(planner)
    status = setup.solve(config.global_planner.safety_time_limit_s)
    elapsed = time.perf_counter() - t0
    if not setup.haveExactSolutionPath():
        return PlanResult(False, np.zeros((0, 2)), elapsed, reason=f"OMPL {planner_name}: {status}")
    path = setup.getSolutionPath()
    xy = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
    if np.hypot(*(xy[-1] - problem.goal_xy)) > 1e-9:
        xy = np.vstack([xy, problem.goal_xy])
    return PlanResult(True, xy, elapsed, stats={"states": len(xy)})


def plan_rrtstar(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """OMPL RRT* to its first solution."""
    return _plan(problem, config, rng, "rrtstar")


def plan_bitstar(problem: PlanProblem, config, rng: np.random.Generator) -> PlanResult:
    """OMPL BIT* to its first solution."""
    return _plan(problem, config, rng, "bitstar")
