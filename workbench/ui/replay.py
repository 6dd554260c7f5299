"""Replay of a recorded run (``workbench run --record OUT.mcap``) with a time slider.

A recording is turned into the same :class:`~workbench.sim.commands.Frame` the live
episode publishes, so the scene layers draw a replay exactly like a live run::

    data = ReplayData.from_recording(read_recording("run.mcap"))
    frame = data.frame_at(12.5)          # pose, footprint, plan, reference, movers and errors at t = 12.5 s
    data.grid_at(12.5)                   # the map then: scripted obstacles and edits recorded on /map
    data.trail_at(12.5)                  # the robot's way so far, drawn as its trail

While a replay is open the live frames are not drawn (the sim keeps running behind it).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.config import Config, parse_toml
from workbench.core.maps.fields import Mover, static_fields
from workbench.errors import InputError, WorkbenchError
from workbench.sim.commands import Frame, make_frame
from workbench.ui.layers import Z_ROBOT, polyline_segments
from workbench.ui.uploads import take_upload

Z_TRAIL = Z_ROBOT - 0.005  # under the robot's outline, over the paths

_ERROR_KEYS = ("t_s", "error_m", "lateral_m", "e_y", "e_psi", "e_v")
_GAIN_KEYS = ("t_s", "k_y", "k_psi", "k_v", "V")
# The trail keeps one recorded pose in this many (50 Hz control periods: 10 points a second).
TRAIL_STRIDE = 5


def _at(times: np.ndarray, t_s: float) -> int:
    """Index of the last entry at or before ``t_s`` (-1 before the first)."""
    return int(np.searchsorted(times, t_s, side="right")) - 1


@dataclass(frozen=True, eq=False)
class ReplayData:
    config: Config
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    pose: np.ndarray  # (N, 5) t, x, y, psi, v
    errors: np.ndarray  # (N, 6)
    gains: np.ndarray  # (N, 5)
    reference_times: np.ndarray  # (R,)
    references: tuple  # R arrays (M, 6)
    events: tuple
    metadata: dict
    map_times: np.ndarray  # (G,) the map at the start and after every world change ...
    grids: tuple  # ... G OccupancyGrids
    plan_times: np.ndarray  # (P,)
    plans: tuple  # P arrays (N, 2): the global plan's waypoints
    mover_times: np.ndarray  # (K,)
    movers: tuple  # K arrays (k, 5) x, y, vx, vy, radius
    _fields: dict = field(default_factory=dict)  # map index -> StaticFields, computed when first shown

    @classmethod
    def from_recording(cls, rec) -> ReplayData:
        if "/map" not in rec.messages or "/pose" not in rec.messages:
            raise InputError("recording has no /map or /pose channel: not a workbench run")
        try:
            config = parse_toml(rec.metadata.get("config_toml", ""), source="recording config")
        except InputError:
            config = Config()  # an older or foreign config: draw with the defaults
        poses = rec.poses()
        if len(poses) == 0:
            raise InputError("recording has no poses")
        velocity = rec.array("/velocity", ("t_s", "v_mps"))
        v = velocity[:, 1] if len(velocity) == len(poses) else np.full(len(poses), np.nan)
        refs, grids, plans, movers = rec.references(), rec.grids(), rec.plans(), rec.movers()
        nan2 = (math.nan, math.nan)
        return cls(
            config=config,
            start_xy=tuple(rec.metadata.get("start_xy", nan2)),
            goal_xy=tuple(rec.metadata.get("goal_xy", nan2)),
            pose=np.column_stack([poses, v]),
            errors=rec.array("/tracking_error", _ERROR_KEYS),
            gains=rec.array("/gains", _GAIN_KEYS),
            reference_times=np.array([t for t, _ in refs], float),
            references=tuple(np.asarray(a, float).reshape(-1, 6) for _, a in refs),
            events=tuple(rec.events()),
            metadata=dict(rec.metadata),
            map_times=np.array([t for t, _ in grids], float),
            grids=tuple(g for _, g in grids),
            plan_times=np.array([t for t, _ in plans], float),
            plans=tuple(a for _, a in plans),
            mover_times=np.array([t for t, _ in movers], float),
            movers=tuple(a for _, a in movers),
        )

    @property
    def duration_s(self) -> float:
        return float(self.pose[-1, 0])

    @property
    def grid(self):
        """The map at the start."""
        return self.grids[0]

    @property
    def fields(self):
        return self.fields_at(0.0)

    def grid_at(self, t_s: float):
        """The recorded map in force at ``t_s`` (scripted obstacles and edits included)."""
        return self.grids[max(_at(self.map_times, t_s), 0)]

    def fields_at(self, t_s: float):
        i = max(_at(self.map_times, t_s), 0)
        if i not in self._fields:
            self._fields[i] = static_fields(self.grids[i], self.config)
        return self._fields[i]

    def trail_at(self, t_s: float) -> np.ndarray:
        """(N, 2) the robot's path from the start to ``t_s`` (every TRAIL_STRIDE-th pose, and the one at t_s)."""
        i = max(_at(self.pose[:, 0], t_s), 0)
        return np.vstack([self.pose[:i:TRAIL_STRIDE, 1:3], self.pose[i, 1:3]])

    def _row(self, table: np.ndarray, t_s: float) -> np.ndarray | None:
        if len(table) == 0:
            return None
        return table[max(_at(table[:, 0], t_s), 0)]

    def frame_at(self, t_s: float) -> Frame:
        """The recorded state at sim time ``t_s`` (the last sample at or before it)."""
        t_s = float(np.clip(t_s, self.pose[0, 0], self.pose[-1, 0]))
        _, x, y, psi, v = self._row(self.pose, t_s)
        k = _at(self.reference_times, t_s)
        reference = self.references[k] if k >= 0 else None
        p = _at(self.plan_times, t_s)
        m = _at(self.mover_times, t_s)
        movers = [Mover((a[0], a[1]), (a[2], a[3]), a[4]) for a in self.movers[m]] if m >= 0 else []
        telemetry = {"v": v}
        for table, keys in ((self.errors, _ERROR_KEYS), (self.gains, _GAIN_KEYS)):
            row = self._row(table, t_s)
            if row is not None:
                telemetry.update({key: float(val) for key, val in zip(keys[1:], row[1:])})
        # At the last sample every event counts (the goal may be logged after the last pose).
        horizon = t_s if t_s < self.duration_s else math.inf
        done = [e for e in self.events if e[0] <= horizon]
        status = "replay"
        if done and done[-1][1] in ("goal", "collision"):
            status = "goal" if done[-1][1] == "goal" else "collided"
        version = max(_at(self.map_times, t_s), 0)  # a new map index: the layers send the new image
        return make_frame(t_s=t_s, status=status, pose_xyp=(x, y, psi), robot=self.config.robot,
                          start_xy=self.start_xy, goal_xy=self.goal_xy, grid_version=version, field_version=version,
                          raw_path_xy=self.plans[p] if p >= 0 else None, reference=reference, movers=movers,
                          risk=self.config.risk, telemetry=telemetry, metrics=self.metadata.get("metrics"),
                          events=done, plan_count=k + 1)

    def plot_window(self, t_s: float, keys: tuple[str, ...], window_s: float = 30.0) -> tuple[np.ndarray, ...]:
        """(t, series...) of the recorded telemetry over [t - window, t] for the live plots."""
        cols = {}
        for table, names in ((self.errors, _ERROR_KEYS), (self.gains, _GAIN_KEYS)):
            for i, name in enumerate(names[1:], start=1):
                cols[name] = table[:, i] if len(table) else np.zeros(0)
        base = self.errors if len(self.errors) else self.gains
        t = base[:, 0] if len(base) else np.zeros(0)
        keep = (t >= t_s - window_s) & (t <= t_s)
        n = len(t)
        return (t[keep],) + tuple(
            (cols[k][keep] if k in cols and len(cols[k]) == n else np.full(keep.sum(), np.nan)) for k in keys
        )


