"""Recording a closed-loop run to MCAP, and reading it back (the browser's replay).

Written with the ``foxglove-sdk`` in Foxglove's well-known schemas wherever one fits
(protobuf), so Foxglove's 3D panel shows a run with no set-up; what has no such schema
is a project channel of JSON messages with a JSON Schema each::

    write_recording("run.mcap", result, scenario, config)   # after Episode.run_to_end()
    rec = read_recording("run.mcap")
    rec.metadata["method"], rec.topics()
    rec.poses()                      # (N, 4) t, x, y, psi of /pose
    rec.grids()                      # [(t_s, OccupancyGrid)]: the map at the start and after every change

Channels (log time = sim time in ns; frame "map", the robot's frame "base_link"):
  /map               foxglove.Grid         occupancy (0 free, 100 occupied) at t = 0 and after every world
                                           change (scripted obstacles, painted or erased cells)
  /tf                foxglove.FrameTransform  map -> base_link, every control period (50 Hz)
  /pose              foxglove.PoseInFrame  the true pose, every control period
  /sensed_pose       foxglove.PoseInFrame  what the controller got (noise, latency)
  /scene/footprint   foxglove.SceneUpdate  the robot's rectangle in base_link (once; it follows /tf)
  /scene/markers     foxglove.SceneUpdate  start and goal
  /scene/path        foxglove.SceneUpdate  the global plan's waypoints, whenever a new plan came
  /scene/reference   foxglove.SceneUpdate  every reference handed to the tracker, as a line
  /scene/movers      foxglove.SceneUpdate  one cylinder per mover (velocity in its metadata), every control period
  /events            foxglove.Log          the run's event stream (name = kind, message = text)
  /velocity          workbench.Velocity    v and w of the true state
  /command           workbench.Command     the command sent to the robot, and whether the collision monitor held it
  /tracking_error    workbench.TrackingError  distance and lateral offset to the reference, the tracker's e_y, e_psi, e_v
  /gains             workbench.Gains       the tracker's k_y, k_psi, k_v and the Lyapunov value V (eq. 7)
  /reference         workbench.Reference   every reference's samples (t, x, y, psi, v, kappa): what the replay tracks
Metadata record "run": scenario, method, seed, start_xy and goal_xy (JSON), the config as TOML, the metrics.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.core.events import Event, event_level
from workbench.errors import InputError
from workbench.fileio import read_input_bytes, write_bytes_atomic

OCCUPIED_VALUE = 100  # a foxglove.Grid cell of an occupied map cell (ROS OccupancyGrid's convention)
_LEVELS = {"info": "Info", "warning": "Warning", "error": "Error"}
_COLORS = {"path": (0.45, 0.55, 0.85, 1.0), "reference": (0.1, 0.6, 0.2, 1.0), "footprint": (0.85, 0.2, 0.2, 1.0),
           "mover": (0.9, 0.5, 0.1, 0.8), "start": (0.1, 0.6, 0.2, 1.0), "goal": (0.9, 0.6, 0.0, 1.0)}


def _nullable(props) -> dict:
    return {p: {"type": ["number", "null"]} for p in props}


def _record(title: str, props: dict) -> dict:
    """A strict JSON Schema of one project message: these keys, each required, nothing else."""
    return {"title": title, "type": "object", "properties": props, "required": sorted(props),
            "additionalProperties": False}


_TIME = {"t_s": {"type": "number", "description": "sim time in seconds"}}
# The project channels: what no Foxglove schema holds.
JSON_SCHEMAS: dict[str, dict] = {
    "/velocity": _record("workbench.Velocity", {**_TIME, **_nullable(["v_mps", "w_radps"])}),
    "/command": _record("workbench.Command", {**_TIME, **_nullable(["v_mps", "w_radps"]), "held": {"type": "boolean"}}),
    "/tracking_error": _record("workbench.TrackingError", {
        **_TIME, **_nullable(["error_m", "lateral_m", "clearance_m", "e_y", "e_psi", "e_v"])}),
    "/gains": _record("workbench.Gains", {**_TIME, **_nullable(["k_y", "k_psi", "k_v", "V"])}),
    "/reference": _record("workbench.Reference", {
        **_TIME, "columns": {"type": "array", "items": {"type": "string"}},
        "samples": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}}),
}
# The Foxglove channels and their well-known schema names.
FOXGLOVE_SCHEMAS: dict[str, str] = {
    "/map": "foxglove.Grid", "/tf": "foxglove.FrameTransform", "/pose": "foxglove.PoseInFrame",
    "/sensed_pose": "foxglove.PoseInFrame", "/scene/footprint": "foxglove.SceneUpdate",
    "/scene/markers": "foxglove.SceneUpdate", "/scene/path": "foxglove.SceneUpdate",
    "/scene/reference": "foxglove.SceneUpdate", "/scene/movers": "foxglove.SceneUpdate", "/events": "foxglove.Log",
}
REFERENCE_COLUMNS = ["t_s", "x_m", "y_m", "psi_rad", "v_mps", "kappa_1pm"]


def _ns(t_s: float) -> int:
    return max(int(round(float(t_s) * 1e9)), 0)


def _clean(value):
    """JSON-safe: NaN/inf become null, numpy scalars plain numbers."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class _Messages:
    """Foxglove message builders (foxglove-sdk's protobuf types) for the channels above."""

    def __init__(self):
        from foxglove import messages as fm

        self.fm = fm

    def stamp(self, t_s: float):
        ns = _ns(t_s)
        return self.fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    def pose(self, x: float, y: float, psi: float, z: float = 0.0):
        return self.fm.Pose(position=self.fm.Vector3(x=float(x), y=float(y), z=z), orientation=self.yaw(psi))

    def yaw(self, psi: float):
        return self.fm.Quaternion(x=0.0, y=0.0, z=math.sin(psi / 2), w=math.cos(psi / 2))

    def color(self, name: str):
        r, g, b, a = _COLORS[name]
        return self.fm.Color(r=r, g=g, b=b, a=a)

    def grid(self, t_s: float, grid):
        fm = self.fm
        occ = np.ascontiguousarray(grid.occupied, dtype=np.uint8) * OCCUPIED_VALUE  # row 0 = smallest y, as Grid's
        return fm.Grid(timestamp=self.stamp(t_s), frame_id="map", pose=self.pose(*grid.origin_xy, 0.0),
                       column_count=grid.width, cell_size=fm.Vector2(x=grid.resolution_m, y=grid.resolution_m),
                       row_stride=grid.width, cell_stride=1,
                       fields=[fm.PackedElementField(name="occupancy", offset=0,
                                                     type=fm.PackedElementFieldNumericType.Uint8)],
                       data=occ.tobytes())

    def pose_in_frame(self, t_s: float, x: float, y: float, psi: float):
        return self.fm.PoseInFrame(timestamp=self.stamp(t_s), frame_id="map", pose=self.pose(x, y, psi))

    def transform(self, t_s: float, x: float, y: float, psi: float):
        fm = self.fm
        return fm.FrameTransform(timestamp=self.stamp(t_s), parent_frame_id="map", child_frame_id="base_link",
                                 translation=fm.Vector3(x=float(x), y=float(y), z=0.0), rotation=self.yaw(psi))

    def entity(self, t_s: float, entity_id: str, frame_id: str = "map", metadata=(), **primitives):
        fm = self.fm
        return fm.SceneEntity(timestamp=self.stamp(t_s), frame_id=frame_id, id=entity_id,
                              frame_locked=frame_id != "map",
                              metadata=[fm.KeyValuePair(key=k, value=v) for k, v in metadata], **primitives)

    def line(self, xy: np.ndarray, color: str, kind: str = "LineStrip", z: float = 0.05, thickness: float = 0.04):
        fm = self.fm
        return fm.LinePrimitive(type=getattr(fm.LinePrimitiveLineType, kind), pose=self.pose(0.0, 0.0, 0.0),
                                thickness=thickness, scale_invariant=False,
                                points=[fm.Point3(x=float(x), y=float(y), z=z) for x, y in xy], color=self.color(color))

    def update(self, *entities):
        return self.fm.SceneUpdate(entities=list(entities))

    def log(self, ev: Event):
        fm = self.fm
        return fm.Log(timestamp=self.stamp(ev.t_s), level=getattr(fm.LogLevel, _LEVELS[event_level(ev)]),
                      message=ev.text, name=ev.kind, file="", line=0)


