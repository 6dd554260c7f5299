"""Every file reader, fuzzed: each input works or gets a one-line WorkbenchError, in
bounded time (hypothesis' deadline) and memory (tracemalloc's peak, numpy included).

The inputs start from valid files and break them where readers are weakest: values of
the wrong type or absurd size (1e300, inf, NaN, strings, tables), headers that promise
huge rasters, truncation and flipped bytes.
"""

from __future__ import annotations

import io
import json
import math
import tracemalloc

import pytest
from fuzz_inputs import png_claiming, toml_text
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

# Every reader imported up front: a first import (scipy, Pillow) must not count against
# the first example's deadline.
import workbench.core.control.references
import workbench.core.maps.mapio
import workbench.sim.record
import workbench.sim.scenario
import workbench.ui.replay  # noqa: F401
from workbench.errors import WorkbenchError

PEAK_BYTES = 300 * 2**20
# The deadline bounds one input's time with room for a machine shared by many jobs.
FUZZ = settings(max_examples=40, deadline=20_000, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                         HealthCheck.too_slow])

TRICKY = st.one_of(
    st.sampled_from([0, -1, 1, 2**63, -(2**63), 1e300, -1e300, math.inf, -math.inf, math.nan, 1e-300, 0.5,
                     "fine", "", "0.1", True, False, [], [0], [1e300, 1e300], [math.inf, 0, 1, 1], [[0, 0, 1, 1]],
                     {}, {"a": 1}, [[]], "x" * 300]),
    st.integers(), st.floats(), st.text(max_size=20),
    st.lists(st.floats(allow_nan=True), max_size=5),
)


def check(read) -> str:
    """Run one reader; the outcome's name ('ok' or the error's class). Anything but a
    WorkbenchError with a one-line message fails the test, and so does a memory peak."""
    tracemalloc.start()
    try:
        read()
        outcome = "ok"
    except WorkbenchError as exc:
        text = str(exc)
        assert text and "\n" not in text, f"not a one-line message: {text!r}"
        outcome = type(exc).__name__
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < PEAK_BYTES, f"peak memory {peak / 2**20:.0f} MB"
    return outcome


def mutate(data: bytes, edits) -> bytes:
    """Byte flips, truncation and insertions at the drawn places."""
    out = bytearray(data)
    for kind, where, byte in edits:
        if not out:
            break
        i = where % len(out)
        if kind == "flip":
            out[i] ^= byte or 1
        elif kind == "cut":
            del out[i:]
        else:
            out[i:i] = bytes([byte]) * (1 + byte % 7)
    return bytes(out)


EDITS = st.lists(st.tuples(st.sampled_from(["flip", "cut", "insert"]), st.integers(0, 2**20), st.integers(0, 255)),
                 max_size=6)


def with_leaf(tables: dict, path: tuple, value) -> dict:
    """A deep copy of ``tables`` with the leaf at ``path`` set (created if missing)."""
    out = json.loads(json.dumps(tables))
    node = out
    for key in path[:-1]:
        if not isinstance(node.get(key), dict):
            node[key] = {}
        node = node[key]
    node[path[-1]] = value
    return out


# --- scenario ---------------------------------------------------------------------------

HALL = {"name": "t", "time_limit_s": 20.0,
        "map": {"size_m": [6.0, 4.0], "resolution_m": 0.1, "rectangles": [[2.5, 0.2, 3.0, 1.5]]},
        "start": {"xy": [1.0, 2.0], "heading_rad": 0.0}, "goal": {"xy": [5.0, 2.0]},
        "movers": [{"xy": [4.0, 3.0], "velocity_xy": [0.0, 0.5]}]}
SCENARIO_LEAVES = [("name",), ("time_limit_s",), ("map", "size_m"), ("map", "resolution_m"), ("map", "border_m"),
                   ("map", "rectangles"), ("map", "file"), ("map", "generator"), ("map", "density"),
                   ("start", "xy"), ("start", "heading_rad"), ("goal", "xy"), ("movers",), ("events",),
                   ("random_movers",), ("random_movers", "count"), ("random_movers", "speed_range_mps"),
                   ("time_limt_s",), ("start", "headng_rad"), ("description",)]


