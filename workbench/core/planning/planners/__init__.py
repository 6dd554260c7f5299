"""Global planners behind one protocol: plan(problem, config, rng) -> PlanResult.

    from workbench.core.planning.planners import PLANNERS, planner_names
    result = PLANNERS["ipc"](problem, config, rng)

Modules are imported on first use, so a missing or broken planner module only fails
when that planner is asked for, with a message naming it.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping

from workbench.errors import InputError

# name -> (module under workbench.core.planning.planners, function names tried in order)
_SOURCES: dict[str, tuple[str, tuple[str, ...]]] = {
    "ipc": ("guided_rrtstar", ("plan",)),
    "rrtstar": ("rrtstar", ("plan", "plan_rrtstar")),
    "hybrid-astar": ("hybrid_astar", ("plan", "plan_hybrid_astar")),
    "dwa": ("dwa", ("plan", "plan_dwa")),
    "astar": ("astar", ("plan_astar",)),
    "theta-star": ("astar", ("plan_theta_star",)),
    "ompl-rrtstar": ("ompl_peers", ("plan_rrtstar",)),
    "ompl-bitstar": ("ompl_peers", ("plan_bitstar",)),
}


def _load(name: str) -> Callable:
    if name not in _SOURCES:
        raise InputError(f"unknown planner '{name}' (known: {', '.join(_SOURCES)})")
    module_name, attrs = _SOURCES[name]
    try:
        module = importlib.import_module(f"workbench.core.planning.planners.{module_name}")
    except ImportError as exc:
        raise InputError(f"planner '{name}' is not available: {exc}") from None
    for attr in attrs:
        fn = getattr(module, attr, None)
        if callable(fn):
            return fn
    raise InputError(f"planner '{name}': module {module_name} has no function {' or '.join(attrs)}")


class _LazyRegistry(Mapping):
    """A read-only dict of planner functions that imports each module on first access."""

    def __init__(self):
        self._cache: dict[str, Callable] = {}

    def __getitem__(self, name: str) -> Callable:
        if name not in self._cache:
            self._cache[name] = _load(name)
        return self._cache[name]

    def __iter__(self) -> Iterator[str]:
        return iter(_SOURCES)

    def __len__(self) -> int:
        return len(_SOURCES)

    def __contains__(self, name) -> bool:
        return name in _SOURCES


PLANNERS: Mapping[str, Callable] = _LazyRegistry()


def planner_names() -> list[str]:
    """Every registered planner name (whether or not its module imports here)."""
    return list(_SOURCES)


def get_planner(name: str) -> Callable:
    """The planner function for ``name``; InputError naming it if unknown or unavailable."""
    return PLANNERS[name]