def _messages(result, scenario, config):
    """(t_s, order, topic, message) of the whole run; a message is a foxglove type or a JSON dict."""
    mk = _Messages()
    fm = mk.fm
    out: list[tuple[float, int, str, object]] = []
    world = result.world or ((0.0, scenario.grid),)
    for t, grid in world:
        out.append((t, 0, "/map", mk.grid(t, grid)))
    hl, hw = 0.5 * config.robot.length_m, 0.5 * config.robot.width_m
    outline = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    out.append((0.0, 0, "/scene/footprint", mk.update(mk.entity(0.0, "footprint", "base_link",
                                                                lines=[mk.line(outline, "footprint", "LineLoop")]))))
    spheres = [mk.entity(0.0, name, spheres=[fm.SpherePrimitive(pose=mk.pose(*xy, 0.0, z=0.1),
                                                                size=fm.Vector3(x=0.3, y=0.3, z=0.3), color=mk.color(name))])
               for name, xy in (("start", scenario.start_xy), ("goal", scenario.goal_xy))]
    out.append((0.0, 0, "/scene/markers", mk.update(*spheres)))
    for t, xy in result.plans:
        out.append((t, 1, "/scene/path", mk.update(mk.entity(t, "path", lines=[mk.line(xy, "path")]))))
    for t, arr in result.references:
        out.append((t, 1, "/reference", {"columns": REFERENCE_COLUMNS, "samples": np.round(arr, 5).tolist()}))
        out.append((t, 1, "/scene/reference", mk.update(mk.entity(t, "reference", lines=[mk.line(arr[:, 1:3], "reference")]))))
    L = result.log
    tel = {k: L.get(f"tel_{k}") for k in ("e_y", "e_psi", "e_v", "k_y", "k_psi", "k_v", "V")}

    def tel_at(keys, i):
        return {k: (tel[k][i] if tel[k] is not None else None) for k in keys}

    for i, t in enumerate(L.get("t", [])):
        t = float(t)
        x, y, psi = float(L["x"][i]), float(L["y"][i]), float(L["psi"][i])
        out += [
            (t, 2, "/tf", mk.transform(t, x, y, psi)),
            (t, 2, "/pose", mk.pose_in_frame(t, x, y, psi)),
            (t, 2, "/sensed_pose", mk.pose_in_frame(t, L["sx"][i], L["sy"][i], L["spsi"][i])),
            (t, 2, "/velocity", {"v_mps": L["v"][i], "w_radps": L["w"][i]}),
            (t, 2, "/command", {"v_mps": L["cmd_v"][i], "w_radps": L["cmd_w"][i], "held": bool(L["stopped"][i] > 0)}),
            (t, 2, "/tracking_error", {"error_m": L["error_m"][i], "lateral_m": L["lateral_m"][i],
                                       "clearance_m": L["clearance_m"][i], **tel_at(("e_y", "e_psi", "e_v"), i)}),
            (t, 2, "/gains", tel_at(("k_y", "k_psi", "k_v", "V"), i)),
        ]
    for t, movers in result.movers:
        out.append((t, 2, "/scene/movers", mk.update(*(
            mk.entity(t, f"mover/{k}", metadata=(("vx_mps", repr(float(vx))), ("vy_mps", repr(float(vy)))),
                      cylinders=[fm.CylinderPrimitive(pose=mk.pose(x, y, 0.0, z=0.25),
                                                      size=fm.Vector3(x=2 * r, y=2 * r, z=0.5), bottom_scale=1.0,
                                                      top_scale=1.0, color=mk.color("mover"))])
            for k, (x, y, vx, vy, r) in enumerate(movers)))))
    for ev in result.events:
        out.append((float(ev.t_s), 3, "/events", mk.log(Event(*ev))))
    out.sort(key=lambda item: (item[0], item[1]))  # MCAP messages go in log-time order
    return out