@FUZZ
@given(leaves=st.lists(st.tuples(st.sampled_from(SCENARIO_LEAVES), TRICKY), min_size=1, max_size=3))
def test_scenario_files(tmp_path, leaves):
    from workbench.sim.scenario import load_scenario

    tables = HALL
    for path, value in leaves:
        tables = with_leaf(tables, path, value)
    p = tmp_path / "s.toml"
    p.write_text(toml_text(tables))
    check(lambda: load_scenario(p))


@FUZZ
@given(mover=st.dictionaries(st.sampled_from(["xy", "velocity_xy", "radius_m", "waypoints", "speed_mps", "vel"]),
                             TRICKY, max_size=4),
       event=st.dictionaries(st.sampled_from(["kind", "t_s", "robot_within_m", "rect", "mover"]), TRICKY, max_size=4))
def test_scenario_movers_and_events(tmp_path, mover, event):
    from workbench.sim.scenario import load_scenario

    p = tmp_path / "s.toml"
    p.write_text(toml_text(dict(HALL, movers=[mover], events=[event])))
    check(lambda: load_scenario(p))


# --- config -----------------------------------------------------------------------------

CONFIG_LEAVES = [("risk", "lambda1"), ("global_planner", "max_nodes"), ("global_planner", "time_budget_s"),
                 ("robot", "length_m"), ("sim", "time_limit_s"), ("sim", "seed"), ("disturbance", "adhesion_regions"),
                 ("pso", "particles"), ("risk", "lamda1"), ("nosuch", "x"), ("risk",), ("tracker", "k_y")]


@FUZZ
@given(leaves=st.lists(st.tuples(st.sampled_from(CONFIG_LEAVES), TRICKY), min_size=1, max_size=3), edits=EDITS)
def test_config_files(tmp_path, leaves, edits):
    from workbench.config import load_config

    tables: dict = {}
    for path, value in leaves:
        tables = with_leaf(tables, path, value)
    p = tmp_path / "c.toml"
    p.write_bytes(mutate(toml_text(tables).encode(), edits))
    check(lambda: load_config(p))


@pytest.mark.parametrize("opening, closing", [("[", "]"), ("{a=", "}")])
def test_deeply_nested_toml_is_one_line_error(tmp_path, opening, closing):
    from workbench.config import load_config

    p = tmp_path / "deep.toml"
    p.write_text("a = " + opening * 5000 + closing * 5000 + "\n")
    assert check(lambda: load_config(p)) == "InputError"


# --- maps: YAML, PGM, PNG, MovingAI ------------------------------------------------------

def pgm_bytes(width, height, maxval, body: bytes, magic=b"P5") -> bytes:
    return magic + f"\n{width} {height}\n{maxval}\n".encode() + body


