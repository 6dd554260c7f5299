"""Recording a closed-loop run to MCAP, and reading it back (the browser's replay).

One channel per signal, JSON messages with a JSON Schema each (``jsonschema`` schema
encoding, ``json`` message encoding), so Foxglove and the ROS 2 tools open the file::

    write_recording("run.mcap", result, scenario, config)   # after Episode.run_to_end()
    rec = read_recording("run.mcap")
    rec.metadata["method"], rec.topics()
    rec.array("/pose", ("t_s", "x_m", "y_m", "psi_rad"))     # (N, 4)

Channels (log time = sim time in ns):
  /map             the scenario grid at t = 0 (bit-packed, base64) with start and goal
  /pose            true pose and body velocities, every control period (50 Hz)
  /sensed_pose     what the controller got (noise, latency)
  /command         the command sent to the robot, and whether the collision monitor held it
  /tracking_error  distance and lateral offset to the reference, and the tracker's e_y, e_psi, e_v
  /gains           the tracker's gains k_y, k_psi, k_v and the Lyapunov value V (eq. 7)
  /reference       every reference handed to the tracker, as (t, x, y, psi, v, kappa) rows
  /events          trigger, replan_start, replan_end, recovery, collision, goal, world changes
Metadata record "run": scenario, method, seed, the config as TOML and the metrics.
"""

from __future__ import annotations

import base64
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.core.events import Event
from workbench.errors import InputError
from workbench.fileio import write_bytes_atomic


def _num(props: list[str]) -> dict:
    return {p: {"type": "number"} for p in props}


_TIME = {"t_s": {"type": "number", "description": "sim time in seconds"}}

SCHEMAS: dict[str, dict] = {
    "/map": {"title": "workbench.Map", "type": "object", "properties": {
        **_TIME, "width": {"type": "integer"}, "height": {"type": "integer"}, "resolution_m": {"type": "number"},
        "origin_xy": {"type": "array", "items": {"type": "number"}},
        "occupied_b64": {"type": "string", "description": "np.packbits of occupied[iy, ix], row 0 = smallest y"},
        "start_xy": {"type": "array", "items": {"type": "number"}}, "goal_xy": {"type": "array", "items": {"type": "number"}}}},
    "/pose": {"title": "workbench.Pose", "type": "object",
              "properties": {**_TIME, **_num(["x_m", "y_m", "psi_rad", "v_mps", "w_radps"])}},
    "/sensed_pose": {"title": "workbench.SensedPose", "type": "object",
                     "properties": {**_TIME, **_num(["x_m", "y_m", "psi_rad"])}},
    "/command": {"title": "workbench.Command", "type": "object",
                 "properties": {**_TIME, **_num(["v_mps", "w_radps"]), "held": {"type": "boolean"}}},
    "/tracking_error": {"title": "workbench.TrackingError", "type": "object",
                        "properties": {**_TIME, **_num(["error_m", "lateral_m", "clearance_m", "e_y", "e_psi", "e_v"])}},
    "/gains": {"title": "workbench.Gains", "type": "object", "properties": {**_TIME, **_num(["k_y", "k_psi", "k_v", "V"])}},
    "/reference": {"title": "workbench.Reference", "type": "object", "properties": {
        **_TIME, "columns": {"type": "array", "items": {"type": "string"}},
        "samples": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}}},
    "/events": {"title": "workbench.Event", "type": "object",
                "properties": {**_TIME, "kind": {"type": "string"}, "detail": {"type": "string"}}},
}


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


