"""Controllers by name, for the CLI, the sim and the benchmarks.

    ctrl = make_controller("adaptive", Config())
"""

from __future__ import annotations

from workbench.core.control.base import Controller
from workbench.core.control.baselines import MpcController, PidController
from workbench.core.control.tracker import AdaptiveTracker
from workbench.errors import InputError

CONTROLLER_NAMES = ("adaptive", "fixed", "pid", "mpc")


def make_controller(name: str, config) -> Controller:
    """A controller by name: "adaptive", "fixed" (the same law, scheduler and observer off), "pid" or "mpc"."""
    if name == "adaptive":
        return AdaptiveTracker(config, adaptive=True)
    if name == "fixed":
        return AdaptiveTracker(config, adaptive=False)
    if name == "pid":
        return PidController(config)
    if name == "mpc":
        return MpcController(config)
    raise InputError(f"unknown controller '{name}' (choose from {', '.join(CONTROLLER_NAMES)})")