MAP_YAML = {"image": "m.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}


@FUZZ
@given(field=st.sampled_from(sorted(MAP_YAML) + ["mode"]), value=TRICKY, edits=EDITS)
def test_map_yaml(tmp_path, field, value, edits):
    import yaml

    from workbench.core.maps.mapio import load_map

    (tmp_path / "m.pgm").write_bytes(pgm_bytes(8, 6, 255, bytes(48)))
    doc = dict(MAP_YAML)
    doc[field] = value if not (isinstance(value, float) and math.isnan(value)) else ".nan"
    p = tmp_path / "m.yaml"
    p.write_bytes(mutate(yaml.safe_dump(doc).encode(), edits))
    check(lambda: load_map(p))


@FUZZ
@given(width=st.one_of(st.integers(-5, 40), st.sampled_from([10**5, 2**31, 10**12])),
       height=st.one_of(st.integers(-5, 40), st.sampled_from([10**5, 2**31])),
       maxval=st.sampled_from([0, 1, 255, 256, 65535, 65536, -1]), body=st.binary(max_size=3000),
       magic=st.sampled_from([b"P5", b"P2", b"P6", b""]), edits=EDITS)
def test_pgm_images(tmp_path, width, height, maxval, body, magic, edits):
    from workbench.core.maps.mapio import load_map

    (tmp_path / "m.pgm").write_bytes(mutate(pgm_bytes(width, height, maxval, body, magic), edits))
    p = tmp_path / "m.yaml"
    p.write_text(json.dumps(MAP_YAML))  # JSON is YAML
    check(lambda: load_map(p))


@FUZZ
@given(width=st.sampled_from([1, 4, 100, 12_000, 2**20, 2**31 - 1]), height=st.sampled_from([1, 4, 12_000, 2**20]),
       edits=EDITS)
def test_png_images(tmp_path, width, height, edits):
    from workbench.core.maps.mapio import load_map

    (tmp_path / "m.png").write_bytes(mutate(png_claiming(width, height), edits))
    p = tmp_path / "m.yaml"
    p.write_text(json.dumps(dict(MAP_YAML, image="m.png")))
    check(lambda: load_map(p))


@FUZZ
@given(height=st.one_of(st.integers(-2, 12), st.sampled_from(["x", "1e9", str(2**40)])),
       width=st.one_of(st.integers(-2, 12), st.sampled_from(["y", str(10**7)])),
       rows=st.lists(st.text(alphabet="@.TOWGS x\t", max_size=14), max_size=14), edits=EDITS,
       resolution=st.sampled_from([0.1, 1e-9, 1e6, 1000.0]))
def test_movingai_maps(tmp_path, height, width, rows, edits, resolution):
    from workbench.core.maps.mapio import load_map

    text = f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n"
    p = tmp_path / "m.map"
    p.write_bytes(mutate(text.encode(), edits))
    check(lambda: load_map(p, resolution_m=resolution))


# --- reference CSV ------------------------------------------------------------------------

@FUZZ
@given(header=st.sampled_from(["t,x,y,psi,v,kappa", "t,x,y,psi,v", "kappa,v,psi,y,x,t,extra", ""]),
       rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=True), st.sampled_from([1e300, -1e300, "a", ""])),
                              min_size=0, max_size=7), max_size=12), edits=EDITS)
def test_reference_csv(tmp_path, header, rows, edits):
    from workbench.core.control.references import load_reference_csv

    text = header + "\n" + "\n".join(",".join(str(v) for v in row) for row in rows) + "\n"
    p = tmp_path / "r.csv"
    p.write_bytes(mutate(text.encode(), edits))
    check(lambda: load_reference_csv(p))


def test_reference_rows_are_capped(tmp_path, monkeypatch):
    from workbench.core.control.references import load_reference_csv

    p = tmp_path / "r.csv"
    p.write_text("t,x,y,psi,v,kappa\n" + "".join(f"{i * 0.1},{i * 0.05},0,0,0.5,0\n" for i in range(200)))
    assert len(load_reference_csv(p).t_s) == 200
    monkeypatch.setenv("WORKBENCH_MAX_REFERENCE_POINTS", "100")
    with pytest.raises(WorkbenchError, match="more than 100 reference points .*WORKBENCH_MAX_REFERENCE_POINTS"):
        load_reference_csv(p)


# --- MCAP recordings ------------------------------------------------------------------------

def mcap_bytes(messages: dict, metadata: dict) -> bytes:
    from mcap.writer import Writer

    buf = io.BytesIO()
    w = Writer(buf)
    w.start()
    schema = w.register_schema("s", "jsonschema", b"{}")
    for i, (topic, msgs) in enumerate(messages.items()):
        channel = w.register_channel(topic, "json", schema)
        for k, m in enumerate(msgs):
            w.add_message(channel, log_time=k, publish_time=k, data=json.dumps(m).encode(), sequence=i)
    w.add_metadata("run", metadata)
    w.finish()
    return buf.getvalue()


GOOD_MAP = {"width": 4, "height": 4, "resolution_m": 0.5, "origin_xy": [0, 0], "occupied_b64": "AAA=",
            "start_xy": [0.5, 0.5], "goal_xy": [1.5, 1.5]}
GOOD_POSE = {"t_s": 0.0, "x_m": 0.5, "y_m": 0.5, "psi_rad": 0.0, "v_mps": 0.0}


