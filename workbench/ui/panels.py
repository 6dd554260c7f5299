"""The side panels: sim transport, layers, live plots, parameter sliders, metrics, files.

Every control only calls the :class:`~workbench.ui.session.Session` API (which turns it
into a command for the episode thread); every callback is wrapped by :func:`~workbench.ui.notify.guarded`,
so an exception becomes a notification in the page and the server goes on.

Sliders are bound to config paths; their ranges come from ``field_bounds``::

    lo, hi = slider_range("risk.lambda1")     # (0.0, 10.0): declared [0, 100], shown up to 10x default
"""

from __future__ import annotations

import functools
import threading
from collections import deque
from pathlib import Path

import numpy as np

from workbench.config import Config, config_from_dict, field_bounds, get_value, to_toml
from workbench.core.navigation.registry import method_names
from workbench.errors import InputError, WorkbenchError
from workbench.fileio import parse_toml_text
from workbench.sim.scenario import scenario_names
from workbench.ui.events_panel import EventsPanel
from workbench.ui.layers import colorbar_html, field_vmax
from workbench.ui.notify import guarded
from workbench.ui.pso_panel import PsoPanel
from workbench.ui.session import SPEED_MAX, SPEED_MIN
from workbench.ui.uploads import take_upload

# Sliders, grouped as the panel shows them: folder -> config paths.
SLIDER_GROUPS: dict[str, tuple[str, ...]] = {
    "Risk field (eq. 8)": ("risk.lambda1", "risk.lambda2", "risk.lambda3"),
    "Global planner (eq. 9-10)": (
        "global_planner.eta",
        "global_planner.goal_bias",
        "global_planner.alpha",
        "global_planner.beta",
        "global_planner.gamma",
        "global_planner.zeta",
    ),
    "Local planner (eq. 11)": ("local_planner.a", "local_planner.b", "local_planner.c", "local_planner.d"),
    "Fuzzy scheduler (Table 2)": (
        "fuzzy.e_scale",
        "fuzzy.ec_scale",
        "fuzzy.lambda_y",
        "fuzzy.lambda_psi",
        "fuzzy.lambda_v",
    ),
    "PSO (eq. 5)": ("pso.particles", "pso.iterations", "pso.inertia", "pso.c1", "pso.c2"),
}
SLIDER_PATHS = tuple(p for group in SLIDER_GROUPS.values() for p in group)
# On/off parameters, as checkboxes at the head of their slider group.
SWITCH_GROUPS: dict[str, tuple[str, ...]] = {"Fuzzy scheduler (Table 2)": ("fuzzy.scheduling",)}

PLOT_WINDOW_S = 30.0
PLOT_SERIES = {
    "Tracking errors": ("e_y", "e_psi", "e_v"),
    "Gains K": ("k_y", "k_psi", "k_v"),
    "Lyapunov V (eq. 7)": ("V",),
}
_SERIES_COLORS = ("#d62728", "#1f77b4", "#2ca02c")

METRIC_ROWS = (
    ("Tracking error (m)", "mean_tracking_error_m"),
    ("Max lateral error (m)", "max_lateral_error_m"),
    ("Recovery time (s)", "recovery_time_s"),
    ("Min clearance (m)", "min_clearance_m"),
)


# --- pure helpers (tested headless) ---------------------------------------------------


def slider_range(path: str, defaults: Config | None = None) -> tuple[float, float]:
    """The slider's (min, max): the declared bounds, the max capped at 10x the default so
    the useful part is not squeezed into a sliver; typed values outside stay refused by
    the config's own range check."""
    lo, hi, _ = field_bounds(path)
    default = get_value(defaults or Config(), path)
    lo = 0.0 if lo is None else lo
    cap = max(10.0 * abs(default), lo + 1.0)
    hi = cap if hi is None else min(hi, cap)
    if isinstance(default, int):
        return int(lo), int(hi)
    return float(lo), float(hi)


def slider_step(path: str) -> float:
    default = get_value(Config(), path)
    if isinstance(default, int):
        return 1
    return 0.01 if abs(default) >= 0.05 or default == 0 else 0.001


