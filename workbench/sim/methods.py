"""The closed-loop methods compared in section 4.2: planner + supervisor policy + controller.

Every method runs on the same scenarios, sim, disturbances, sensing and limits; they
differ only in the pieces below::

    m = method_spec("ipc")
    m.planner, m.controller, m.local_reconstruction

- ``ipc``: guided RRT* on the risk field (eq. 8-10), the Fig. 4 supervisor with local
  reconstruction (windowed replans, eq. 11 rollouts, slowing down for a crossing, eq. 12
  choice; movers' predictions marked for 1 s and in the risk field), references moved
  toward the free space (workbench.core.planning.margins), and the adaptive tracker (eq. 3-7).
- ``rrtstar-pid``: RRT* (uniform sampling, length cost) + PID; on a blocked path it
  replans globally from the current pose with the movers marked where they are now (a
  costmap's obstacle layer), the standard replan-on-blockage policy. Its planner sees
  obstacles inflated to 0.40 m instead of 0.35 m (the shared 0.35 m where start and goal
  are not connected with 0.40 m), as a Nav2 / move_base costmap with a soft inflation band would be
  configured: length-only planners otherwise graze corners by a centimetre or two (seen
  here: Hybrid A* replans that touch the intruding crate), which no real robot drives.
  0.45 m (Table 3's safety distance) was tried: Hybrid A*'s lattice at the minimum
  turning radius then finds no path in known-static.
- ``hybrid-astar-mpc``: Hybrid A* with Dubins expansion + linear MPC, same policy and
  the same 0.40 m planning inflation.
- ``dwa-fixed``: move_base's classic pairing: a grid A* global path (replanned on
  blockage) followed by the DWA local planner every 50 ms, whose chosen rollout the
  fixed-gain tracker follows.
- ``ipc-no-adapt``: ipc with the online gain adjustment of eq. 6 off: the adaptive
  tracker with Lambda = 0, so its gains stay at their PSO values; feedforward,
  disturbance observer and jump hand-over stay on (the paper's "without adaptation").
- ``ipc-no-risk``: ipc without the risk term: lambda2 = lambda3 = 0 and beta = 0, and its
  references are not moved away from walls (``keep_margins``: the occupancy risk acting
  on the reference).
"""

from __future__ import annotations

from dataclasses import dataclass


from workbench.config import Config, with_value
from workbench.errors import InputError


@dataclass(frozen=True)
class MethodSpec:
    name: str
    planner: str  # a name of workbench.core.planning.planners.PLANNERS (via workbench.core.planning.pipeline.solve)
    controller: str  # adaptive | fixed | pid | mpc
    local_reconstruction: bool  # Fig. 4 local replans (True) or global replan on every trigger
    mover_block_horizon_s: float  # how much of a mover's prediction replans treat as obstacle
    dwa_follow: bool = False  # track the DWA local planner's chosen rollout instead of the path
    # Plan on obstacles grown this much (None: the shared inflation). move_base's navfn runs
    # on an inflated costmap that keeps its path as far out as the local planner needs.
    guide_inflation_m: float | None = None
    # Move references toward the preferred clearance where the free space allows
    # (workbench.core.planning.margins): eq. 8's occupancy risk acting on the reference.
    keep_margins: bool = False
    description: str = ""


METHODS: dict[str, MethodSpec] = {
    "ipc": MethodSpec("ipc", "ipc", "adaptive", True, 1.0, keep_margins=True, description="guided RRT* + risk field + supervisor + adaptive tracker"),
    "rrtstar-pid": MethodSpec("rrtstar-pid", "rrtstar", "pid", False, 0.0, guide_inflation_m=0.40,
                              description="RRT* + PID, replan on blockage"),
    "hybrid-astar-mpc": MethodSpec("hybrid-astar-mpc", "hybrid-astar", "mpc", False, 0.0, guide_inflation_m=0.40,
                                   description="Hybrid A* + MPC, replan on blockage"),
    "dwa-fixed": MethodSpec("dwa-fixed", "astar", "fixed", False, 0.0, dwa_follow=True, guide_inflation_m=0.55,
                            description="A* global path + DWA local planner + fixed-gain tracking of its rollout"),
    "ipc-no-adapt": MethodSpec("ipc-no-adapt", "ipc", "adaptive", True, 1.0, keep_margins=True, description="ipc with online gain adjustment off"),
    "ipc-no-risk": MethodSpec("ipc-no-risk", "ipc", "adaptive", True, 1.0, description="ipc without the risk cost term"),
}

METHOD_NAMES = tuple(METHODS)


def method_spec(name: str) -> MethodSpec:
    try:
        return METHODS[name]
    except KeyError:
        raise InputError(f"unknown method '{name}' (valid: {', '.join(METHOD_NAMES)})") from None


def method_config(name: str, config: Config, tuned: bool = True) -> Config:
    """The config a method runs with: the shared one, its controller's PSO-tuned
    parameters (``tuned/<controller>.toml`` when the repository has it; every controller
    gets the same tuning effort, issue 3) and the ablation's switch."""
    spec = method_spec(name)
    if tuned:
        from workbench.core.control.tuned_configs import tuned_path, with_tuned

        if tuned_path(spec.controller).exists():
            config = with_tuned(config, spec.controller)
    if name == "ipc-no-adapt":
        for path in ("fuzzy.lambda_y", "fuzzy.lambda_psi", "fuzzy.lambda_v"):
            config = with_value(config, path, 0.0)
    if name == "ipc-no-risk":
        for path in ("risk.lambda2", "risk.lambda3", "global_planner.beta"):
            config = with_value(config, path, 0.0)
    return config


def make_plan_fn(spec: MethodSpec, config: Config):
    """``plan(problem, rng, config) -> PlanResult`` with a smoothed, validated trajectory."""
    from dataclasses import replace

    from workbench.core.maps.fields import static_fields
    from workbench.core.planning.pipeline import solve
    from workbench.core.maps.reachability import reachable

    def plan(problem, rng, cfg=None):
        cfg = cfg or config
        if spec.guide_inflation_m is not None:
            wide = with_value(cfg, "map.inflation_radius_m", max(spec.guide_inflation_m, cfg.map.inflation_radius_m))
            fields = static_fields(problem.fields.grid, wide)
            # A robot standing inside the wider margin (pushed there) plans on the shared one.
            # Like a costmap whose inflation beyond the robot's own radius is a soft cost:
            # the wider margin wherever the map leaves a way with it, else the shared one.
            if reachable(fields, problem.start_xy, problem.goal_xy):
                return solve(replace(problem, fields=fields), spec.planner, wide, rng)
        return solve(problem, spec.planner, cfg, rng)

    return plan


def local_plan_fn():
    """The eq. 11 velocity-space planner (workbench.core.planning.local_planner.plan_local), None if absent."""
    try:
        from workbench.core.planning.local_planner import plan_local
    except ImportError:
        return None
    return plan_local
