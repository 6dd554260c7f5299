"""A small stand-in for workbench.sim.episode.Episode with the same surface
(submit / tick / frame, grid, fields, config), so the UI is testable on its own.

It applies the real commands of workbench.sim.commands to a real grid and real
static fields; its "plan" is a straight line with a fan of tree edges, enough for
the UI to draw and for tests to see that a replan happened. Like the real episode it
hands a ``frame_listener`` a frame at every 20 ms control step inside a 50 ms tick.
"""

from __future__ import annotations

import threading

import numpy as np

from workbench.config import Config, with_value
from workbench.core.maps.fields import Mover, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.sim import commands as C


def small_grid(width_m=8.0, height_m=6.0, res=0.1) -> OccupancyGrid:
    occ = np.zeros((int(height_m / res), int(width_m / res)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[20:40, 38:42] = True  # a wall in the middle
    return OccupancyGrid(occ, res, (0.0, 0.0))


class FakeEpisode:
    def __init__(self, source="fake", method="ipc", config=None, seed=0, grid=None):
        self.source, self.method, self.seed = source, method, seed
        self.config = config or Config()
        self._initial_grid = grid if grid is not None else small_grid()
        self._queue: list = []
        self._lock = threading.Lock()
        self.applied: list = []
        self.frame_listener = None
        self._reset()

    def _reset(self):
        self.grid = self._initial_grid
        self.fields = static_fields(self.grid, self.config)
        self.t_s = 0.0
        self.start_xy, self.goal_xy = (1.0, 1.0), (7.0, 5.0)
        self.movers: list[tuple] = []
        self.undo_stack: list = []
        self.grid_version = 0
        self.field_version = 0
        self.plan_count = 0
        self._replan()

    def submit(self, command):
        with self._lock:
            self._queue.append(command)

    def apply_commands(self):
        with self._lock:
            queue, self._queue = self._queue, []
        for cmd in queue:
            self._apply(cmd)
            self.applied.append(cmd)

    def _apply(self, cmd):
        if isinstance(cmd, C.PaintCells):
            rows, cols = np.asarray(cmd.rows), np.asarray(cmd.cols)
            self.undo_stack.append(("grid", self.grid, self.fields))
            self.grid = self.grid.with_cells(rows, cols, cmd.occupied)
            self.fields = self.fields.updated(self.grid, rows, cols, self.config)
            self.grid_version += 1
            self.field_version += 1
            self._replan()
        elif isinstance(cmd, C.SetParam):
            self.config = with_value(self.config, cmd.path, cmd.value)
            self._replan()
        elif isinstance(cmd, C.SetConfig):
            self.config = cmd.config
            self._replan()
        elif isinstance(cmd, C.AddMover):
            self.undo_stack.append(("movers", list(self.movers)))
            self.movers.append((cmd.position_xy, cmd.velocity_xy, cmd.radius_m))
        elif isinstance(cmd, C.SetStart):
            self.start_xy = cmd.xy
            self._replan()
        elif isinstance(cmd, C.SetGoal):
            self.goal_xy = cmd.xy
            self._replan()
        elif isinstance(cmd, C.Undo) and self.undo_stack:
            item = self.undo_stack.pop()
            if item[0] == "grid":
                self.grid, self.fields = item[1], item[2]
                self.grid_version += 1
                self.field_version += 1
            else:
                self.movers = item[1]
        elif isinstance(cmd, C.Reset):
            self._reset()
        elif isinstance(cmd, C.Replan):
            self._replan()
        elif isinstance(cmd, C.SetMethod):
            self.method = cmd.name
            self._replan()
        elif isinstance(cmd, C.LoadScenario):
            self.source = cmd.source
            self._reset()

    def _replan(self):
        self.plan_count += 1
        a, b = np.asarray(self.start_xy), np.asarray(self.goal_xy)
        s = np.linspace(0, 1, 20)[:, None]
        self.path = a + s * (b - a)
        fan = np.stack([np.repeat(a[None], 10, 0), a + np.random.default_rng(self.plan_count).uniform(-1, 1, (10, 2))], 1)
        self.tree = fan
        n = len(self.path)
        self.reference = np.column_stack([np.arange(n) * 0.1, self.path, np.zeros(n), np.linspace(0.2, 1.2, n), np.zeros(n)])

    def tick(self):
        self.apply_commands()
        if self.method == "explode":
            raise RuntimeError("boom in tick")
        t0 = self.t_s
        for k in range(1, 3):  # control steps at +20 and +40 ms
            self.t_s = round(t0 + 0.02 * k, 10)
            if self.frame_listener is not None:
                self.frame_listener(self.frame())
        self.t_s = round(t0 + 0.05, 10)

    def frame(self) -> C.Frame:
        x, y = self.start_xy
        ang = np.linspace(-0.6, 0.6, 63)
        steps = np.linspace(0, 1.5, 20)
        roll = np.stack([x + steps[None] * np.cos(ang[:, None]), y + steps[None] * np.sin(ang[:, None])], -1)
        scores = np.linspace(0, 1, 63)
        scores[:5] = np.nan
        return C.make_frame(
            t_s=self.t_s, status="running", pose_xyp=(x, y, 0.0), robot=self.config.robot,
            start_xy=self.start_xy, goal_xy=self.goal_xy,
            grid_version=self.grid_version, field_version=self.field_version,
            raw_path_xy=self.path, reference=self.reference, tree_edges=self.tree,
            rollouts_xy=roll, rollout_scores=scores, chosen_rollout=40,
            movers=[Mover(*m) for m in self.movers], risk=self.config.risk,
            telemetry={"e_y": np.sin(self.t_s), "e_psi": 0.1, "e_v": 0.0, "k_y": 1.2, "k_psi": 2.0, "k_v": 1.0, "V": 0.5},
            metrics={"mean_tracking_error_m": 0.05, "max_lateral_error_m": 0.1, "min_clearance_m": 0.4},
            planning_time_s=0.01, plan_count=self.plan_count,
        )
