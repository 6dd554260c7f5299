"""MCAP round trip: what a run writes is what read_recording gives back."""

import json

import numpy as np
import pytest

from workbench.config import Config
from workbench.errors import InputError
from workbench.sim.episode import Episode
from workbench.sim.record import SCHEMAS, read_recording, write_recording
from workbench.sim.scenario import load_scenario


def test_mcap_round_trip(tmp_path):
    sc = load_scenario("unknown-intrusion")
    result = Episode(sc, "ipc", Config(), seed=0, display=False).run_to_end()
    path = tmp_path / "run.mcap"
    write_recording(path, result, sc, Config())
    rec = read_recording(path)
    assert set(rec.topics()) == set(SCHEMAS)
    assert rec.metadata["method"] == "ipc" and rec.metadata["scenario"] == "unknown-intrusion"
    assert rec.metadata["metrics"]["success"] is True
    pose = rec.array("/pose", ("t_s", "x_m", "y_m"))
    assert np.allclose(pose[:, 0], result.log["t"]) and np.allclose(pose[:, 1], result.log["x"])
    err = rec.array("/tracking_error", ("error_m",))[:, 0]
    assert np.allclose(err, result.log["error_m"], equal_nan=True)
    assert len(rec.references()) == len(result.references) >= 2  # the first plan and the local replan
    assert [e[1] for e in rec.events()] == [e[1] for e in result.events]
    assert np.array_equal(rec.grid().occupied, sc.grid.occupied)
    gains = rec.array("/gains", ("k_y", "k_psi", "k_v"))
    assert np.isfinite(gains).all()


def test_schemas_are_json_schema_and_messages_json(tmp_path):
    from mcap.reader import make_reader

    sc = load_scenario("known-static")
    result = Episode(sc, "ipc", Config(), seed=0, display=False).run_to_end()
    path = tmp_path / "run.mcap"
    write_recording(path, result, sc, Config())
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        for s in summary.schemas.values():
            assert json.loads(s.data)["type"] == "object"


def test_reading_a_missing_or_foreign_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_recording(tmp_path / "none.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    with pytest.raises(InputError, match="not a workbench MCAP"):
        read_recording(bad)