class PlotHistory:
    """The last ``window_s`` of telemetry, one sample per distinct sim time."""

    def __init__(self, keys: tuple[str, ...], window_s: float = PLOT_WINDOW_S, max_samples: int = 4000):
        self.keys = keys
        self.window_s = window_s
        self._t: deque[float] = deque(maxlen=max_samples)
        self._v: deque[tuple[float, ...]] = deque(maxlen=max_samples)

    def add(self, t_s: float, telemetry: dict) -> None:
        if self._t and t_s < self._t[-1]:  # time went back: a reset or a new scenario
            self._t.clear()
            self._v.clear()
        if self._t and t_s == self._t[-1]:
            # Same sim time (a tick's end, then its first control step): the newer wins.
            self._v[-1] = tuple(_num(telemetry.get(k)) for k in self.keys)
            return
        self._t.append(float(t_s))
        self._v.append(tuple(_num(telemetry.get(k)) for k in self.keys))
        while self._t and self._t[0] < t_s - self.window_s:
            self._t.popleft()
            self._v.popleft()

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(t, series...) with only the rows where every series is a number: uPlot's
        auto-range turns to NaN on a single NaN and then draws nothing."""
        t = np.fromiter(self._t, dtype=float, count=len(self._t))
        v = np.array(self._v, dtype=float).reshape(len(self._t), len(self.keys))
        keep = np.isfinite(v).all(axis=1)
        t, v = t[keep], v[keep]
        return (t,) + tuple(v[:, i] for i in range(len(self.keys)))


def metrics_markdown(frame) -> str:
    m = frame.metrics or {}
    rows = [(label, _fmt(m.get(key))) for label, key in METRIC_ROWS]
    rows.append(("Planning time (ms)", _fmt(frame.planning_time_s * 1e3 if frame.planning_time_s else None, 1)))
    rows.append(("Plans", str(frame.plan_count)))
    rows.append(("Status", f"{frame.status} at t = {frame.t_s:.1f} s"))
    body = "\n".join(f"| {a} | {b} |" for a, b in rows)
    return "| Metric | Value |\n|---|---|\n" + body


# How a finished run's status reads in the page.
_ENDINGS = {"goal": "goal reached", "collided": "collided", "timeout": "time limit reached", "failed": "no path to the goal"}


def status_markdown(frame, playing: bool, speed: float) -> str:
    """The Sim panel's status: transport state while the run goes on, how it ended once
    it is over (a finished run is not "playing": nothing moves any more), and where the
    start and goal came from."""
    ending = _ENDINGS.get(frame.status)
    if ending is None:
        state = "playing" if playing else "paused"
        line = f"**{state}** x{speed:g} · {frame.status} · t = {frame.t_s:.1f} s"
    else:
        # The end event's detail says why (collided with what, which goal is cut off).
        detail = next((d for _, kind, d in reversed(frame.events) if kind in ("collision", "timeout", "no_path")), "")
        line = f"**finished**: {ending} at t = {frame.t_s:.1f} s"
        if detail:
            line += f" ({detail.removeprefix('no path to the goal: ')})"
    m = frame.metrics or {}
    ends = " · ".join(
        f"{what} ({xy[0]:.2f}, {xy[1]:.2f}) {_origin_text(m.get(f'{what}_from'))}".rstrip()
        for what, xy in (("start", frame.start_xy), ("goal", frame.goal_xy)))
    return f"{line}\n\n{ends}"


def _origin_text(origin: str | None) -> str:
    return {None: "", "map file": "from the map file", "farthest free pair": "(farthest free pair: the map names none)",
            "scenario file": "from the scenario", "command line": "from --start/--goal"}.get(origin, origin)


def scenario_choices(maps_dir: Path | None) -> tuple[str, ...]:
    """The built-in scenarios, then scenario and map files under ``maps/``."""
    builtin = scenario_names()
    out = list(builtin)
    if maps_dir is not None and maps_dir.is_dir():
        for f in sorted(maps_dir.rglob("*")):
            if not f.is_file() or f.suffix not in (".yaml", ".yml", ".map", ".toml"):
                continue
            if f.suffix == ".toml" and f.stem in builtin:
                continue  # the built-in scenario files are listed by name already
            out.append(str(f))
    return tuple(dict.fromkeys(out))


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _fmt(v, digits: int = 3) -> str:
    if v is None:
        return "-"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "-" if not np.isfinite(f) else f"{f:.{digits}f}"


# --- the panels ---------------------------------------------------------------------------


class Panels:
    """Builds every folder of the side panel and keeps the handles the pump updates."""

    def __init__(self, server, session, layers, maps_dir: Path | None, current_grid, tuner=None):
        self.server = server
        self.session = session
        self.layers = layers
        self.current_grid = current_grid
        self.tuner = tuner
        self._syncing = False
        gui = server.gui
        g = lambda fn: guarded(server, fn)  # noqa: E731

        with gui.add_folder("Sim"):
            self.play = gui.add_button("Play", icon=None)
            self.pause = gui.add_button("Pause")
            self.step = gui.add_button("Step")
            self.reset = gui.add_button("Reset")
            self.speed = gui.add_slider("Speed (x)", SPEED_MIN, SPEED_MAX, 0.25, session.speed)
            choices = scenario_choices(maps_dir)
            if session.source not in choices:
                choices = (session.source,) + choices
            self.scenario = gui.add_dropdown("Scenario / map", choices, initial_value=session.source)
            self.method = gui.add_dropdown("Method", method_names(), initial_value=session.method)
            self.replan = gui.add_button("Replan now")
            self.status = gui.add_markdown("")
        self.play.on_click(g(lambda e: session.play()))
        self.pause.on_click(g(lambda e: session.pause()))
        self.step.on_click(g(lambda e: session.step(1)))
        self.reset.on_click(g(lambda e: session.reset()))
        self.speed.on_update(g(lambda e: session.set_speed(self.speed.value)))
        self.scenario.on_update(g(self._on_scenario))
        self.method.on_update(g(self._on_method))
        self.replan.on_click(g(self._on_replan))

        with gui.add_folder("Layers"):
            self.layer_boxes = {}
            for name in layers.visible:
                box = gui.add_checkbox(name, initial_value=layers.visible[name])
                box.on_update(g(lambda e, n=name, b=box: layers.set_visible(n, b.value)))
                self.layer_boxes[name] = box
            self.field_choice = gui.add_dropdown("Risk field", ("Phi", "O", "D", "S"), initial_value=layers.field_choice)
            self.field_choice.on_update(g(self._on_field_choice))
            self.field_legend = gui.add_html(self._legend())
            self.view_3d = gui.add_checkbox("3D view", initial_value=False)
            self.view_3d.on_update(g(lambda e: layers.set_3d(self.view_3d.value)))

        with gui.add_folder("Plots", expand_by_default=False):
            self.histories = {}
            self.plots = {}
            import viser

            for title, keys in PLOT_SERIES.items():
                hist = PlotHistory(keys)
                series = (viser.uplot.Series(label="t (s)"),) + tuple(
                    viser.uplot.Series(label=k, stroke=_SERIES_COLORS[i % 3], width=1.5) for i, k in enumerate(keys)
                )
                self.histories[title] = hist
                self.plots[title] = gui.add_uplot(
                    data=tuple(np.zeros(1) for _ in range(len(keys) + 1)), series=series, title=title, aspect=2.0,
                    scales={"x": {"time": False}},  # sim seconds, not a wall-clock date
                )

        with gui.add_folder("Metrics"):
            self.metrics = gui.add_markdown("")
        self.events = EventsPanel(gui)

        self.sliders = {}
        self.switches = {}
        with gui.add_folder("Parameters", expand_by_default=False):
            for group, paths in SLIDER_GROUPS.items():
                with gui.add_folder(group, expand_by_default=False):
                    for path in SWITCH_GROUPS.get(group, ()):
                        self.switches[path] = self._add_param_switch(gui, path, session.config)
                    for path in paths:
                        self.sliders[path] = self._add_param_slider(gui, path, session.config)

        self.pso = PsoPanel(gui, server, session, tuner, g, on_applied=self.sync_sliders)

        with gui.add_folder("Files", expand_by_default=False):
            self.export_config = gui.add_button("Download config (TOML)")
            self.export_map = gui.add_button("Download map (ROS zip)")
            self.upload_config = gui.add_upload_button("Upload config (TOML)", mime_type="*/*")
        self.export_config.on_click(g(self._on_export_config))
        self.export_map.on_click(g(self._on_export_map))
        self.upload_config.on_upload(g(self._on_upload_config))

    # --- sliders ------------------------------------------------------------------------
    def _add_param_slider(self, gui, path: str, cfg: Config):
        lo, hi = slider_range(path)
        value = get_value(cfg, path)
        value = min(max(value, lo), hi) if not (lo <= value <= hi) else value
        _, _, doc = field_bounds(path)
        slider = gui.add_slider(path.split(".")[-1], lo, hi, slider_step(path), value, hint=f"{path}: {doc}" if doc else path)
        slider.on_update(guarded(self.server, lambda e, p=path, s=slider: self._on_param(p, s)))
        return slider

    def _add_param_switch(self, gui, path: str, cfg: Config):
        _, _, doc = field_bounds(path)
        box = gui.add_checkbox(path.split(".")[-1], initial_value=bool(get_value(cfg, path)),
                               hint=f"{path}: {doc}" if doc else path)
        box.on_update(guarded(self.server, lambda e, p=path, b=box: self._on_param(p, b)))
        return box

    def _on_param(self, path: str, control) -> None:
        """A slider's or a checkbox's new value, as an edit of ``path``."""
        if self._syncing:
            return
        value = control.value
        default = get_value(Config(), path)
        if isinstance(default, bool):
            value = bool(value)
        elif isinstance(default, int):
            value = int(round(value))
        if value == get_value(self.session.config, path):
            return  # the value in force (also the echo of showing it again below): no edit, no replan
        try:
            self.session.set_param(path, value)
        except WorkbenchError:
            # Refused: nothing changed, so the box and the slider show the value in force again
            # (left alone, the page keeps the typed value and later sends its own clamped one).
            self._show(control, get_value(self.session.config, path))
            raise
        if path.startswith("pso."):
            self.pso.show_size()

    def _show(self, control, value) -> None:
        """Show ``value`` in a checkbox, or in a slider clamped to its range, without sending it as an edit."""
        self._syncing = True
        try:
            control.value = value if isinstance(value, bool) else min(max(value, control.min), control.max)
        finally:
            self._syncing = False

    def sync_sliders(self, cfg: Config) -> None:
        """Show ``cfg`` in the sliders and checkboxes without sending the values back as edits."""
        for path, control in {**self.sliders, **self.switches}.items():
            self._show(control, get_value(cfg, path))

    # --- layers ---------------------------------------------------------------------------
    def _on_field_choice(self, event) -> None:
        self.layers.set_field_choice(self.field_choice.value)
        self.field_legend.content = self._legend()

    def _legend(self) -> str:
        choice = self.layers.field_choice
        return colorbar_html(choice, field_vmax(choice, self.session.config.risk))

    # --- sim ------------------------------------------------------------------------------
    def _on_scenario(self, event) -> None:
        if event is not None and event.client is None:
            return
        # The value comes from the page: only what the dropdown offers may be opened.
        value = self.scenario.value
        if value not in self.scenario.options:
            raise WorkbenchError(f"not a listed scenario or map: {str(value)[:80]!r}")
        self.session.load_scenario(value)

    def _on_method(self, event) -> None:
        if event is not None and event.client is None:
            return
        self.session.set_method(self.method.value)

    def _on_replan(self, event) -> None:
        from workbench.sim.commands import Replan

        self.session.submit(Replan())

    # --- files ------------------------------------------------------------------------------
    def _on_export_config(self, event) -> None:
        text = to_toml(self.session.config)
        _client(self.server, event).send_file_download("workbench-config.toml", text.encode(), save_immediately=True)

    def _on_export_map(self, event) -> None:
        from workbench.core.maps.mapio import ros_map_zip_bytes

        grid = self.current_grid()
        _, frame = self.session.latest()
        # The start and goal in force travel with the map (keys that ROS tools ignore).
        endpoints = None if frame is None else {"start": frame.start_xy, "goal": frame.goal_xy}
        data = ros_map_zip_bytes(grid, "workbench-map", endpoints)
        _client(self.server, event).send_file_download("workbench-map.zip", data, save_immediately=True)

    def _on_upload_config(self, event) -> None:
        label, content = take_upload(self.upload_config, "uploaded config")
        try:
            text = content.decode("utf-8")
        except UnicodeDecodeError:
            raise WorkbenchError(f"{label}: not a text (TOML) file") from None
        data = parse_toml_text(text, label)  # raises: nothing changes
        if not data:
            # An empty file would reset every parameter to its default without a word.
            raise InputError(f"{label}: empty config (no section or key); nothing changed")
        cfg = config_from_dict(data)
        self.session.set_config(cfg)
        self.sync_sliders(cfg)
        _client(self.server, event).add_notification(
            "Config loaded", f"{label}: applied", color="green", auto_close_seconds=4.0
        )

    # --- per-frame ------------------------------------------------------------------------------
    def add_samples(self, samples) -> None:
        """(t_s, telemetry) pairs, oldest first (every published frame, drawn or not)."""
        for t_s, telemetry in samples:
            for hist in self.histories.values():
                hist.add(t_s, telemetry or {})

    def redraw_plots(self) -> None:
        for title, hist in self.histories.items():
            data = hist.arrays()
            if len(data[0]) >= 2:
                self.plots[title].data = data

    def update_readouts(self, frame) -> None:
        for handle, text in (
            (self.field_legend, self._legend()),  # Phi's scale follows the lambda sliders
            (self.metrics, metrics_markdown(frame)),
            (self.status, status_markdown(frame, self.session.playing, self.session.speed)),
        ):
            if handle.content != text:  # unchanged text: no message
                handle.content = text
        self.events.update(frame.events)


def _client(server, event):
    client = getattr(event, "client", None)
    if client is not None:
        return client
    clients = list(server.get_clients().values())
    if not clients:
        raise WorkbenchError("no browser connected")
    return clients[0]


class PsoTuner:
    """Runs PSO tuning in the background (the sim keeps running) and reports back.

    ``tune(config, progress, method, cancel)`` returns ``(tuned_config, best_j)`` and
    calls ``progress(done, total, best_j)`` as it goes (a stop raises
    ``tuning_worker.TuningCancelled`` with the best so far); the default runs
    :func:`workbench.ui.tuning_worker.tune_in_worker` in a worker process, with its
    evaluations on the Dask cluster at ``scheduler`` if one is given.
    """

    def __init__(self, tune=None, scheduler: str | None = None):
        self._tune = tune or functools.partial(_default_tune, scheduler=scheduler)
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def cancel(self) -> None:
        self._cancel.set()

    def start(self, cfg: Config, on_progress, on_done, method: str = "ipc") -> None:
        if self.running:
            raise WorkbenchError("PSO tuning is already running")
        self._cancel = threading.Event()
        cancel, tune = self._cancel, self._tune

        def run():
            try:
                tuned, best = tune(cfg, on_progress, method, cancel)
            except Exception as exc:  # noqa: BLE001  # shown in the page; the thread ends cleanly
                on_done(None, float("nan"), exc)
                return
            on_done(tuned, best, None)

        self._thread = threading.Thread(target=run, name="workbench-pso", daemon=True)
        self._thread.start()

    def join(self, timeout_s: float = 60.0) -> None:
        if self._thread is not None:
            self._thread.join(timeout_s)


def _default_tune(cfg: Config, progress, method: str, cancel: threading.Event, scheduler: str | None = None):
    from workbench.ui.tuning_worker import controller_for_method, tune_in_worker

    return tune_in_worker(cfg, controller_for_method(method), progress, cancel, scheduler=scheduler)
