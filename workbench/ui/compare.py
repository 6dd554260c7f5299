"""Compare mode in the page: up to four methods on one map, one colour each.

The session's episode is a :class:`~workbench.sim.compare.LockstepEpisodes`; "Compare
checked methods" sends it a ``SetMethods`` command, choosing one method in the Sim
panel goes back to one. While it runs several, its frames are ``LockstepFrame``\\ s:
the shared layers (grid, risk field, movers, start and goal) are drawn once by
:class:`~workbench.ui.layers.SceneLayers` from a copy without the per-method arrays,
and :class:`ComparePanel` draws each method's robot, trail, reference and rollouts in
its colour, with a legend, a toggle per method, the live table, an overlay plot of one
signal and the "Download comparison" button. The table and the files are pure
functions of frames, tested headless::

    rows = comparison_rows(frame)            # one dict per method
    best = best_marks(rows)                  # column -> indices of the best rows
    text = comparison_csv(rows)
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import zipfile
from collections import deque

import numpy as np

from workbench.config import to_toml
from workbench.core.navigation.registry import method_names
from workbench.sim.commands import SetMethods
from workbench.sim.compare import MAX_COMPARED, LockstepFrame, check_methods
from workbench.ui.layers import (
    Z_PATH,
    Z_ROBOT,
    Z_ROLLOUT,
    Z_TRAJ,
    footprint_segments,
    polyline_segments,
    rollout_segments,
    send_segments,
)
from workbench.ui.panels import PlotHistory, _client, _fmt

# Four colours that stay apart on the light map, and the emoji squares that match them
# (markdown in viser's panel shows emoji, not styled HTML).
LANE_RGB = ((0.12, 0.47, 0.71), (1.0, 0.50, 0.05), (0.17, 0.63, 0.17), (0.58, 0.40, 0.74))
LANE_HEX = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")
LANE_SWATCH = ("\N{LARGE BLUE SQUARE}", "\N{LARGE ORANGE SQUARE}", "\N{LARGE GREEN SQUARE}",
               "\N{LARGE PURPLE SQUARE}")
OVERLAY_SIGNALS = ("e_y", "e_psi", "e_v", "error_m", "v", "k_y")
# Per-method layers the shared drawer leaves out in compare mode (they are drawn per method).
_PER_METHOD_LAYERS = ("robot",)

# (key, column title, which value is best: "min", "max", "goal" (status), "fastest goal")
COLUMNS = (
    ("status", "Status", "goal"),
    ("time_s", "Time (s)", "fastest goal"),
    ("mean_tracking_error_m", "Mean error (m)", "min"),
    ("max_lateral_error_m", "Max lateral (m)", "min"),
    ("recovery_time_s", "Recovery (s)", "min"),
    ("min_clearance_m", "Min clearance (m)", "max"),
    ("replans", "Replans", "min"),
    ("monitor_holds", "Monitor holds", "min"),
)

TABLE_HZ = 2.0
PLOT_HZ = 5.0
TRAIL_HZ = 2.0
TRAIL_STEP_M = 0.05  # a trail point every 5 cm of travel
PACE_WINDOW_S = 3.0
SLOW_SHARE = 0.9  # sim time slower than this share of the asked speed: say so


# --- the table (pure) -----------------------------------------------------------------


def comparison_rows(frame: LockstepFrame) -> list[dict]:
    """One row per method: status, time so far and the running metrics of its frame."""
    rows = []
    for method, lane in zip(frame.methods, frame.lanes):
        m = lane.metrics or {}
        rows.append({
            "method": method, "status": lane.status, "time_s": float(lane.t_s),
            **{k: _float(m.get(k)) for k in ("mean_tracking_error_m", "max_lateral_error_m", "recovery_time_s",
                                              "min_clearance_m")},
            # As `workbench run` counts them: every finished plan, the first one included.
            "replans": sum(1 for e in lane.events if e[1] == "replan_end"),
            "monitor_holds": int(m.get("monitor_holds", 0)),
        })
    return rows


def best_marks(rows: list[dict]) -> dict[str, set[int]]:
    """For each column, the rows holding its best value (ties all; none when no row has a number)."""
    out: dict[str, set[int]] = {}
    reached = [i for i, r in enumerate(rows) if r["status"] == "goal"]
    for key, _, rule in COLUMNS:
        if rule == "goal":
            out[key] = set(reached)
            continue
        pool = reached if rule == "fastest goal" else range(len(rows))
        values = {i: rows[i][key] for i in pool if math.isfinite(rows[i][key])}
        if not values:
            out[key] = set()
            continue
        best = max(values.values()) if rule == "max" else min(values.values())
        out[key] = {i for i, v in values.items() if v == best}
    return out


def comparison_markdown(rows: list[dict]) -> str:
    """The table as markdown, a column per method (headed by its colour: the panel is
    narrow), a row per measure; the best value of each row in bold."""
    best = best_marks(rows)
    head = "| | " + " | ".join(f"{LANE_SWATCH[i % len(LANE_SWATCH)]} {r['method']}" for i, r in enumerate(rows)) + " |"
    lines = [head, "|---|" + "---|" * len(rows)]
    for key, title, _ in COLUMNS:
        cells = []
        for i, r in enumerate(rows):
            v = r[key]
            text = str(v) if isinstance(v, (str, int)) else _fmt(v, 1 if key == "time_s" else 3)
            cells.append(f"**{text}**" if i in best[key] else text)
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n\n**bold**: the best in its row"


def comparison_csv(rows: list[dict]) -> str:
    """The table as CSV (empty cells for missing numbers) with a ``best_in`` column
    naming the columns where that method is best."""
    best = best_marks(rows)
    keys = ["method"] + [k for k, _, _ in COLUMNS] + ["best_in"]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    for i, r in enumerate(rows):
        row = {k: ("" if isinstance(r[k], float) and not math.isfinite(r[k]) else r[k]) for k in keys[:-1]}
        row["best_in"] = " ".join(k for k, _, _ in COLUMNS if i in best[k])
        writer.writerow(row)
    return buf.getvalue()


def legend_markdown(methods) -> str:
    return "  \n".join(f"{LANE_SWATCH[i]} **{m}**" for i, m in enumerate(methods))


def pace_text(rate: float | None, speed: float, running: bool) -> str:
    """What the page says about sim time against wall time (nothing while paused or over)."""
    if not running or rate is None:
        return ""
    if rate < SLOW_SHARE * speed:
        return (f"**Sim at x{rate:.2f}** of real time (asked x{speed:g}): this machine cannot keep up, "
                "so sim time runs slower, for every method alike.")
    return f"Sim at x{rate:.2f} of real time, every method at the same sim time."


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


# --- trails and the comparison files ---------------------------------------------------


class Trails:
    """Each method's driven path, one point per ``TRAIL_STEP_M``, from the frames drawn."""

    def __init__(self):
        self.points: list[list[tuple[float, float]]] = []
        self._t: list[float] = []

    def add(self, frame: LockstepFrame) -> None:
        if len(self.points) != len(frame.lanes):
            self.points = [[] for _ in frame.lanes]
            self._t = [-math.inf] * len(frame.lanes)
        for i, lane in enumerate(frame.lanes):
            pts = self.points[i]
            if lane.t_s < self._t[i]:  # a reset: the run starts again
                pts.clear()
            self._t[i] = lane.t_s
            x, y = lane.pose_xyp[0], lane.pose_xyp[1]
            if not pts or math.hypot(x - pts[-1][0], y - pts[-1][1]) >= TRAIL_STEP_M:
                pts.append((x, y))

    def array(self, i: int) -> np.ndarray:
        return np.array(self.points[i], float).reshape(-1, 2) if i < len(self.points) else np.zeros((0, 2))


