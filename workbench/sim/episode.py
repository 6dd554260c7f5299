"""The closed-loop episode: the world, the plant and one navigator in sim time.

One tick is one planning period (0.05 s at 20 Hz): the navigator's planning-period work
runs once, then ten 5 ms physics steps follow with its control step at 50 Hz in between
(every fourth step, counted on the global step count, so control keeps its own rate
across ticks)::

    ep = Episode(load_scenario("unknown-intrusion"), "ipc", Config(), seed=0)
    ep.submit(PaintCells((50,), (70,)))   # thread-safe; applied before the next tick
    ep.tick()
    frame = ep.frame()                    # immutable snapshot, built once per tick
    result = ep.run_to_end()              # headless: until goal, collision or time limit

The episode owns the plant, the command queue, the clock, the world's scripted events,
sensing and the frames. What the run measures (its log, the tracking error, the
clearance, the recovery timing and the metrics) is kept by an ``EpisodeRecorder``
(``workbench.sim.episode_log``) that the episode feeds once per planning and once per
control period. The stack itself is a Navigator (``workbench.core.navigation.navigator``)
built from the method name; the episode calls its public methods only and never knows
which stack it runs. The collision monitor, the
robot's safety layer shared by all methods, is part of every navigator's control step.

Sensing is the same for every method: movers within ``supervisor.sensor_range_m`` of
the robot are seen with their position and velocity; a scripted obstacle enters the
robot's map once it is within that range; the pose comes from the sensor model of
``workbench.sim.disturbances`` (noise, latency). All planning sees the sensed pose.
"""

from __future__ import annotations

import math
import queue
import time
from collections import deque
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from workbench.config import Config, with_value
from workbench.core.events import Event, event
from workbench.core.maps.fields import Mover, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.navigation.navigator import FOUNDATION_SECTIONS, NavigatorReport, Rebuilt
from workbench.core.navigation.registry import make_navigator, method_spec
from workbench.core.planning.reachability import proven_unreachable
from workbench.core.types import Command, RobotState
from workbench.errors import InputError
from workbench.sim import commands as cmd
from workbench.sim.episode_log import EpisodeRecorder
from workbench.sim.movers import MoverSpec as SimMoverSpec
from workbench.sim.plant import Plant
from workbench.sim.scenario import MoverSpec, Scenario, load_scenario, rect_cells

# The robot's map fields are computed from these: a change there recomputes them.
_FIELD_SECTIONS = ("map", "risk")
UNDO_DEPTH = 100  # edits Undo can take back
# A robot held by the collision monitor counts as stalled until it has got this far
# from where the hold began.
_STALL_PROGRESS_M = 0.3


def sim_mover(spec: MoverSpec) -> SimMoverSpec:
    """The scenario's mover as the simulation's MoverSpec (straight with bounce, or waypoint loop)."""
    return SimMoverSpec.coerce(spec)


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    scenario: str
    method: str
    seed: int
    success: bool
    collided: bool
    reason: str
    metrics: dict
    events: tuple[Event, ...]  # the run's event stream (workbench.core.events), in order
    log: dict  # column arrays per control period (t, x, y, psi, v, w, cmd_v, cmd_w, error_m, lateral_m, ...)
    references: tuple = ()  # (t_s, (M, 6) array) for every reference the tracker was given
    world: tuple = ()  # (t_s, OccupancyGrid): the map at the start and after every change
    movers: tuple = ()  # (t_s, (K, 5) x, y, vx, vy, radius) every control period once a mover exists
    plans: tuple = ()  # (t_s, (N, 2)) the global plan's waypoints whenever a new plan came
    wall_time_s: float = float("nan")

    def summary(self) -> dict:
        """The flat row the CLI prints and the benchmarks store."""
        return {"scenario": self.scenario, "method": self.method, "seed": self.seed, "success": self.success,
                "collided": self.collided, **self.metrics, "reason": self.reason,
                "events": [e.as_dict() for e in self.events], "wall_time_s": self.wall_time_s}


