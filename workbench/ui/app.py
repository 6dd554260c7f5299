"""The browser workbench: a viser server, one session, and the frame pump between them.

    app = WorkbenchApp(session, host="127.0.0.1", port=8080, play_on_connect=True).start()
    print(app.url)          # the port actually bound (viser moves on if it is busy)
    ...
    app.stop()

The frame pump is one thread: at a steady ``PUBLISH_HZ`` it takes the session's newest
frame (dropping any it missed), draws it through :class:`~workbench.ui.layers.SceneLayers`,
and refreshes the plots and readouts at lower rates. The session publishes a frame per
control step (50 Hz sim time), so at speed x1 nearly every pump period has a new one.
Its own CPU time is measured (``pump.stats()``) so the UI's share of a core can be reported.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from workbench.ui.compare import ComparePanel
from workbench.ui.editing import attach_editing
from workbench.ui.layers import SceneLayers
from workbench.ui.notify import guarded, notify_error
from workbench.ui.panels import Panels, PsoTuner
from workbench.ui.replay import attach_replay
from workbench.ui.session import Session

# State updates sent to the browser per second (at most): comfortably above the 20 Hz
# target, well below the sim's 50 Hz control frames (the page shows the newest anyway).
PUBLISH_HZ = 30.0
PLOTS_HZ = 5.0
READOUT_HZ = 2.0
RASTER_HZ = 10.0
PANEL_PX = 420  # width of viser's "large" control panel plus its margin


def episode_grid(episode):
    """The episode's current occupancy grid (an immutable object it replaces on edits)."""
    for name in ("grid", "occupancy_grid"):
        grid = getattr(episode, name, None)
        if grid is not None:
            return grid() if callable(grid) else grid
    fields = episode_fields(episode)
    return None if fields is None else fields.grid


def episode_fields(episode):
    """The episode's current StaticFields, if it exposes them."""
    for name in ("fields", "static_fields"):
        fields = getattr(episode, name, None)
        if fields is not None:
            return fields() if callable(fields) else fields
    return None


def _default_maps_dir() -> Path:
    """./maps if the server runs in a project folder, else the checkout's own maps/."""
    here = Path("maps")
    if here.is_dir():
        return here
    from workbench.sim.scenario import SCENARIO_DIR

    return SCENARIO_DIR.parent


def top_down_camera(bounds_m, fov_rad: float = np.deg2rad(75.0), aspect: float = 1.6, usable_fraction: float = 0.66):
    """(position, look_at) of a camera straight above the map that shows all of it in
    the part of the page left of the control panel (``usable_fraction`` of the width)."""
    xmin, ymin, xmax, ymax = bounds_m
    w, h = xmax - xmin, ymax - ymin
    tan = np.tan(fov_rad / 2)
    margin = 1.08
    height = margin * max(h / (2 * tan), w / (2 * tan * aspect * usable_fraction))
    view_w = 2 * height * tan * aspect
    # Aim right of the map centre so the map sits in the middle of the free part.
    cx = (xmin + xmax) / 2 + (0.5 - usable_fraction / 2) * view_w
    cy = (ymin + ymax) / 2
    # A hair south of the centre: exactly overhead the orbit controls have no "up".
    return (cx, cy - 1e-3 * height, height), (cx, cy, 0.0)


def client_camera_fit(client) -> dict:
    """The aspect and usable width of a tab's canvas (defaults until the tab reports them)."""
    try:
        width, aspect = client.camera.image_width, client.camera.aspect
    except (AssertionError, ZeroDivisionError):
        return {}
    return {"aspect": aspect, "usable_fraction": float(np.clip(1.0 - PANEL_PX / max(width, 1), 0.3, 1.0))}


