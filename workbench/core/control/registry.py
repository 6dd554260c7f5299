"""Controllers by name: the one list the CLI, the navigators, ``bench`` and ``tune`` read.

    ctrl = make_controller("adaptive", Config())
    entry = CONTROLLERS["pid"]
    entry.sections          # ("pid",): the config it reads; a change there rebuilds it
    entry.space_for(config) # (("pid.kp_y", "pid.kp_y_range"), ...): what the PSO tunes on config
    entry.tuned_file        # "pid.toml" under tuned/

Adding a controller is its module plus one registration below (and its config section
in ``workbench/config.py`` if it has parameters).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from workbench.config import get_value
from workbench.core.control.base import Controller
from workbench.core.control.baselines import MpcController, PidController
from workbench.core.control.tracker import AdaptiveTracker
from workbench.errors import InputError


@dataclass(frozen=True)
class ControllerEntry:
    name: str
    build: Callable[[object], Controller]  # config -> controller
    sections: tuple[str, ...]  # config sections it reads (besides robot and sim)
    tuned_file: str  # where `workbench tune` keeps its PSO-tuned parameters, under tuned/
    parameter_space: tuple[tuple[str, str], ...] = ()  # (parameter, its range) the PSO tunes; () untunable
    description: str = ""
    # parameters the PSO does not search but takes as the config it runs on has them, and
    # writes beside its result, so that the tuned file is whole
    held_parameters: tuple[str, ...] = ()
    # (a switch of the config, the parameters it tunes only while that switch is on): a
    # part of the law that is off has nothing to tune
    switched_space: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = ()

    def space_for(self, config) -> tuple[tuple[str, str], ...]:
        """What the PSO tunes on ``config``: ``parameter_space`` and the spaces whose switch is on."""
        return self.parameter_space + tuple(
            pair for switch, space in self.switched_space if get_value(config, switch) for pair in space)


def _ranged(section: str, *keys: str) -> tuple[tuple[str, str], ...]:
    """(parameter, its range) pairs of ``section``: k -> (section.k, section.k_range)."""
    return tuple((f"{section}.{k}", f"{section}.{k}_range") for k in keys)


# The four gains of the paper's law (eq. 3 and its control-effort weight). The fixed
# law tunes them. The adaptive law holds them as the config gives them, its K_nom, and
# tunes its own parameters (the scheduler's input scales and Lambda of eq. 6, the
# observer gains, the share of the robot's limits the jump hand-over uses): its
# scheduler corrects near the offline optimum of the fixed loop (section 3.1), so it is
# tuned on a config that holds the fixed law's tuned gains. Searched together, the
# gains fitted the training references: the hand-over absorbs their jumps, and gains
# that low cost nothing there and a lot elsewhere (tuned/README.md).
_LAW_GAINS = _ranged("tracker", "k_y", "k_psi", "k_v", "du_weight")

_ENTRIES = (
    ControllerEntry(
        "adaptive", lambda config: AdaptiveTracker(config, adaptive=True), ("tracker", "fuzzy"), "adaptive.toml",
        _ranged("tracker", "jump_limit_fraction", "observer_gain", "observer_gain_y"),
        "the adaptive tracker of eq. 1-7 (jump hand-over, disturbance observer; fuzzy gain scheduling with fuzzy.scheduling)",
        held_parameters=tuple(p for p, _ in _LAW_GAINS),
        switched_space=(("fuzzy.scheduling", _ranged("fuzzy", "e_scale", "ec_scale", "lambda_y", "lambda_psi", "lambda_v")),)),
    ControllerEntry(
        "fixed", lambda config: AdaptiveTracker(config, adaptive=False), ("tracker", "fuzzy"), "fixed.toml",
        _LAW_GAINS, "the same law with the scheduler and the observer off"),
    ControllerEntry(
        "pid", PidController, ("pid",), "pid.toml",
        _ranged("pid", "kp_y", "ki_y", "kd_y", "kp_psi", "kd_psi", "kp_v", "ki_v"),
        "PID on lateral, heading and speed error"),
    ControllerEntry(
        "mpc", MpcController, ("mpc",), "mpc.toml", _ranged("mpc", "q_y", "q_psi", "q_v", "r_w", "r_v", "rd_w", "rd_v"),
        "linear MPC on the error model of eq. 2 (OSQP)"),
)

CONTROLLERS: dict[str, ControllerEntry] = {e.name: e for e in _ENTRIES}


def controller_names() -> tuple[str, ...]:
    return tuple(CONTROLLERS)


def tunable_controller_names() -> tuple[str, ...]:
    """The controllers the PSO can tune (those with a parameter space)."""
    return tuple(name for name, e in CONTROLLERS.items() if e.parameter_space)


def controller_entry(name: str) -> ControllerEntry:
    """The registration of ``name``; InputError listing the known ones if there is none."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise InputError(f"unknown controller '{name}' (choose from {', '.join(CONTROLLERS)})") from None


def make_controller(name: str, config) -> Controller:
    """A controller by name, built for ``config``."""
    return controller_entry(name).build(config)