def load_replay(path) -> ReplayData:
    from workbench.sim.record import read_recording

    rec = read_recording(path)
    try:
        return ReplayData.from_recording(rec)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError):
        # A valid MCAP file whose messages are not a workbench run's.
        raise InputError(f"{Path(path).name}: not a workbench run (unexpected message contents)") from None


def recording_names(folder: Path | None) -> tuple[str, ...]:
    """The ``.mcap`` files directly in ``folder`` (regular files only), sorted."""
    if folder is None or not folder.is_dir():
        return ()
    return tuple(sorted(p.name for p in folder.iterdir() if p.suffix.lower() == ".mcap" and p.is_file()))


def recording_path(folder: Path | None, name: str) -> Path:
    """The file of recording ``name`` in ``folder``; InputError for anything else.

    ``name`` comes from the page and is not trusted: it must be one of the names the
    folder lists now (no separators, no ``..``, no link leading out of the folder), so the
    page can open recordings and nothing else on the server."""
    if folder is None:
        raise InputError("no recordings folder: start the server with `workbench serve --recordings DIR`")
    if not isinstance(name, str) or name not in recording_names(folder):
        raise InputError(f"no recording {str(name)[:80]!r} in the recordings folder")
    path = (folder / name).resolve()
    if path.parent != folder.resolve():
        raise InputError(f"recording {name!r} leads out of the recordings folder")
    return path