class FramePump:
    """Draws the newest frame ``PUBLISH_HZ`` times a second; never blocks the sim thread."""

    def __init__(self, app: WorkbenchApp):
        self.app = app
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.drawn = 0
        self.periods = 0  # pump periods run (a period without a new frame draws nothing)
        self.draw_errors = 0
        self.drawn_plan_count = -1  # plan_count of the newest plan sent to the browser
        self.plan_drawn_at = 0.0  # and when (time.monotonic())
        self._last_seq = -1
        self._cpu_s = 0.0
        self._started_wall = time.monotonic()
        self._window = []  # (wall, drawn, cpu) samples for rates

    def start(self) -> None:
        self._started_wall = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="workbench-pump", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def stats(self) -> dict:
        """Frames drawn per second and the pump thread's share of one core, since start."""
        wall = max(time.monotonic() - self._started_wall, 1e-9)
        return {"updates_per_s": self.drawn / wall, "periods_per_s": self.periods / wall,
                "ui_cpu_fraction": self._cpu_s / wall, "drawn": self.drawn}

    def reset_stats(self) -> None:
        self.drawn = 0
        self.periods = 0
        self._cpu_s = 0.0
        self._started_wall = time.monotonic()

    def _run(self) -> None:
        period = 1.0 / PUBLISH_HZ
        next_plots = next_readout = 0.0
        replay_generation = 0
        next_draw = time.monotonic()
        while not self._stop.is_set():
            c0 = time.thread_time()
            try:
                now = time.monotonic()
                seq, frame = self.app.session.latest()
                replaying = self.app.replay.active
                if self.app.replay.generation != replay_generation:
                    replay_generation = self.app.replay.generation
                    self._last_seq = -1  # a replay opened or closed: redraw the live run when it shows
                    self.app.layers.invalidate()
                if seq != self._last_seq and frame is not None and not replaying:
                    self._last_seq = seq
                    self.app.draw(frame, now)
                    self.drawn += 1
                    if frame.plan_count != self.drawn_plan_count:
                        self.drawn_plan_count = frame.plan_count
                        self.plan_drawn_at = time.monotonic()
                self.app.panels.add_samples(self.app.session.pop_samples())
                if now >= next_plots and not replaying:
                    self.app.panels.redraw_plots()
                    next_plots = now + 1.0 / PLOTS_HZ
                if now >= next_readout and frame is not None and not replaying:
                    self.app.panels.update_readouts(frame)
                    next_readout = now + 1.0 / READOUT_HZ
                for notice in self.app.session.pop_notices():
                    self.app.broadcast_notice(notice.title, notice.body, notice.error)
            except Exception as exc:  # noqa: BLE001  # a drawing bug must not stop the pump
                self.draw_errors += 1
                if self.draw_errors <= 5:
                    notify_error(self.app.server, None, exc)
            self._cpu_s += time.thread_time() - c0
            self.periods += 1
            # A steady rate (not "whenever a frame comes"): the sim publishes in bursts
            # when it catches up, and the page needs a smooth stream, not the bursts.
            next_draw = max(next_draw + period, time.monotonic() - period)
            self._stop.wait(max(next_draw - time.monotonic(), 0.0))


class RasterPump:
    """Sends the large images (grid, heatmap) from their own thread, so encoding a PNG
    never makes the frame pump miss a pose update. Polls at ``RASTER_HZ``; an unchanged
    map costs a version comparison."""

    def __init__(self, app: WorkbenchApp):
        self.app = app
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.cpu_s = 0.0
        self.errors = 0

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="workbench-rasters", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while not self._stop.is_set():
            c0 = time.thread_time()
            try:
                _, frame = self.app.session.latest()
                if frame is not None:
                    self.app.draw_rasters(frame, time.monotonic())
            except Exception as exc:  # noqa: BLE001
                self.errors += 1
                if self.errors <= 5:
                    notify_error(self.app.server, None, exc)
            self.cpu_s += time.thread_time() - c0
            self._stop.wait(1.0 / RASTER_HZ)