class Episode:
    """Owns the world, the plant and the navigator of one run."""

    def __init__(self, scenario: Scenario | str, method: str = "ipc", config: Config | None = None, seed: int = 0,
                 display: bool = True):
        self._queue: queue.Queue = queue.Queue()
        self.config = config or Config()
        self.seed = int(seed)
        self.display = display  # False (headless): skip display-only work such as live rollouts
        self.scenario = load_scenario(scenario, seed=self.seed, config=self.config) if isinstance(scenario, str) else scenario
        self.method = method_spec(method).name
        # One callable per edit, undoing it; the oldest are forgotten past UNDO_DEPTH, so
        # hours of painting do not keep every painted region's cells.
        self._undo: deque = deque(maxlen=UNDO_DEPTH)
        self._grid_version = 0
        self._field_version = 0
        # Called with a fresh frame after every control step inside a tick (50 Hz sim time),
        # so a viewer can show the motion between planning ticks; None (headless): no frames.
        self.frame_listener = None
        self._reset()

    # --- set-up --------------------------------------------------------------------------
    def _reset(self) -> None:
        sc, cfg = self.scenario, self.config
        psi0 = sc.start_heading_rad
        if psi0 is None:
            psi0 = math.atan2(sc.goal_xy[1] - sc.start_xy[1], sc.goal_xy[0] - sc.start_xy[0])
        self.plant = Plant(sc.grid, cfg, start=(sc.start_xy[0], sc.start_xy[1], psi0), seed=self.seed,
                           movers=[sim_mover(m) for m in sc.movers])
        self.steps_per_control = self.plant.clock.steps_per_control
        self.steps_per_tick = max(int(round(1.0 / (cfg.sim.planning_hz * cfg.sim.physics_dt_s))), 1)
        self.truth_fields = static_fields(sc.grid, cfg)
        self.fields = self.truth_fields  # what the robot knows (scripted obstacles join when sensed)
        self._unsensed: list[tuple[np.ndarray, np.ndarray, tuple[float, float]]] = []
        self._pending_events = list(sc.events)
        # The planners draw from a stream of their own, apart from the plant's disturbances.
        self.navigator = make_navigator(self.method, cfg, seed=[self.seed, 1], display=self.display)
        self.command = Command(0.0, 0.0)
        self.stopped = False
        self.status = "running"
        self.reason = ""
        self.events: list[Event] = []
        self.recorder = EpisodeRecorder(cfg)
        self.recorder.add_world(0.0, self.plant.world.grid)
        self._held_since = None  # when the collision monitor first held the robot in this spot (or last stall replan)
        self._hold_began_s = 0.0  # when the current hold began (for its release event)
        self._held_xy = (0.0, 0.0)
        self.hold_count = 0  # holds begun so far, counted as the stall replan counts them
        self._wall_s = 0.0
        self._frame: cmd.Frame | None = None
        self._display_cache: dict[str, tuple] = {}
        t0 = time.perf_counter()
        self._checked_fields = None  # the robot's map the goal was last proven reachable (or not) in
        if not self._end_if_goal_cut_off():
            self._take(self.navigator.reset(0.0, self.plant.sense(), self.fields, self._sensed_movers(), sc.goal_xy))
        self._wall_s += time.perf_counter() - t0
        self._build_frame()

    # --- commands --------------------------------------------------------------------------
    def submit(self, command) -> None:
        """Queue a command (any thread); it is applied before the next tick."""
        self._queue.put(command)

    def apply_commands(self) -> None:
        """Apply every queued command now; bad input raises InputError after the rest are applied."""
        errors = []
        while True:
            try:
                c = self._queue.get_nowait()
            except queue.Empty:
                break
            handler = self._COMMAND_HANDLERS.get(type(c))
            try:
                if handler is None:
                    raise InputError(f"unknown command {type(c).__name__}")
                handler(self, c)
            except InputError as exc:
                errors.append(str(exc))
        self._build_frame()
        if errors:
            raise InputError("; ".join(errors))

    def _on_paint(self, c: cmd.PaintCells) -> None:
        rows = np.asarray(c.rows, dtype=np.int64)
        cols = np.asarray(c.cols, dtype=np.int64)
        g = self.plant.world.grid
        if rows.size and (rows.min() < 0 or cols.min() < 0 or rows.max() >= g.height or cols.max() >= g.width):
            raise InputError("paint: cells outside the map")
        before = g.occupied[rows, cols].copy()
        self._paint(rows, cols, c.occupied)
        self._undo.append(lambda: self._paint(rows, cols, before))
        self.events.append(event(self.plant.time_s, "world", f"{rows.size} cells {'painted' if c.occupied else 'erased'}"))
        if self.status == "failed":  # the run ended with the goal cut off: erasing may have opened a way
            self._reset()

    def _on_set_param(self, c: cmd.SetParam) -> None:
        self.config = with_value(self.config, c.path, c.value)
        section = c.path.split(".")[0]
        if section in FOUNDATION_SECTIONS:  # the plant is built on them too: start the run again
            self._reset()
            return
        if section in _FIELD_SECTIONS:
            self.truth_fields = static_fields(self.plant.world.grid, self.config)
            self.fields = self.truth_fields
            self._field_version += 1
        rebuilt = self.navigator.reconfigure(self.config)
        if Rebuilt.RESET in rebuilt or (Rebuilt.PLANNER in rebuilt and self.status != "running"):
            # A run that is over has no way left to plan: replanning at the goal would plan
            # from the goal to itself (an empty picture); the new planner runs from the start.
            self._reset()
        elif Rebuilt.PLANNER in rebuilt:
            self._replan(f"{c.path} changed")

    def _on_set_config(self, c: cmd.SetConfig) -> None:
        if not isinstance(c.config, Config):
            raise InputError("SetConfig needs a workbench.config.Config")
        self.config = c.config
        self._reset()

    def _on_add_mover(self, c: cmd.AddMover) -> None:
        spec = MoverSpec(tuple(map(float, c.position_xy)), tuple(map(float, c.velocity_xy)), float(c.radius_m))
        self.plant.world.add_mover(sim_mover(spec))
        self.scenario = replace(self.scenario, movers=self.scenario.movers + (spec,))
        self._undo.append(self._drop_last_mover)
        self.events.append(event(self.plant.time_s, "world", f"mover added at ({spec.position_xy[0]:.2f}, "
                                                             f"{spec.position_xy[1]:.2f})"))

    def _drop_last_mover(self) -> None:
        self.scenario = replace(self.scenario, movers=self.scenario.movers[:-1])
        self._reset()

    def _on_set_start(self, c: cmd.SetStart) -> None:
        self._check_point(c.xy, "start")
        self._remember_scenario()
        self.scenario = self.scenario.with_start(c.xy, c.origin)
        self._reset()

    def _on_set_goal(self, c: cmd.SetGoal) -> None:
        self._check_point(c.xy, "goal")
        self._remember_scenario()
        self.scenario = self.scenario.with_goal(c.xy, c.origin)
        self._reset()

    def _remember_scenario(self) -> None:
        previous = self.scenario

        def restore() -> None:
            self.scenario = previous
            self._reset()

        self._undo.append(restore)

    def _on_set_method(self, c: cmd.SetMethod) -> None:
        self.method = method_spec(c.name).name
        self._reset()

    def _on_load_scenario(self, c: cmd.LoadScenario) -> None:
        self.scenario = load_scenario(c.source, seed=self.seed, config=self.config)
        self._undo.clear()
        self._grid_version += 1
        self._field_version += 1
        self._reset()

    def _on_reset(self, c: cmd.Reset) -> None:
        self._reset()

    def _on_replan(self, c: cmd.Replan) -> None:
        self._replan("user request")

    def _on_undo(self, c: cmd.Undo) -> None:
        if self._undo:
            self._undo.pop()()

    def _on_save_recording(self, c: cmd.SaveRecording) -> None:
        from workbench.sim.record import recording_bytes

        c.deliver(recording_bytes(self.result(), self.scenario, self.config))

    _COMMAND_HANDLERS: ClassVar[dict] = {
        cmd.PaintCells: _on_paint, cmd.SetParam: _on_set_param, cmd.SetConfig: _on_set_config,
        cmd.AddMover: _on_add_mover, cmd.SetStart: _on_set_start, cmd.SetGoal: _on_set_goal,
        cmd.SetMethod: _on_set_method, cmd.LoadScenario: _on_load_scenario, cmd.Reset: _on_reset,
        cmd.Replan: _on_replan, cmd.Undo: _on_undo, cmd.SaveRecording: _on_save_recording,
    }

    def _check_point(self, xy, what: str) -> None:
        p = np.asarray(xy, float)
        if p.shape != (2,) or not np.all(np.isfinite(p)) or not bool(self.truth_fields.grid.in_bounds(p)):
            raise InputError(f"{what} {_xy_text(xy)} is off the map")
        if bool(self.truth_fields.grid.is_occupied(p)):
            raise InputError(f"{what} {_xy_text(xy)} is inside an obstacle")

    def _paint(self, rows: np.ndarray, cols: np.ndarray, occupied) -> None:
        """Cells changed in the world, the robot's map and the fields (local update)."""
        occupied = np.broadcast_to(np.asarray(occupied, bool), rows.shape)
        world = self.plant.world
        for value in (True, False):
            sel = occupied == value
            if sel.any():
                world.set_cells(rows[sel], cols[sel], value)
        grid = world.grid
        self.truth_fields = self.truth_fields.updated(grid, rows, cols, self.config)
        self.fields = self.truth_fields if not self._unsensed else self.fields.updated(
            _with_cells(self.fields.grid, rows, cols, occupied), rows, cols, self.config)
        self.scenario = replace(self.scenario, grid=grid)
        self._grid_version += 1
        self._field_version += 1
        self.recorder.add_world(self.plant.time_s, grid)

    def _replan(self, reason: str) -> None:
        sensed = self.plant.sense()
        self._take(self.navigator.replan(reason, self.plant.time_s, sensed, self.fields, self._sensed_movers()))

    # --- the loop --------------------------------------------------------------------------
    def tick(self) -> None:
        """One planning period: commands, scripted events, supervisor, 10 physics steps."""
        error = None
        try:
            self.apply_commands()
        except InputError as exc:
            error = exc
        if self.status == "running":
            t0 = time.perf_counter()
            self._step_period()
            self._wall_s += time.perf_counter() - t0
            self._build_frame()
        if error is not None:
            raise error

    def _end_if_goal_cut_off(self) -> bool:
        """End the run at once when the robot's map proves the goal unreachable from where
        the robot stands (checked whenever that map changes): the goal is static, so
        waiting out the time limit could not change the outcome."""
        if self.fields is self._checked_fields:
            return False
        self._checked_fields = self.fields
        x, y, _ = self.plant.robot.pose()
        gx, gy = self.scenario.goal_xy
        if not proven_unreachable(self.fields, (x, y), (gx, gy)):
            return False
        self._end("failed", f"no path to the goal: ({gx:g}, {gy:g}) is cut off from the robot at ({x:.2f}, {y:.2f}) "
                            "by obstacles (inflated)", self.plant.time_s)
        return True

    def _step_period(self) -> None:
        plant = self.plant
        t = plant.time_s
        self._fire_events(t)
        self._sense_obstacles()
        if self._end_if_goal_cut_off():
            return
        sensed = plant.sense()
        movers = self._sensed_movers()
        stalled = self._held_since is not None and t - self._held_since >= self.config.supervisor.stall_replan_s
        if stalled:
            self._held_since = t  # the next stall replan is due one stall period later
        report = self.navigator.plan_step(t, sensed, self.fields, movers, stalled=stalled)
        self.recorder.on_planning_period(t, report)
        self.recorder.add_plan(t, self.navigator.plan)
        self.events.extend(report.events)
        for _ in range(self.steps_per_tick):
            if plant.step_count % self.steps_per_control == 0:
                self._control_step()
                if self.frame_listener is not None:
                    self._build_frame()
                    self.frame_listener(self._frame)
            plant.physics_step(self.command)
            if plant.collision is not None:
                c = plant.collision
                self._end("collided", f"collision with {c.kind} at ({c.point_xy[0]:.2f}, {c.point_xy[1]:.2f})", c.t_s)
                return
            x, y, _ = plant.robot.pose()
            gx, gy = self.scenario.goal_xy
            if math.hypot(x - gx, y - gy) <= self.config.supervisor.goal_tolerance_m:
                self._end("goal", "", plant.time_s)
                return
        if plant.time_s >= self.scenario.time_limit_s - 1e-9:
            why = "no path to the goal" if self.navigator.reference is None else "time limit reached before the goal"
            self._end("timeout", why, plant.time_s)

    def _end(self, status: str, reason: str, t_s: float) -> None:
        self.status = status
        self.reason = reason
        kind = {"goal": "goal", "collided": "collision", "timeout": "timeout", "failed": "no_path"}[status]
        self.events.append(event(t_s, kind, reason))
        self.events.extend(self.recorder.close(t_s))

    def _take(self, report: NavigatorReport) -> None:
        """Log a reset's or replan's report: its events and its new error references."""
        self.events.extend(report.events)
        self.recorder.add_references(self.plant.time_s, report)
        self.recorder.add_plan(self.plant.time_s, self.navigator.plan)

    def _control_step(self) -> None:
        plant = self.plant
        true = plant.true_state()
        sensed = plant.sense()
        # The monitor sees the movers as they are now, not as they were at the planning tick
        # (up to a planning period ago: 5 cm at 0.5 m/s).
        self.command, tel = self.navigator.step(plant.time_s, sensed, self.fields, self._sensed_movers())
        self.stopped = tel.stopped
        self._note_hold(true)
        self.events.extend(self.recorder.on_control_period(
            true, sensed, self.command, tel, self.navigator.error_reference, self.truth_fields,
            self.plant.world.movers))

    def _note_hold(self, true: RobotState) -> None:
        """When the current hold began (``_held_since``): a robot that is let go and held
        again before it got ``_STALL_PROGRESS_M`` away (stop and go against a wall) is
        still in the same hold. Its start and end are events."""
        if self.stopped and self._held_since is None:
            self._held_since, self._held_xy = true.t_s, (true.x_m, true.y_m)
            self.hold_count += 1
            self._hold_began_s = true.t_s
            self.events.append(event(true.t_s, "hold", f"the collision monitor stops the robot at "
                                                        f"({true.x_m:.2f}, {true.y_m:.2f})"))
        elif (not self.stopped and self._held_since is not None
              and math.hypot(true.x_m - self._held_xy[0], true.y_m - self._held_xy[1]) > _STALL_PROGRESS_M):
            self._held_since = None
            self.events.append(event(true.t_s, "release", f"driving again, {true.t_s - self._hold_began_s:.1f} s "
                                                           "after the hold began"))

    # --- world changes and sensing ------------------------------------------------------------
    def _fire_events(self, t_s: float) -> None:
        x, y, _ = self.plant.robot.pose()
        keep = []
        for ev in self._pending_events:
            due = (ev.t_s is not None and t_s >= ev.t_s) or (
                ev.robot_within_m is not None and math.hypot(x - ev.place_xy[0], y - ev.place_xy[1]) <= ev.robot_within_m)
            if not due:
                keep.append(ev)
                continue
            if ev.kind == "add_rectangle":
                rows, cols = rect_cells(self.plant.world.grid, ev.rect_xyxy)
                self.plant.world.set_cells(rows, cols, True)
                self.truth_fields = self.truth_fields.updated(self.plant.world.grid, rows, cols, self.config)
                self._unsensed.append((rows, cols, ev.place_xy))
                self._grid_version += 1
                self.recorder.add_world(t_s, self.plant.world.grid)
                self.events.append(event(t_s, "world", f"obstacle appears at {ev.rect_xyxy}"))
            elif ev.kind == "spawn_mover":
                self.plant.world.add_mover(sim_mover(ev.mover))
                self.events.append(event(t_s, "world", f"mover appears at {ev.mover.position_xy}"))
        self._pending_events = keep

    def _sense_obstacles(self) -> None:
        """Scripted obstacles within sensor range join the robot's map (incremental field update)."""
        if not self._unsensed:
            return
        x, y, _ = self.plant.robot.pose()
        rng = self.config.supervisor.sensor_range_m
        still = []
        for rows, cols, place in self._unsensed:
            if math.hypot(x - place[0], y - place[1]) <= rng:
                grid = _with_cells(self.fields.grid, rows, cols, True)
                self.fields = self.fields.updated(grid, rows, cols, self.config)
                self._field_version += 1
            else:
                still.append((rows, cols, place))
        self._unsensed = still
        if not still:
            self.fields = self.truth_fields

    def _sensed_movers(self) -> tuple[Mover, ...]:
        x, y, _ = self.plant.robot.pose()
        rng = self.config.supervisor.sensor_range_m
        return tuple(m for m in self.plant.world.mover_states()
                     if math.hypot(m.position_xy[0] - x, m.position_xy[1] - y) <= rng)

    # --- outputs ----------------------------------------------------------------------------
    def frame(self) -> cmd.Frame:
        """The latest snapshot (built once per tick; cheap to call)."""
        return self._frame

    def _build_frame(self) -> None:
        plant, nav = self.plant, self.navigator
        raw, tree = self._display_arrays("plan", nav.plan, _plan_arrays)
        rollouts, scores, chosen = self._display_arrays("local", nav.local_plan, _rollout_arrays)
        reference = self._display_arrays("reference", nav.reference, _reference_array)
        tel = self.recorder.latest()
        tel.update(stopped=bool(self.stopped))
        self._frame = cmd.make_frame(
            t_s=plant.time_s, status=self.status, pose_xyp=plant.robot.pose(), robot=self.config.robot,
            start_xy=self.scenario.start_xy, goal_xy=self.scenario.goal_xy,
            grid_version=self._grid_version, field_version=self._field_version,
            raw_path_xy=raw, reference=reference, tree_edges=tree, rollouts_xy=rollouts, rollout_scores=scores,
            chosen_rollout=chosen, movers=plant.world.mover_states(), risk=self.config.risk, telemetry=tel,
            metrics=self._running_metrics(), events=self.events, planning_time_s=nav.planning_time_s,
            plan_count=nav.plan_count)

    def _display_arrays(self, key: str, source, convert) -> tuple:
        """``convert(source)`` once per plan / local plan: every frame until the next one
        shares the same read-only arrays, so a viewer re-sends them only when they change."""
        cached = self._display_cache.get(key)
        if cached is None or cached[0] is not source:
            cached = self._display_cache[key] = (source, convert(source))
        return cached[1]

    def _running_metrics(self) -> dict:
        return {**self.recorder.running_metrics(), "plan_count": self.navigator.plan_count, "method": self.method,
                "scenario": self.scenario.name, "start_from": self.scenario.start_from,
                "goal_from": self.scenario.goal_from, "monitor_holds": self.hold_count}

    @property
    def grid(self) -> OccupancyGrid:
        """The world's occupancy now (for the UI)."""
        return self.plant.world.grid

    def run_to_end(self) -> EpisodeResult:
        """Tick until the goal, a collision or the time limit (never longer)."""
        max_ticks = int(math.ceil(self.scenario.time_limit_s * self.config.sim.planning_hz)) + 2
        for _ in range(max_ticks):
            if self.status != "running":
                break
            self.tick()
        if self.status == "running":
            self._end("timeout", "time limit reached before the goal", self.plant.time_s)
        return self.result()

    def result(self) -> EpisodeResult:
        log = self.recorder.columns()
        metrics = self.recorder.metrics(log, self.events, self.status, self.plant.time_s)
        return EpisodeResult(scenario=self.scenario.name, method=self.method, seed=self.seed,
                             success=self.status == "goal", collided=self.status == "collided",
                             reason=self.reason, metrics=metrics, events=tuple(self.events), log=log,
                             references=tuple(self.recorder.references), world=tuple(self.recorder.world),
                             movers=tuple(self.recorder.movers), plans=tuple(self.recorder.plans),
                             wall_time_s=self._wall_s)