class ReplayControls:
    """The Replay folder: open a recording (from the recordings folder or an upload), scrub, close."""

    def __init__(self, server, session, layers, guard, panels=None, recordings_dir: Path | None = None):
        self.server = server
        self.session = session
        self.layers = layers
        self.panels = panels
        self.recordings_dir = recordings_dir
        self.data: ReplayData | None = None
        self.trail = None  # the robot's trail up to the replay time (only while a replay is open)
        self.generation = 0  # +1 on every open and close, so the live pump knows to redraw
        gui = server.gui
        names = recording_names(recordings_dir)
        with gui.add_folder("Replay", expand_by_default=False):
            if recordings_dir is None:
                gui.add_markdown("Upload a recording, or start the server with `--recordings DIR` to list its files.")
            self.choice = gui.add_dropdown("Recording", names or ("(none)",), disabled=not names)
            self.open = gui.add_button("Open recording", disabled=recordings_dir is None)
            self.upload = gui.add_upload_button("Upload recording", mime_type="*/*")
            self.time = gui.add_slider("Replay time (s)", 0.0, 1.0, 0.05, 0.0, disabled=True)
            self.info = gui.add_markdown("No recording open.")
            self.close = gui.add_button("Close replay", disabled=True)
            self.save = gui.add_button("Download this run (MCAP)")
        self.open.on_click(guard(lambda e: self.open_named(self.choice.value)))
        self.upload.on_upload(guard(self._on_upload))
        self.time.on_update(guard(lambda e: self.show(self.time.value)))
        self.close.on_click(guard(lambda e: self.stop()))
        self.save.on_click(guard(self._on_save))

    @property
    def active(self) -> bool:
        return self.data is not None

    def open_named(self, name: str) -> None:
        """Open recording ``name`` of the recordings folder (the list is read again first, so
        files recorded since the page opened show up)."""
        names = recording_names(self.recordings_dir)
        self.choice.options = names or ("(none)",)
        self.choice.disabled = not names
        self.load(recording_path(self.recordings_dir, name))

    def _on_save(self, event) -> None:
        """The live run so far (edits, world changes, movers, plans, events) as a recording to download."""
        from workbench.sim.commands import SaveRecording

        client = event.client if event is not None and event.client is not None else None
        if client is None:
            raise WorkbenchError("no browser to send the recording to")
        self.session.submit(SaveRecording(
            lambda data: client.send_file_download("workbench-run.mcap", data, save_immediately=True)))

    def _on_upload(self, event) -> None:
        label, content = take_upload(self.upload, "uploaded recording")
        with tempfile.NamedTemporaryFile(suffix=".mcap") as f:
            f.write(content)
            del content
            f.flush()
            self.load(Path(f.name), label=label)

    def load(self, path: Path, label: str | None = None) -> None:
        data = load_replay(path)  # raises InputError on a bad file: nothing changes
        self.data = data
        self.generation += 1
        self.time.max = max(data.duration_s, 0.05)
        self.time.disabled = False
        self.close.disabled = False
        md = data.metadata
        self.info.content = (
            f"**{label or path.name}**: {md.get('scenario', '?')} / {md.get('method', '?')}, "
            f"seed {md.get('seed', '?')}, {data.duration_s:.1f} s, {len(data.references)} references"
        )
        self.time.value = 0.0
        self.show(0.0)

    def show(self, t_s: float) -> None:
        if self.data is None:
            return
        data = self.data
        frame = data.frame_at(t_s)
        with self.server.atomic():
            self.layers.draw(frame, data.grid_at(t_s), data.fields_at(t_s), data.config.risk, now_s=t_s)
            self.trail = self.server.scene.add_line_segments(
                "/replay/trail", polyline_segments(data.trail_at(t_s), Z_TRAIL), colors=(0.95, 0.45, 0.1),
                thickness=0.04)
        if self.panels is not None:
            from workbench.ui.panels import PLOT_SERIES

            for title, keys in PLOT_SERIES.items():
                series = self.data.plot_window(t_s, keys)
                if len(series[0]) >= 2:
                    self.panels.plots[title].data = series
            self.panels.metrics.content = _replay_metrics(frame)
            self.panels.events.update(frame.events)

    def stop(self) -> None:
        self.data = None
        if self.trail is not None:
            self.trail.remove()
            self.trail = None
        self.generation += 1
        self.time.disabled = True
        self.close.disabled = True
        self.info.content = "No recording open."
        self.layers.invalidate()  # the live run redraws everything on its next frame


def _replay_metrics(frame) -> str:
    from workbench.ui.panels import metrics_markdown

    return metrics_markdown(frame)


def attach_replay(server, session, layers, guard, panels=None, recordings_dir: Path | None = None) -> ReplayControls:
    return ReplayControls(server, session, layers, guard, panels, recordings_dir)