@FUZZ
@given(map_field=st.sampled_from(sorted(GOOD_MAP)), map_value=TRICKY, pose_field=st.sampled_from(sorted(GOOD_POSE)),
       pose_value=TRICKY, metrics=st.sampled_from(['{"success": true}', "{", "[]", "1e999"]), edits=EDITS)
def test_mcap_recordings(tmp_path, map_field, map_value, pose_field, pose_value, metrics, edits):
    from workbench.ui.replay import load_replay

    def finite(v):  # JSON cannot carry NaN or inf
        return v if not isinstance(v, float) or math.isfinite(v) else 1e308

    messages = {"/map": [dict(GOOD_MAP, **{map_field: finite(map_value)})],
                "/pose": [GOOD_POSE, {**GOOD_POSE, "t_s": 1.0, pose_field: finite(pose_value)}]}
    p = tmp_path / "r.mcap"
    p.write_bytes(mutate(mcap_bytes(messages, {"metrics": metrics, "config_toml": "[risk]\nlambda1 = 2.0\n"}), edits))
    check(lambda: load_replay(p))


# --- every reader: what is not a regular file, or too big ------------------------------------

READERS = {
    "scenario": (".toml", lambda p: __import__("workbench.sim.scenario", fromlist=["x"]).load_scenario(p)),
    "config": (".toml", lambda p: __import__("workbench.config", fromlist=["x"]).load_config(p)),
    "map yaml": (".yaml", lambda p: __import__("workbench.core.maps.mapio", fromlist=["x"]).load_map(p)),
    "movingai": (".map", lambda p: __import__("workbench.core.maps.mapio", fromlist=["x"]).load_map(p)),
    "reference": (".csv", lambda p: __import__("workbench.core.control.references", fromlist=["x"]).load_reference_csv(p)),
    "recording": (".mcap", lambda p: __import__("workbench.sim.record", fromlist=["x"]).read_recording(p)),
}


@pytest.mark.parametrize("reader", sorted(READERS))
def test_devices_pipes_and_huge_files_are_refused_before_reading(tmp_path, monkeypatch, reader):
    import os

    suffix, read = READERS[reader]
    zero = tmp_path / f"zero{suffix}"
    zero.symlink_to("/dev/zero")
    with pytest.raises(WorkbenchError, match="not a regular file"):
        read(zero)
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)
    with pytest.raises(WorkbenchError, match="not a regular file"):
        read(fifo)  # would block forever if it were opened
    big = tmp_path / f"big{suffix}"
    with big.open("wb") as f:
        f.truncate(3 * 2**20)  # sparse: 3 MB that take no disk
    monkeypatch.setenv("WORKBENCH_MAX_FILE_MB", "2")
    with pytest.raises(WorkbenchError, match=r"3.0 MB, over the limit of 2 MB .*WORKBENCH_MAX_FILE_MB"):
        read(big)


def test_an_image_that_names_a_device_is_refused(tmp_path):
    from workbench.core.maps.mapio import load_map

    p = tmp_path / "m.yaml"
    p.write_text(json.dumps(dict(MAP_YAML, image="/dev/zero")))
    with pytest.raises(WorkbenchError, match="/dev/zero: not a regular file"):
        load_map(p)


def test_a_recorded_map_of_absurdly_fine_cells_is_refused(tmp_path):
    # Found by test_mcap_recordings: 4 x 4 cells of 5e-14 m made the fields' kernels
    # (sized in metres) span billions of cells. A real recording whose /map (a
    # foxglove.Grid) claims such cells.
    import dataclasses
    from types import SimpleNamespace

    import numpy as np
    from recorded_runs import record_run

    from workbench.config import Config
    from workbench.sim.record import write_recording
    from workbench.ui.replay import load_replay

    _, result, scenario = record_run(tmp_path, "known-static", "dwa-fixed")
    fine = SimpleNamespace(occupied=np.zeros((4, 4), bool), width=4, resolution_m=5.25e-14, origin_xy=(0.0, 0.0))
    p = tmp_path / "r.mcap"
    write_recording(p, dataclasses.replace(result, world=((0.0, fine),)), scenario, Config())
    with pytest.raises(WorkbenchError, match="finer than 0.001 m"):
        load_replay(p)
