"""Replay of a recorded run (``workbench run --record OUT.mcap``) with a time slider.

A recording is turned into the same :class:`~workbench.sim.commands.Frame` the live
episode publishes, so the scene layers draw a replay exactly like a live run::

    data = ReplayData.from_recording(read_recording("run.mcap"))
    frame = data.frame_at(12.5)          # pose, footprint, reference and errors at t = 12.5 s

While a replay is open the live frames are not drawn (the sim keeps running behind it).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.config import Config, parse_toml
from workbench.core.maps.fields import static_fields
from workbench.errors import InputError
from workbench.sim.commands import Frame, make_frame

_POSE_KEYS = ("t_s", "x_m", "y_m", "psi_rad", "v_mps")
_ERROR_KEYS = ("t_s", "error_m", "lateral_m", "e_y", "e_psi", "e_v")
_GAIN_KEYS = ("t_s", "k_y", "k_psi", "k_v", "V")


@dataclass(frozen=True, eq=False)
class ReplayData:
    grid: object
    fields: object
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

    @classmethod
    def from_recording(cls, rec) -> ReplayData:
        if "/map" not in rec.messages or "/pose" not in rec.messages:
            raise InputError("recording has no /map or /pose channel: not a workbench run")
        try:
            config = parse_toml(rec.metadata.get("config_toml", ""), source="recording config")
        except InputError:
            config = Config()  # an older or foreign config: draw with the defaults
        grid = rec.grid()
        m = rec.messages["/map"][0]
        refs = rec.references()
        pose = rec.array("/pose", _POSE_KEYS)
        if len(pose) == 0:
            raise InputError("recording has no poses")
        return cls(
            grid=grid,
            fields=static_fields(grid, config),
            config=config,
            start_xy=tuple(m.get("start_xy", (math.nan, math.nan))),
            goal_xy=tuple(m.get("goal_xy", (math.nan, math.nan))),
            pose=pose,
            errors=rec.array("/tracking_error", _ERROR_KEYS),
            gains=rec.array("/gains", _GAIN_KEYS),
            reference_times=np.array([t for t, _ in refs], float),
            references=tuple(np.asarray(a, float).reshape(-1, 6) for _, a in refs),
            events=tuple(rec.events()),
            metadata=dict(rec.metadata),
        )

    @property
    def duration_s(self) -> float:
        return float(self.pose[-1, 0])

    def _row(self, table: np.ndarray, t_s: float) -> np.ndarray | None:
        if len(table) == 0:
            return None
        i = int(np.searchsorted(table[:, 0], t_s, side="right")) - 1
        return table[max(i, 0)]

    def frame_at(self, t_s: float) -> Frame:
        """The recorded state at sim time ``t_s`` (the last sample at or before it)."""
        t_s = float(np.clip(t_s, self.pose[0, 0], self.pose[-1, 0]))
        _, x, y, psi, v = self._row(self.pose, t_s)
        k = int(np.searchsorted(self.reference_times, t_s, side="right")) - 1
        reference = self.references[k] if k >= 0 else None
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
        return make_frame(t_s=t_s, status=status, pose_xyp=(x, y, psi), robot=self.config.robot,
                          start_xy=self.start_xy, goal_xy=self.goal_xy, reference=reference, telemetry=telemetry,
                          metrics=self.metadata.get("metrics"), events=done, plan_count=k + 1)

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

    return ReplayData.from_recording(read_recording(path))


class ReplayControls:
    """The Replay folder: open a recording (a server-side path or an upload), scrub, close."""

    def __init__(self, server, layers, guard, panels=None):
        self.server = server
        self.layers = layers
        self.panels = panels
        self.data: ReplayData | None = None
        self.generation = 0  # +1 on every open and close, so the live pump knows to redraw
        gui = server.gui
        with gui.add_folder("Replay", expand_by_default=False):
            self.path = gui.add_text("Recording (.mcap)", initial_value="run.mcap")
            self.open = gui.add_button("Open path")
            self.upload = gui.add_upload_button("Upload recording", mime_type="*/*")
            self.time = gui.add_slider("Replay time (s)", 0.0, 1.0, 0.05, 0.0, disabled=True)
            self.info = gui.add_markdown("No recording open.")
            self.close = gui.add_button("Close replay", disabled=True)
        self.open.on_click(guard(lambda e: self.load(Path(self.path.value))))
        self.upload.on_upload(guard(self._on_upload))
        self.time.on_update(guard(lambda e: self.show(self.time.value)))
        self.close.on_click(guard(lambda e: self.stop()))

    @property
    def active(self) -> bool:
        return self.data is not None

    def _on_upload(self, event) -> None:
        upload = self.upload.value
        with tempfile.NamedTemporaryFile(suffix=".mcap") as f:
            f.write(upload.content)
            f.flush()
            self.load(Path(f.name), label=upload.name)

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
        frame = self.data.frame_at(t_s)
        with self.server.atomic():
            self.layers.draw(frame, self.data.grid, self.data.fields, self.data.config.risk, now_s=t_s)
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
        self.generation += 1
        self.time.disabled = True
        self.close.disabled = True
        self.info.content = "No recording open."
        self.layers.invalidate()  # the live run redraws everything on its next frame


def _replay_metrics(frame) -> str:
    from workbench.ui.panels import metrics_markdown

    return metrics_markdown(frame)


def attach_replay(server, session, layers, guard, panels=None) -> ReplayControls:
    return ReplayControls(server, layers, guard, panels)