def trails_png(grid, methods, trails: Trails, start_xy, goal_xy) -> bytes:
    """The map with every method's trail in its colour, start and goal (PNG bytes)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    xmin, ymin, xmax, ymax = grid.bounds_m
    fig = Figure(figsize=(8, 8 * (ymax - ymin) / max(xmax - xmin, 1e-9) + 0.6), dpi=100)
    ax = fig.add_subplot()
    ax.imshow(grid.occupied, cmap="Greys", origin="lower", extent=(xmin, xmax, ymin, ymax), vmin=0, vmax=1.4)
    for i, m in enumerate(methods):
        xy = trails.array(i)
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], color=LANE_HEX[i], lw=2, label=m)
    ax.plot(*start_xy, "o", color="#1e9e3c", ms=9, label="start")
    ax.plot(*goal_xy, "*", color="#dc9600", ms=14, label="goal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def comparison_zip(rows, png: bytes, config, scenario, methods, seed: int) -> bytes:
    """comparison.csv, comparison-trails.png, the config, the scenario and its map, and
    a README with the commands that run the same comparison again (on more seeds)."""
    from workbench.sim.scenario_export import scenario_files

    listed = ",".join(methods)
    readme = (
        "A comparison made in the workbench page.\n\n"
        f"The same comparison from the command line (seed {seed}):\n\n"
        f"    workbench run --scenario comparison-scenario.toml --method {listed} --config comparison-config.toml "
        f"--seed {seed} --json\n\n"
        "On more seeds:\n\n"
        f"    workbench bench tracking --scenarios comparison-scenario.toml --methods {listed} "
        "--config comparison-config.toml --runs 20\n"
    )
    files = {"comparison.csv": comparison_csv(rows).encode(), "comparison-trails.png": png,
             "comparison-config.toml": to_toml(config).encode(), "README.txt": readme.encode(),
             **scenario_files(scenario, "comparison-scenario")}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()


# --- the panel and the per-method layers ------------------------------------------------

# What the shared drawer gets instead of the first method's own arrays: nothing to draw,
# and a parked robot (its layer is off meanwhile), so none of them is sent per frame.
_EMPTY = {"tree_edges": np.zeros((0, 2, 2)), "raw_path_xy": np.zeros((0, 2)), "reference": np.zeros((0, 6)),
          "rollouts_xy": np.zeros((0, 0, 2)), "rollout_scores": np.zeros(0), "footprint_xy": np.zeros((4, 2))}
for _a in _EMPTY.values():
    _a.setflags(write=False)


class ComparePanel:
    """The Compare folder and the per-method scene nodes (drawn by the frame pump)."""

    def __init__(self, server, session, layers, panels, guard):
        self.server = server
        self.session = session
        self.layers = layers
        self.panels = panels
        self.methods: tuple[str, ...] = ()
        self.trails = Trails()
        self._handles: dict[str, object] = {}
        self._sources: dict[str, object] = {}  # node -> the frame array drawn last (by identity)
        self._shown: dict[str, bool] = {}
        self._toggles: list = []
        self._plot = None
        self._history: PlotHistory | None = None
        self._layers_before: dict[str, bool] = {}
        self._next = {"table": 0.0, "plot": 0.0, "trail": 0.0}
        self._pace: deque[tuple[float, float]] = deque()
        self.last_rows: list[dict] = []
        gui = server.gui
        with gui.add_folder("Compare", expand_by_default=False) as folder:
            self.folder = folder
            gui.add_markdown(f"Tick up to {MAX_COMPARED} methods; they run on the same map, start, goal, movers "
                             "and seed, in the same sim time, and every edit goes to all of them. Choosing one "
                             "method in the Sim panel ends the comparison.")
            self.picks = {name: gui.add_checkbox(name, initial_value=name == session.method) for name in method_names()}
            self.start = gui.add_button("Compare checked methods")
            self.legend = gui.add_markdown("")
            self.pace = gui.add_markdown("")
            self.table = gui.add_markdown("")
            self.signal = gui.add_dropdown("Overlay signal", OVERLAY_SIGNALS, initial_value="e_y")
            self.download = gui.add_button("Download comparison", disabled=True)
        self.start.on_click(guard(self._on_start))
        self.signal.on_update(guard(lambda e: self._new_plot()))
        self.download.on_click(guard(self._on_download))

    # --- controls -----------------------------------------------------------------------
    def _on_start(self, event) -> None:
        names = check_methods([n for n, box in self.picks.items() if box.value], MAX_COMPARED)
        self.session.method = names[0]  # what "Run PSO" tunes
        self.panels.method.value = names[0]  # shown only: a value set here sends no SetMethod
        self.session.submit(SetMethods(names))

    def _on_download(self, event) -> None:
        if not self.methods:
            raise ValueError("no comparison is running")
        episode = self.session.episode
        png = trails_png(episode.grid, self.methods, self.trails, episode.scenario.start_xy, episode.scenario.goal_xy)
        data = comparison_zip(self.last_rows, png, self.session.config, episode.scenario, self.methods,
                              self.session.seed)
        _client(self.server, event).send_file_download("comparison.zip", data, save_immediately=True)

    # --- drawing (the frame pump) ---------------------------------------------------------
    def shared(self, frame):
        """The frame the shared drawer gets: in compare mode without the per-method arrays."""
        if not isinstance(frame, LockstepFrame):
            if self.methods:
                self._leave()
            return frame
        if frame.methods != self.methods:
            self._enter(frame.methods)
        return dataclasses.replace(frame, chosen_rollout=-1, pose_xyp=(0.0, 0.0, 0.0), **_EMPTY)

    def draw(self, frame, now_s: float) -> None:
        self._note_pace(frame, now_s)
        if not isinstance(frame, LockstepFrame):
            return
        self.trails.add(frame)
        trails_due = now_s >= self._next["trail"]
        for i, lane in enumerate(frame.lanes):
            self._draw_lane(i, lane, trails_due)
        if trails_due:
            self._next["trail"] = now_s + 1.0 / TRAIL_HZ
        if self._history is not None:
            lanes = frame.telemetry.get("lanes", {})
            key = self.signal.value
            self._history.add(frame.t_s, {m: lanes.get(m, {}).get(key) for m in self.methods})
        if now_s >= self._next["plot"] and self._plot is not None:
            self._next["plot"] = now_s + 1.0 / PLOT_HZ
            data = self._history.arrays()
            if len(data[0]) >= 2:
                self._plot.data = data
        if now_s >= self._next["table"]:
            self._next["table"] = now_s + 1.0 / TABLE_HZ
            self.last_rows = comparison_rows(frame)
            self._set(self.table, comparison_markdown(self.last_rows))
            running = self.session.playing and frame.status == "running"
            self._set(self.pace, pace_text(self.pace_rate(), self.session.speed, running))

    def _draw_lane(self, i: int, lane, trails_due: bool) -> None:
        rgb = LANE_RGB[i]
        pale = tuple(0.55 + 0.45 * c for c in rgb)  # rollouts lighter than the chosen one
        self._segments(i, "robot", footprint_segments(lane.footprint_xy, lane.pose_xyp, Z_ROBOT), rgb, 0.06)
        if self._new(i, "reference", lane.reference):
            self._segments(i, "reference", polyline_segments(lane.reference[:, 1:3], Z_TRAJ), rgb, 0.06)
        if self._new(i, "rollouts", lane.rollouts_xy):
            pts, _ = rollout_segments(lane.rollouts_xy, lane.rollout_scores, Z_ROLLOUT)
            self._segments(i, "rollouts", pts, pale, 0.012)
            r = np.asarray(lane.rollouts_xy)
            c = int(lane.chosen_rollout)
            chosen = polyline_segments(r[c], Z_ROLLOUT + 0.005) if 0 <= c < len(r) else np.zeros((0, 2, 3))
            self._segments(i, "chosen", chosen, rgb, 0.04)
        if trails_due:
            self._segments(i, "trail", polyline_segments(self.trails.array(i), Z_PATH), rgb, 0.05)

    def _segments(self, i: int, part: str, points, rgb, thickness: float) -> None:
        name = f"/compare/{i}/{part}"
        self._handles[name] = send_segments(self.server.scene, self._handles.get(name), name, points, rgb, thickness,
                                            self._shown.get(self.methods[i], True))

    def _new(self, i: int, part: str, source) -> bool:
        key = f"{i}/{part}"
        if self._sources.get(key) is source:
            return False
        self._sources[key] = source
        return True

    def _set(self, handle, text: str) -> None:
        if handle.content != text:  # unchanged text: no message
            handle.content = text

    # --- entering and leaving compare mode --------------------------------------------------
    def _enter(self, methods) -> None:
        self._clear_nodes()
        self.methods = tuple(methods)
        self.trails = Trails()
        self._shown = dict.fromkeys(self.methods, True)
        for name in _PER_METHOD_LAYERS:
            self._layers_before.setdefault(name, self.layers.visible[name])
            self._show_layer(name, False)
        for name, box in self.picks.items():
            box.value = name in self.methods
        self.legend.content = legend_markdown(self.methods)
        for t in self._toggles:
            t.remove()
        with self.folder:
            self._toggles = [self._toggle(m) for m in self.methods]
        self._new_plot()
        self.download.disabled = False

    def _toggle(self, method: str):
        box = self.server.gui.add_checkbox(f"show {method}", initial_value=True)

        def on(_event) -> None:
            self._shown[method] = bool(box.value)
            i = self.methods.index(method)
            for name, handle in self._handles.items():
                if name.startswith(f"/compare/{i}/"):
                    handle.visible = self._shown[method]

        box.on_update(on)
        return box

    def _new_plot(self) -> None:
        import viser

        if self._plot is not None:
            self._plot.remove()
            self._plot = None
        if not self.methods:
            return
        self._history = PlotHistory(self.methods)
        series = (viser.uplot.Series(label="t (s)"),) + tuple(
            viser.uplot.Series(label=m, stroke=LANE_HEX[i], width=1.5) for i, m in enumerate(self.methods))
        with self.folder:
            self._plot = self.server.gui.add_uplot(
                data=tuple(np.zeros(1) for _ in range(len(self.methods) + 1)), series=series,
                title=f"{self.signal.value}, every method", aspect=2.0, scales={"x": {"time": False}})

    def _leave(self) -> None:
        self._clear_nodes()
        self.methods = ()
        for t in self._toggles:
            t.remove()
        self._toggles = []
        if self._plot is not None:
            self._plot.remove()
            self._plot = None
        for name, was in self._layers_before.items():
            self._show_layer(name, was)
        self._layers_before = {}
        for box in (self.legend, self.table):
            box.content = ""
        self.download.disabled = True

    def _show_layer(self, name: str, on: bool) -> None:
        self.layers.set_visible(name, on)
        box = self.panels.layer_boxes.get(name)
        if box is not None:
            box.value = on  # the Layers checkbox says what is drawn

    def _clear_nodes(self) -> None:
        for handle in self._handles.values():
            handle.remove()
        self._handles.clear()
        self._sources.clear()

    # --- pace -----------------------------------------------------------------------------
    def _note_pace(self, frame, now_s: float) -> None:
        pace = self._pace
        if pace and frame.t_s < pace[-1][1]:
            pace.clear()  # a reset
        pace.append((now_s, frame.t_s))
        while pace and pace[0][0] < now_s - PACE_WINDOW_S:
            pace.popleft()

    def pace_rate(self) -> float | None:
        """Sim seconds per wall second over the last few seconds (None before there are two)."""
        if len(self._pace) < 2 or self._pace[-1][0] - self._pace[0][0] < 0.5:
            return None
        (w0, t0), (w1, t1) = self._pace[0], self._pace[-1]
        return (t1 - t0) / (w1 - w0)
