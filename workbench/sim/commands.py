"""Edits sent to the episode thread, and the snapshot it publishes back.

The browser never touches episode state: callbacks put a command on the episode's
queue; the episode applies queued commands between ticks and publishes an immutable
:class:`Frame`. Two tabs editing at once therefore see one consistent order of edits,
and every edit is testable without a browser:

    episode.submit(PaintCells(rows, cols, occupied=True))
    episode.tick()
    frame = episode.frame()

Every Frame (live, replayed, or a test's stand-in) is built by :func:`make_frame`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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
    origin: str = "set in the page"  # what the page says the start came from


@dataclass(frozen=True)
class SetGoal:
    xy: tuple[float, float]
    origin: str = "set in the page"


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
class SaveRecording:
    """Hand the run so far, as an MCAP recording (``workbench.sim.record``), to ``deliver(bytes)``.

    Made on the episode's thread between ticks, so it holds every edit in the order applied."""

    deliver: Callable[[bytes], None]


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


def make_frame(*, t_s: float, status: str, pose_xyp, robot, start_xy, goal_xy, grid_version: int = -1,
               field_version: int = -1, raw_path_xy=None, reference=None, tree_edges=None, rollouts_xy=None,
               rollout_scores=None, chosen_rollout: int = -1, movers=(), risk=None, telemetry=None, metrics=None,
               events=(), planning_time_s: float = math.nan, plan_count: int = 0) -> Frame:
    """A Frame: the footprint of ``robot`` (its ``length_m`` x ``width_m``) at ``pose_xyp``,
    each of ``movers`` (position_xy, velocity_xy, radius_m) with its constant-velocity
    prediction over ``risk``'s horizon, and every display array that is not given empty.
    The arrays are used as given (a viewer compares them by identity to skip re-sending)
    and made read-only::

        frame = make_frame(t_s=1.5, status="running", pose_xyp=(2.0, 1.0, 0.3), robot=config.robot,
                           start_xy=(1.0, 1.0), goal_xy=(7.0, 5.0), movers=world.mover_states(),
                           risk=config.risk, reference=ref_array)
    """
    x, y, psi = pose_xyp
    c, s = math.cos(psi), math.sin(psi)
    hl, hw = 0.5 * robot.length_m, 0.5 * robot.width_m
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) @ np.array([[c, s], [-s, c]]) + (x, y)
    steps = np.arange(0.0, risk.prediction_horizon_s + 1e-9, risk.prediction_step_s) if risk is not None else np.zeros(0)
    if movers:
        mxy = np.array([m.position_xy for m in movers], float)
        mvel = np.array([m.velocity_xy for m in movers], float)
        mrad = np.array([m.radius_m for m in movers], float)
        pred = mxy[:, None, :] + mvel[:, None, :] * steps[None, :, None]
    else:
        mxy, mrad, pred = np.zeros((0, 2)), np.zeros(0), np.zeros((0, len(steps), 2))
    arrays = dict(
        footprint_xy=corners, movers_xy=mxy, movers_radius_m=mrad, mover_predictions_xy=pred,
        raw_path_xy=_given(raw_path_xy, (0, 2)), reference=_given(reference, (0, 6)),
        tree_edges=_given(tree_edges, (0, 2, 2)), rollouts_xy=_given(rollouts_xy, (0, 0, 2)),
        rollout_scores=_given(rollout_scores, (0,)))
    for a in arrays.values():
        a.setflags(write=False)
    return Frame(t_s=t_s, status=status, pose_xyp=(float(x), float(y), float(psi)), start_xy=start_xy, goal_xy=goal_xy,
                 grid_version=grid_version, field_version=field_version, chosen_rollout=int(chosen_rollout),
                 telemetry=dict(telemetry or {}), metrics=dict(metrics or {}), events=tuple(events),
                 planning_time_s=planning_time_s, plan_count=plan_count, **arrays)


def _given(array, empty_shape) -> np.ndarray:
    return np.zeros(empty_shape) if array is None else np.asarray(array, float)


@dataclass(frozen=True)
class SetMethods:
    """Compare these methods side by side (one to ``workbench.sim.compare.MAX_COMPARED``), each in its
    own episode on the current scenario, all restarted at t = 0 (workbench.sim.compare)."""

    names: tuple[str, ...]
