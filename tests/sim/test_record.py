"""MCAP recordings: what a run writes is what read_recording gives back, every message
valid against its schema (Foxglove's protobuf schemas decoded strictly, the project's
JSON Schemas with jsonschema), every world change on /map."""

import json

import numpy as np
import pytest
from recorded_runs import record_run

from workbench.config import Config
from workbench.errors import InputError
from workbench.sim.commands import AddMover, PaintCells
from workbench.sim.episode import Episode
from workbench.sim.record import FOXGLOVE_SCHEMAS, JSON_SCHEMAS, read_recording, write_recording


@pytest.fixture(scope="module")
def intrusion(tmp_path_factory):
    return record_run(tmp_path_factory.mktemp("rec"), "unknown-intrusion")


def test_mcap_round_trip(intrusion):
    path, result, sc = intrusion
    rec = read_recording(path)
    assert set(rec.topics()) == (set(JSON_SCHEMAS) | set(FOXGLOVE_SCHEMAS)) - {"/scene/movers"}  # no movers here
    assert rec.metadata["method"] == "ipc" and rec.metadata["scenario"] == "unknown-intrusion"
    assert rec.metadata["metrics"]["success"] is True
    assert rec.metadata["start_xy"] == pytest.approx(sc.start_xy) and rec.metadata["goal_xy"] == pytest.approx(sc.goal_xy)
    pose = rec.poses()
    assert np.allclose(pose[:, 0], result.log["t"]) and np.allclose(pose[:, 1], result.log["x"])
    assert np.allclose(pose[:, 3], result.log["psi"], atol=1e-9)
    err = rec.array("/tracking_error", ("error_m",))[:, 0]
    assert np.allclose(err, result.log["error_m"], equal_nan=True)
    assert len(rec.references()) == len(result.references) >= 2  # the first plan and the local replan
    assert rec.events() == list(result.events)
    assert len(rec.plans()) == len(result.plans) >= 1
    assert np.allclose(rec.plans()[0][1], result.plans[0][1])
    gains = rec.array("/gains", ("k_y", "k_psi", "k_v"))
    assert np.isfinite(gains).all()


def test_the_intruding_obstacle_is_on_map(intrusion):
    path, result, sc = intrusion
    grids = read_recording(path).grids()
    t_world = next(e.t_s for e in result.events if e.kind == "world")
    assert [t for t, _ in grids] == [0.0, t_world]
    assert np.array_equal(grids[0][1].occupied, sc.grid.occupied)
    new = grids[1][1].occupied & ~grids[0][1].occupied
    x0, y0, x1, y1 = sc.events[0].rect_xyxy
    cx, cy = grids[1][1].cell_to_world(np.argwhere(new)[:, ::-1]).T
    assert new.sum() > 0 and cx.min() >= x0 - 0.1 and cx.max() <= x1 + 0.1 and cy.min() >= y0 - 0.1 and cy.max() <= y1 + 0.1


def test_every_message_is_valid_against_its_schema(intrusion, tmp_path):
    import jsonschema
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from mcap.reader import make_reader

    # A run with movers and page edits too, so every channel carries messages.
    ep = Episode("dynamic-crossing", "ipc", Config(), seed=0, display=False)
    ep.submit(PaintCells((10, 10), (20, 21)))
    ep.submit(AddMover((3.0, 2.0), (0.2, 0.0), 0.25))
    result = ep.run_to_end()
    assert len(result.world) == 2 and result.movers
    edited = tmp_path / "edited.mcap"
    write_recording(edited, result, ep.scenario, ep.config)

    classes = {}
    for path in (intrusion[0], edited):
        with open(path, "rb") as f:
            reader = make_reader(f)
            seen = set()
            for schema, channel, message in reader.iter_messages():
                seen.add(channel.topic)
                if channel.topic in FOXGLOVE_SCHEMAS:
                    assert (schema.encoding, channel.message_encoding) == ("protobuf", "protobuf")
                    assert schema.name == FOXGLOVE_SCHEMAS[channel.topic]
                    if schema.id not in classes:
                        fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
                        pool = descriptor_pool.DescriptorPool()
                        for fd in fds.file:
                            pool.Add(fd)
                        classes[schema.id] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
                    msg = classes[schema.id].FromString(message.data)
                    msg.DiscardUnknownFields()  # recursive: a field the schema does not declare would change the bytes
                    assert msg.IsInitialized() and msg.SerializeToString(deterministic=True) == message.data
                else:
                    assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
                    jsonschema.validate(json.loads(message.data), json.loads(schema.data))
            assert seen <= set(FOXGLOVE_SCHEMAS) | set(JSON_SCHEMAS)
        classes.clear()  # schema ids are per file
    assert "/scene/movers" in seen
    rec = read_recording(edited)
    assert [t for t, _ in rec.grids()] == [0.0, 0.0]  # the painted cells, applied before the first tick
    assert rec.grids()[1][1].occupied[10, 20:22].all()
    movers = rec.movers()
    assert len(movers) == len(result.movers) and movers[-1][1].shape == result.movers[-1][1].shape
    assert np.allclose(movers[-1][1], result.movers[-1][1])


def test_reading_a_missing_or_foreign_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_recording(tmp_path / "none.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    with pytest.raises(InputError, match="not a workbench MCAP"):
        read_recording(bad)


def test_the_episode_records_its_run_so_far_on_request(tmp_path):
    from workbench.sim.commands import SaveRecording

    ep = Episode("known-static", "ipc", Config(), seed=0, display=False)
    for _ in range(20):
        ep.tick()
    got = []
    ep.submit(PaintCells((10, 10), (20, 21)))
    ep.submit(SaveRecording(got.append))
    ep.tick()
    (tmp_path / "now.mcap").write_bytes(got[0])
    rec = read_recording(tmp_path / "now.mcap")
    grids = rec.grids()
    assert [t for t, _ in grids] == [0.0, pytest.approx(1.0)] and grids[1][1].occupied[10, 20:22].all()
    assert rec.poses()[-1, 0] == pytest.approx(1.0 - 0.02)  # the control periods so far
    assert rec.events()[-1] == ep.events[-1] and rec.events()[-1].text == "2 cells painted"
