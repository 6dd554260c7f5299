"""`workbench plan`: one planning query on a map file, through the shared pipeline.

    workbench plan --map maps/random-25.yaml --start 2 2 --goal 55 54 --planner ipc --json

Prints a JSON object (success, planning_time_s, path_length_m, min_clearance_m,
curvature_change_rate, waypoints, reason, ...). Exit code 0 on success, 1 when planning
fails (unreachable goal, no path, invalid trajectory), 2 for bad input.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from workbench.cli.common import add_config_arg, add_seed_arg, print_json
from workbench.errors import InputError, PlanningError

WAYPOINT_SPACING_M = 0.25


def register(sub, help_text: str) -> None:
    from workbench.core.planning.planners import planner_names

    p = sub.add_parser("plan", help=help_text)
    p.add_argument("--map", required=True, metavar="M.yaml", help="ROS map_server YAML (+PGM/PNG) or MovingAI .map")
    p.add_argument("--start", type=float, nargs=2, required=True, metavar=("X", "Y"), help="start in metres")
    p.add_argument("--goal", type=float, nargs=2, required=True, metavar=("X", "Y"), help="goal in metres")
    p.add_argument("--planner", default="ipc", choices=planner_names(), help="planner (default ipc)")
    add_seed_arg(p)
    add_config_arg(p)
    p.add_argument("--json", action="store_true", help="print only the JSON object on stdout")
    p.set_defaults(func=main)


def subsample_waypoints(xy: np.ndarray, spacing_m: float = WAYPOINT_SPACING_M) -> np.ndarray:
    """Points of a dense curve about ``spacing_m`` apart in arc length, first and last kept exactly."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) <= 2:
        return xy.copy()
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    marks = np.arange(0.0, s[-1], spacing_m)
    idx = np.unique(np.append(np.searchsorted(s, marks), len(xy) - 1))
    return xy[idx]


def _check_point(name: str, xy) -> tuple[float, float]:
    if not all(math.isfinite(v) for v in xy):
        raise InputError(f"{name} must be finite numbers, got {list(xy)}")
    return float(xy[0]), float(xy[1])


def main(args) -> int:
    from workbench.config import load_config
    from workbench.core.maps.fields import static_fields
    from workbench.core.maps.mapio import load_map
    from workbench.core.planning.pipeline import solve
    from workbench.core.planning.planners.base import PlanProblem
    from workbench.core.planning.reachability import check_endpoints, reachable

    config = load_config(args.config)
    start = _check_point("start", args.start)
    goal = _check_point("goal", args.goal)
    grid = load_map(args.map)
    fields = static_fields(grid, config)
    check_endpoints(fields, start, goal)  # InputError (exit 2) naming start or goal
    out = {"planner": args.planner, "map": str(args.map), "start": list(start), "goal": list(goal), "seed": args.seed}
    if not reachable(fields, start, goal):
        reason = (f"goal ({goal[0]:g}, {goal[1]:g}) is not reachable from start ({start[0]:g}, {start[1]:g}) "
                  f"in the inflated free space")
        if not args.json:
            raise PlanningError(reason)
        print_json(dict(out, success=False, planning_time_s=0.0, path_length_m=None, min_clearance_m=None,
                        curvature_change_rate=None, waypoints=[], reason=reason))
        print(f"error: {reason}", file=sys.stderr)
        return PlanningError.exit_code
    problem = PlanProblem(fields=fields, start_xy=start, goal_xy=goal)
    result = solve(problem, args.planner, config, np.random.default_rng(args.seed))
    stats = result.stats
    traj = result.trajectory
    waypoints = subsample_waypoints(traj.xy) if traj is not None and result.success else np.zeros((0, 2))
    out.update(
        success=bool(result.success),
        planning_time_s=result.planning_time_s,
        path_length_m=stats.get("path_length_m"),
        min_clearance_m=stats.get("min_clearance_m"),
        curvature_change_rate=stats.get("curvature_change_rate"),
        waypoints=waypoints,
        reason=result.reason,
        raw_waypoints=np.asarray(result.path_xy),
        stats={k: v for k, v in stats.items() if k not in ("path_length_m", "min_clearance_m", "curvature_change_rate")},
    )
    _emit(args, out)
    if not result.success:
        print(f"error: planning failed: {result.reason}", file=sys.stderr)
        return PlanningError.exit_code
    return 0


def _emit(args, out: dict) -> None:
    if args.json:
        print_json(out)
        return
    if out["success"]:
        print(f"{out['planner']}: success in {out['planning_time_s']:.3f} s, length {out['path_length_m']:.2f} m, "
              f"min clearance {out['min_clearance_m']:.2f} m, curvature change rate {out['curvature_change_rate']:.3f}, "
              f"{len(out['waypoints'])} waypoints")
    else:
        print(f"{out['planner']}: failed: {out['reason']}")