def _xy_text(xy) -> str:
    """A point for a message: two decimals (centimetres), not 17 digits of a click."""
    try:
        return "(" + ", ".join(f"{float(v):.2f}" for v in xy) + ")"
    except (TypeError, ValueError):
        return repr(xy)


def _plan_arrays(plan) -> tuple[np.ndarray, np.ndarray]:
    """(raw path (N, 2), tree edges (E, 2, 2)) of a plan for display, read-only."""
    if plan is None:
        raw, tree = np.zeros((0, 2)), np.zeros((0, 2, 2))
    else:
        raw = np.array(plan.path_xy, float).reshape(-1, 2)
        tree = np.array(plan.tree_edges, float).reshape(-1, 2, 2)
    raw.setflags(write=False)
    tree.setflags(write=False)
    return raw, tree


def _rollout_arrays(lp) -> tuple[np.ndarray, np.ndarray, int]:
    """(rollouts (R, S, 2), scores (R,) NaN where rejected, chosen index) for display, read-only."""
    if lp is None:
        rollouts, scores, chosen = np.zeros((0, 0, 2)), np.zeros(0), -1
    else:
        rollouts = np.array(np.asarray(lp.rollouts, float)[..., :2])
        scores = np.where(np.asarray(lp.valid, bool), np.asarray(lp.scores, float), np.nan)
        chosen = int(lp.best)
    rollouts.setflags(write=False)
    scores.setflags(write=False)
    return rollouts, scores, chosen



def _reference_array(reference) -> np.ndarray:
    """(M, 6) t, x, y, psi, v, kappa of a reference for display (empty for None)."""
    return np.zeros((0, 6)) if reference is None else reference.as_array()


def _with_cells(grid: OccupancyGrid, rows, cols, value) -> OccupancyGrid:
    occ = grid.occupied.copy()
    occ[rows, cols] = value
    return OccupancyGrid(occ, grid.resolution_m, grid.origin_xy)
