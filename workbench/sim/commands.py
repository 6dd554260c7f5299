"""Edits sent to the episode thread, and the snapshot it publishes back.

The browser never touches episode state: callbacks put a command on the episode's
queue; the episode applies queued commands between ticks and publishes an immutable
:class:`Frame`. Two tabs editing at once therefore see one consistent order of edits,
and every edit is testable without a browser:

    episode.submit(PaintCells(rows, cols, occupied=True))
    episode.tick()
    frame = episode.frame()
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PaintCells:
    """Set grid cells (row = iy, col = ix) occupied or free."""

    rows: tuple[int, ...]
    cols: tuple[int, ...]
    occupied: bool = True


@dataclass(frozen=True)
class SetParam:
    """Change one config leaf, e.g. SetParam("risk.lambda1", 2.0); planning params replan."""

    path: str
    value: object


@dataclass(frozen=True)
class SetConfig:
    """Replace the whole config (an uploaded or PSO-tuned file)."""

    config: object


@dataclass(frozen=True)
class AddMover:
    position_xy: tuple[float, float]
    velocity_xy: tuple[float, float]
    radius_m: float = 0.3


@dataclass(frozen=True)
class SetStart:
    xy: tuple[float, float]


@dataclass(frozen=True)
class SetGoal:
    xy: tuple[float, float]


@dataclass(frozen=True)
class SetMethod:
    name: str


@dataclass(frozen=True)
class LoadScenario:
    """A scenario by built-in name or file path (or a plain map file)."""

    source: str


@dataclass(frozen=True)
class Reset:
    pass


@dataclass(frozen=True)
class Replan:
    pass


@dataclass(frozen=True)
class Undo:
    """Revert the last edit (paint, mover, start/goal)."""


@dataclass(frozen=True, eq=False)
class Frame:
    """An immutable snapshot of the episode for display. Arrays are never mutated later.

    ``grid_version`` / ``field_version`` change only when the grid or the static
    fields change, so the UI re-sends large images only then.
    """

    t_s: float
    status: str  # "running", "goal", "collided", "timeout", "failed", "idle"
    pose_xyp: tuple[float, float, float]
    footprint_xy: np.ndarray  # (4, 2) corners
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    grid_version: int
    field_version: int
    raw_path_xy: np.ndarray  # (N, 2)
    reference: np.ndarray  # (M, 6) t, x, y, psi, v, kappa of the trajectory being tracked
    tree_edges: np.ndarray  # (E, 2, 2)
    rollouts_xy: np.ndarray  # (63, S, 2)
    rollout_scores: np.ndarray  # (63,) NaN where rejected
    chosen_rollout: int  # -1 if none
    movers_xy: np.ndarray  # (K, 2)
    movers_radius_m: np.ndarray  # (K,)
    mover_predictions_xy: np.ndarray  # (K, P, 2)
    telemetry: dict = field(default_factory=dict)  # e_y, e_psi, e_v, k_y, k_psi, k_v, V, ...
    metrics: dict = field(default_factory=dict)  # running metrics of the current run
    events: tuple = ()  # (t_s, kind, detail) tuples
    planning_time_s: float = float("nan")
    plan_count: int = 0