def recording_bytes(result, scenario, config) -> bytes:
    """The MCAP file of an EpisodeResult as bytes."""
    import foxglove
    from foxglove import channels as fc

    from workbench.config import to_toml

    ctx = foxglove.Context()  # this recording's own channels, not the process-wide ones
    buf = io.BytesIO()
    writer = foxglove.open_mcap(buf, context=ctx)
    chans = {topic: getattr(fc, f"{name.split('.')[1]}Channel")(topic, context=ctx)
             for topic, name in FOXGLOVE_SCHEMAS.items()}
    for topic, schema in JSON_SCHEMAS.items():
        chans[topic] = foxglove.Channel(topic, message_encoding="json", context=ctx, schema=foxglove.Schema(
            name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode()))
    for t, _, topic, msg in _messages(result, scenario, config):
        if isinstance(msg, dict):
            msg = json.dumps(_clean({"t_s": float(t), **msg})).encode()
        chans[topic].log(msg, log_time=_ns(t))
    writer.write_metadata("run", {
        "scenario": str(scenario.name), "source": str(scenario.source), "method": result.method,
        "seed": str(result.seed), "start_xy": json.dumps(list(map(float, scenario.start_xy))),
        "goal_xy": json.dumps(list(map(float, scenario.goal_xy))), "config_toml": to_toml(config),
        "metrics": json.dumps(_clean(result.summary()))})
    writer.close()
    return buf.getvalue()


def write_recording(path, result, scenario, config) -> None:
    """Write the run to ``path`` atomically (no half-written file on failure)."""
    write_bytes_atomic(Path(path), recording_bytes(result, scenario, config))


def _yaw(q) -> float:
    return 2.0 * math.atan2(q.z, q.w)


