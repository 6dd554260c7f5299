"""Global planners by name, each behind one protocol: ``plan_<name>(problem, config, rng) -> PlanResult``.

    from workbench.core.planning.planners import PLANNERS, get_planner
    result = get_planner("ipc")(problem, config, rng)
    PLANNERS["rrtstar"].sections        # ("global_planner", "rrtstar"): the config it reads

The one list the CLI's ``plan --planner``, ``bench planning`` and the navigators read.
Adding a planner is its module plus one registration below (and its config section in
``workbench/config.py`` if it has parameters). OMPL's planners need the optional
bindings only when they run (``ompl_peers`` imports them on first use).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from workbench.core.planning.planners import ompl_peers
from workbench.core.planning.planners.astar import plan_astar, plan_theta_star
from workbench.core.planning.planners.base import PlanProblem, PlanResult
from workbench.core.planning.planners.dwa import plan_dwa
from workbench.core.planning.planners.guided_rrtstar import plan_guided_rrtstar
from workbench.core.planning.planners.hybrid_astar import plan_hybrid_astar
from workbench.core.planning.planners.rrtstar import plan_rrtstar
from workbench.errors import InputError

PlannerFn = Callable[[PlanProblem, object, object], PlanResult]


@dataclass(frozen=True)
class PlannerEntry:
    name: str
    plan: PlannerFn
    sections: tuple[str, ...]  # config sections it reads (besides map and robot): a change there replans
    description: str = ""
    # Draws from the rng: a search of the same problem again may give another path (the
    # others give the same path, and the same failure, every time).
    randomized: bool = True
    # Where no curve of any route it found passes, the pipeline searches the robot's own
    # pose lattice (workbench.core.planning.lattice) before it gives up.
    footprint_lattice: bool = False


_ENTRIES = (
    PlannerEntry("ipc", plan_guided_rrtstar, ("global_planner", "risk"),
                 "RRT* with guided sampling on the risk field (eq. 8-10)", footprint_lattice=True),
    PlannerEntry("rrtstar", plan_rrtstar, ("global_planner", "rrtstar"), "RRT*, uniform sampling, length cost"),
    PlannerEntry("hybrid-astar", plan_hybrid_astar, ("global_planner", "hybrid_astar"),
                 "Hybrid A* with Dubins expansion", randomized=False),
    PlannerEntry("dwa", plan_dwa, ("global_planner", "dwa", "local_planner"),
                 "the eq. 11 local planner driven to the goal", randomized=False),
    PlannerEntry("astar", plan_astar, (), "8-connected grid A* on the inflated grid", randomized=False),
    PlannerEntry("theta-star", plan_theta_star, (), "grid A* pulled taut by line of sight", randomized=False),
    PlannerEntry("ompl-rrtstar", ompl_peers.plan_rrtstar, ("global_planner",), "OMPL's RRT* (optional bindings)"),
    PlannerEntry("ompl-bitstar", ompl_peers.plan_bitstar, ("global_planner",), "OMPL's BIT* (optional bindings)"),
)

PLANNERS: dict[str, PlannerEntry] = {e.name: e for e in _ENTRIES}


def planner_names() -> tuple[str, ...]:
    return tuple(PLANNERS)


def planner_entry(name: str) -> PlannerEntry:
    """The registration of ``name``; InputError listing the known ones if there is none."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise InputError(f"unknown planner '{name}' (known: {', '.join(PLANNERS)})") from None


def get_planner(name: str) -> PlannerFn:
    """The planner function for ``name``; InputError naming the known ones if unknown."""
    return planner_entry(name).plan
