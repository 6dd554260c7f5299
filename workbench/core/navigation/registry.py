"""The closed-loop methods compared in section 4.2, by name: the one list the CLI, the UI, bench and tune read.

Every method runs on the same scenarios, sim, disturbances, sensing and limits; they
differ only in the stack below::

    nav = make_navigator("ipc", config, seed=[0, 1])
    spec = method_spec("rrtstar-pid"); spec.planner, spec.controller, spec.navigator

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
  fixed-gain tracker follows (workbench.core.navigation.dwa_navigator).
- ``ipc-no-adapt``: ipc with the online gain adjustment of eq. 6 off (``fuzzy.scheduling``
  false), so the tracker's gains stay at their PSO values; feedforward, disturbance
  observer and jump hand-over stay on (the paper's "without adaptation"). The scheduler
  is off by default too (it did not pay for itself), so the two differ only on a config
  that turns it on.
- ``ipc-no-risk``: ipc without the risk term: lambda2 = lambda3 = 0 and beta = 0, and its
  references are not moved away from walls (``keep_margins``: the occupancy risk acting
  on the reference).

Adding a method is one registration below; adding a kind of stack is its Navigator
class (workbench.core.navigation.navigator) plus its registrations.
"""

from __future__ import annotations

from workbench.config import Config
from workbench.core.navigation.dwa_navigator import DwaNavigator
from workbench.core.navigation.navigator import MethodSpec, Navigator
from workbench.core.navigation.tracking_navigator import TrackingNavigator
from workbench.errors import InputError

_ENTRIES = (
    MethodSpec("ipc", TrackingNavigator, "ipc", "adaptive", local_reconstruction=True, mover_block_horizon_s=1.0,
               keep_margins=True, description="guided RRT* + risk field + supervisor + adaptive tracker"),
    MethodSpec("rrtstar-pid", TrackingNavigator, "rrtstar", "pid", guide_inflation_m=0.40,
               description="RRT* + PID, replan on blockage"),
    MethodSpec("hybrid-astar-mpc", TrackingNavigator, "hybrid-astar", "mpc", guide_inflation_m=0.40,
               description="Hybrid A* + MPC, replan on blockage"),
    MethodSpec("dwa-fixed", DwaNavigator, "astar", "fixed", guide_inflation_m=0.55,
               description="A* global path + DWA local planner + fixed-gain tracking of its rollout"),
    MethodSpec("ipc-no-adapt", TrackingNavigator, "ipc", "adaptive", local_reconstruction=True,
               mover_block_horizon_s=1.0, keep_margins=True, ablation_of="ipc",
               switches=(("fuzzy.scheduling", False),),
               description="ipc with online gain adjustment off"),
    MethodSpec("ipc-no-risk", TrackingNavigator, "ipc", "adaptive", local_reconstruction=True,
               mover_block_horizon_s=1.0, ablation_of="ipc",
               switches=(("risk.lambda2", 0.0), ("risk.lambda3", 0.0), ("global_planner.beta", 0.0)),
               description="ipc without the risk cost term"),
)

METHODS: dict[str, MethodSpec] = {m.name: m for m in _ENTRIES}


def method_names() -> tuple[str, ...]:
    return tuple(METHODS)


def compared_method_names() -> tuple[str, ...]:
    """The methods compared against each other (section 4.2), without the ablations."""
    return tuple(name for name, m in METHODS.items() if m.ablation_of is None)


def ablations_of(name: str) -> tuple[str, ...]:
    """The methods registered as ablations of ``name``."""
    return tuple(m for m, spec in METHODS.items() if spec.ablation_of == name)


def method_spec(name: str) -> MethodSpec:
    """The registration of ``name``; InputError listing the valid ones if there is none."""
    try:
        return METHODS[name]
    except KeyError:
        raise InputError(f"unknown method '{name}' (valid: {', '.join(METHODS)})") from None


def make_navigator(name: str, config: Config, seed, display: bool = False) -> Navigator:
    """The stack of method ``name`` for ``config``; ``seed`` starts its planners' random
    stream (restarted by every reset); ``display`` adds display-only work (live rollouts)."""
    spec = method_spec(name)
    return spec.navigator(spec, config, seed, display=display)