@dataclass(frozen=True, eq=False)
class Recording:
    metadata: dict
    # topic -> [(t_s, message)] in time order: a JSON dict or a decoded Foxglove protobuf message
    messages: dict = field(default_factory=dict)

    def topics(self) -> list[str]:
        return sorted(self.messages)

    def array(self, topic: str, keys) -> np.ndarray:
        """(N, len(keys)) floats of a JSON channel (null -> NaN)."""
        rows = [m for _, m in self.messages.get(topic, [])]
        return np.array([[np.nan if m.get(k) is None else float(m[k]) for k in keys] for m in rows],
                        float).reshape(-1, len(keys))

    def poses(self, topic: str = "/pose") -> np.ndarray:
        """(N, 4) t, x, y, psi of a PoseInFrame channel."""
        rows = [(t, m.pose.position.x, m.pose.position.y, _yaw(m.pose.orientation)) for t, m in self.messages.get(topic, [])]
        return np.array(rows, float).reshape(-1, 4)

    def grids(self) -> list[tuple[float, object]]:
        """Every /map message as (t_s, OccupancyGrid)."""
        from workbench.core.maps.grid import OccupancyGrid

        out = []
        for t, m in self.messages.get("/map", []):
            h = len(m.data) // m.row_stride
            occ = np.frombuffer(m.data, np.uint8).reshape(h, m.row_stride)[:, :: m.cell_stride] >= OCCUPIED_VALUE // 2
            out.append((t, OccupancyGrid(occ.copy(), m.cell_size.x, (m.pose.position.x, m.pose.position.y))))
        return out

    def references(self) -> list[tuple[float, np.ndarray]]:
        return [(t, np.asarray(m["samples"], float)) for t, m in self.messages.get("/reference", [])]

    def plans(self) -> list[tuple[float, np.ndarray]]:
        """The global plan's waypoints (t_s, (N, 2)) from /scene/path."""
        return [(t, np.array([(p.x, p.y) for p in m.entities[0].lines[0].points], float).reshape(-1, 2))
                for t, m in self.messages.get("/scene/path", [])]

    def movers(self) -> list[tuple[float, np.ndarray]]:
        """(t_s, (K, 5) x, y, vx, vy, radius) of /scene/movers."""
        out = []
        for t, m in self.messages.get("/scene/movers", []):
            rows = []
            for e in m.entities:
                meta = {kv.key: float(kv.value) for kv in e.metadata}
                c = e.cylinders[0]
                rows.append((c.pose.position.x, c.pose.position.y, meta["vx_mps"], meta["vy_mps"], c.size.x / 2))
            out.append((t, np.array(rows, float).reshape(-1, 5)))
        return out

    def events(self) -> list[Event]:
        return [Event(t, m.name, m.message) for t, m in self.messages.get("/events", [])]


def read_recording(path) -> Recording:
    """Every message and the run metadata of an MCAP file written by :func:`write_recording`."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    path = Path(path)
    messages: dict[str, list] = {}
    metadata: dict = {}
    # From memory, not from the file: the reader sizes its reads by the records' length
    # fields, and a file object allocates the whole asked length first (a flipped byte
    # asked for 400 MB); BytesIO hands back only what is there. The size limit bounds it.
    data = read_input_bytes(path, "recording")
    protobuf = DecoderFactory()
    with io.BytesIO(data) as f:
        try:
            reader = make_reader(f)
            # File order (the reader's log-time merge costs more than reading); sorted per topic below.
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if channel.message_encoding == "json":
                    msg = json.loads(message.data)
                else:
                    decode = protobuf.decoder_for(channel.message_encoding, schema)
                    if decode is None:
                        raise ValueError(f"{channel.topic}: no decoder for {channel.message_encoding}")
                    msg = decode(message.data)
                messages.setdefault(channel.topic, []).append((message.log_time / 1e9, msg))
            for md in reader.iter_metadata():
                if md.name == "run":
                    metadata = dict(md.metadata)
            for rows in messages.values():
                rows.sort(key=lambda row: row[0])  # stable: messages of one time keep their written order
            if "metrics" in metadata:
                metadata["metrics"] = json.loads(metadata["metrics"])
            for key in ("start_xy", "goal_xy"):
                if key in metadata:
                    metadata[key] = tuple(json.loads(metadata[key]))
        except Exception as exc:  # noqa: BLE001  # a corrupt or foreign file
            # Only the kind of failure: the reader's message may quote the file's bytes, and
            # the page shows this text.
            raise InputError(f"{path.name}: not a workbench MCAP recording ({type(exc).__name__})") from None
    return Recording(metadata=metadata, messages=messages)