def recording_bytes(result, scenario, config) -> bytes:
    """The MCAP file of an EpisodeResult as bytes."""
    from mcap.writer import Writer

    from workbench.config import to_toml

    buf = io.BytesIO()
    w = Writer(buf)
    w.start(profile="", library="workbench")
    channels = {}
    for topic, schema in SCHEMAS.items():
        sid = w.register_schema(name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode())
        channels[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
    seq = dict.fromkeys(SCHEMAS, 0)

    def put(topic: str, t_s: float, msg: dict) -> None:
        data = json.dumps(_clean({"t_s": float(t_s), **msg})).encode()
        w.add_message(channels[topic], log_time=_ns(t_s), data=data, publish_time=_ns(t_s), sequence=seq[topic])
        seq[topic] += 1

    # Messages go in log-time order: collect them, sort, write.
    queue: list[tuple[float, int, str, dict]] = []
    g = scenario.grid
    queue.append((0.0, 0, "/map", {"width": g.width, "height": g.height, "resolution_m": g.resolution_m,
                                   "origin_xy": list(g.origin_xy),
                                   "occupied_b64": base64.b64encode(np.packbits(g.occupied.ravel())).decode(),
                                   "start_xy": list(scenario.start_xy), "goal_xy": list(scenario.goal_xy)}))
    for t, arr in result.references:
        queue.append((t, 1, "/reference", {"columns": ["t_s", "x_m", "y_m", "psi_rad", "v_mps", "kappa_1pm"],
                                           "samples": np.round(arr, 5).tolist()}))
    L = result.log
    tel = {k: L.get(f"tel_{k}") for k in ("e_y", "e_psi", "e_v", "k_y", "k_psi", "k_v", "V")}
    for i, t in enumerate(L.get("t", [])):
        put_rows = [
            ("/pose", {"x_m": L["x"][i], "y_m": L["y"][i], "psi_rad": L["psi"][i], "v_mps": L["v"][i], "w_radps": L["w"][i]}),
            ("/sensed_pose", {"x_m": L["sx"][i], "y_m": L["sy"][i], "psi_rad": L["spsi"][i]}),
            ("/command", {"v_mps": L["cmd_v"][i], "w_radps": L["cmd_w"][i], "held": bool(L["stopped"][i])}),
            ("/tracking_error", {"error_m": L["error_m"][i], "lateral_m": L["lateral_m"][i], "clearance_m": L["clearance_m"][i],
                                 **{k: (tel[k][i] if tel[k] is not None else None) for k in ("e_y", "e_psi", "e_v")}}),
            ("/gains", {k: (tel[k][i] if tel[k] is not None else None) for k in ("k_y", "k_psi", "k_v", "V")}),
        ]
        for topic, msg in put_rows:
            queue.append((float(t), 2, topic, msg))
    for t, kind, detail in result.events:
        queue.append((float(t), 3, "/events", {"kind": kind, "detail": detail}))
    queue.sort(key=lambda item: (item[0], item[1]))
    for t, _, topic, msg in queue:
        put(topic, t, msg)
    w.add_metadata("run", {"scenario": str(scenario.name), "source": str(scenario.source), "method": result.method,
                           "seed": str(result.seed), "config_toml": to_toml(config),
                           "metrics": json.dumps(_clean(result.summary()))})
    w.finish()
    return buf.getvalue()


def write_recording(path, result, scenario, config) -> None:
    """Write the run to ``path`` atomically (no half-written file on failure)."""
    write_bytes_atomic(Path(path), recording_bytes(result, scenario, config))


@dataclass(frozen=True, eq=False)
class Recording:
    metadata: dict
    messages: dict = field(default_factory=dict)  # topic -> list of message dicts, in time order

    def topics(self) -> list[str]:
        return sorted(self.messages)

    def array(self, topic: str, keys) -> np.ndarray:
        """(N, len(keys)) floats of one channel (null -> NaN)."""
        rows = self.messages.get(topic, [])
        return np.array([[np.nan if m.get(k) is None else float(m[k]) for k in keys] for m in rows], float).reshape(-1, len(keys))

    def references(self) -> list[tuple[float, np.ndarray]]:
        return [(m["t_s"], np.asarray(m["samples"], float)) for m in self.messages.get("/reference", [])]

    def events(self) -> list[Event]:
        return [Event(m["t_s"], m["kind"], m["detail"]) for m in self.messages.get("/events", [])]

    def grid(self):
        """The /map message as an OccupancyGrid."""
        from workbench.core.maps.grid import OccupancyGrid

        m = self.messages["/map"][0]
        bits = np.unpackbits(np.frombuffer(base64.b64decode(m["occupied_b64"]), np.uint8))[: m["width"] * m["height"]]
        return OccupancyGrid(bits.reshape(m["height"], m["width"]).astype(bool), m["resolution_m"], tuple(m["origin_xy"]))


def read_recording(path) -> Recording:
    """Every message and the run metadata of an MCAP file written by :func:`write_recording`."""
    from mcap.reader import make_reader

    path = Path(path)
    try:
        f = path.open("rb")
    except FileNotFoundError:
        raise InputError(f"recording not found: {path}") from None
    messages: dict[str, list] = {}
    metadata: dict = {}
    try:
        with f:
            reader = make_reader(f)
            for _, channel, message in reader.iter_messages(log_time_order=True):
                messages.setdefault(channel.topic, []).append(json.loads(message.data))
            for md in reader.iter_metadata():
                if md.name == "run":
                    metadata = dict(md.metadata)
    except Exception as exc:  # noqa: BLE001  # a corrupt or foreign file
        raise InputError(f"{path}: not a workbench MCAP recording ({exc})") from None
    if "metrics" in metadata:
        metadata["metrics"] = json.loads(metadata["metrics"])
    return Recording(metadata=metadata, messages=messages)