class WorkbenchApp:
    def __init__(self, session: Session, host: str = "127.0.0.1", port: int = 8080, maps_dir: Path | None = None, tuner=None,
                 play_on_connect: bool = False, recordings_dir: Path | None = None):
        self.session = session
        # Play once the first tab connects: a run that starts with the server would be
        # over (or far along) before anyone looks at it.
        self.play_on_connect = play_on_connect
        self.recordings_dir = recordings_dir
        self.host = host
        self.requested_port = port
        self.maps_dir = maps_dir if maps_dir is not None else _default_maps_dir()
        self.tuner = tuner if tuner is not None else PsoTuner()
        self.server = None
        self.pump = FramePump(self)
        self.rasters = RasterPump(self)
        self._camera_bounds = None

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}"

    def start(self) -> WorkbenchApp:
        import viser

        self.server = viser.ViserServer(host=self.host, port=self.requested_port, verbose=False)
        self.server.gui.configure_theme(control_width="large", show_share_button=False)
        # No HDRI environment map and no shadows: under software WebGL the map lighting
        # delayed the first drawn frame by ~10 s here; the top-down scene needs neither.
        self.server.scene.configure_environment_map(None)
        self.server.scene.configure_default_lights(True, cast_shadow=False)
        cfg = self.session.config
        self.layers = SceneLayers(self.server.scene, v_max_mps=cfg.robot.v_max_mps)
        self.panels = Panels(
            self.server, self.session, self.layers, self.maps_dir, self.current_grid, tuner=self.tuner
        )
        self.compare = ComparePanel(self.server, self.session, self.layers, self.panels, self.guard)
        self.editing = attach_editing(self.server, self.session, self.current_grid, self.guard)
        self.replay = attach_replay(self.server, self.session, self.layers, self.guard, self.panels, self.recordings_dir)
        self.server.on_client_connect(self._on_connect)
        self.session.start()
        self.pump.start()
        self.rasters.start()
        return self

    def stop(self) -> None:
        self.pump.stop()
        self.rasters.stop()
        self.session.close()
        if self.server is not None:
            self.server.stop()

    def guard(self, fn):
        return guarded(self.server, fn)

    def current_grid(self):
        return episode_grid(self.session.episode)

    def draw(self, frame, now_s: float) -> None:
        """The per-frame vector layers (the frame pump); rasters go in draw_rasters."""
        if self.replay.active:
            return  # the replay owns the scene while it is open
        with self.server.atomic():
            # Compare mode: the shared layers once, then each method's in its colour.
            self.layers.draw_vectors(self.compare.shared(frame))
            self.compare.draw(frame, now_s)

    def draw_rasters(self, frame, now_s: float) -> None:
        """Grid image, 3D mesh and risk heatmap (the raster pump; only when changed)."""
        if self.replay.active:
            return
        episode = self.session.episode
        self.layers.draw_rasters(frame, lambda: episode_grid(episode), episode_fields(episode),
                                 self.session.config.risk, now_s)
        if self.layers.map_bounds is not None and self.layers.map_bounds != self._camera_bounds:
            self._place_camera()

    def broadcast_notice(self, title: str, body: str, error: bool = True) -> None:
        for client in self.server.get_clients().values():
            client.add_notification(title, body, color="red" if error else "blue", auto_close_seconds=8.0)

    def _place_camera(self) -> None:
        """Top-down on the map drawn last: for new tabs, "reset view", and open tabs."""
        bounds = self.layers.map_bounds
        if bounds is None:
            return
        self._camera_bounds = bounds
        position, look_at = top_down_camera(bounds)
        self.server.initial_camera.position = position
        self.server.initial_camera.look_at = look_at
        self.server.initial_camera.far = 10.0 * position[2] + 100.0
        for client in self.server.get_clients().values():
            self._aim(client)

    def _on_connect(self, client) -> None:
        if self.play_on_connect:
            self.play_on_connect = False  # the first tab only: later tabs join the run as it is
            self.session.play()
        self._aim(client)
        fitted = []

        @client.camera.on_update
        def _(camera) -> None:
            # The first camera report tells the canvas size: fit the map to it once.
            if not fitted and self.layers.map_bounds is not None:
                fitted.append(True)
                self._aim(client)

    def _aim(self, client) -> None:
        if self.layers.map_bounds is None:
            return
        position, look_at = top_down_camera(self.layers.map_bounds, **client_camera_fit(client))
        client.camera.position = position
        client.camera.look_at = look_at
