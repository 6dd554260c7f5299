"""Replay: a recorded run becomes the frames the scene layers draw. Headless."""

from __future__ import annotations

import numpy as np
import pytest
from recorded_runs import record_run

from workbench.errors import InputError


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return record_run(tmp_path_factory.mktemp("rec"), "known-static")


@pytest.fixture(scope="module")
def intrusion(tmp_path_factory):
    return record_run(tmp_path_factory.mktemp("rec"), "unknown-intrusion")


def _intruder_cells(scenario, grid):
    """The cells inside the scripted obstacle's rectangle (unknown-intrusion's intruder)."""
    from workbench.sim.scenario import rect_cells

    return rect_cells(grid, scenario.events[0].rect_xyxy)


def test_the_replay_shows_the_intruding_obstacle_from_when_it_appeared(intrusion):
    from workbench.ui.replay import load_replay

    path, result, scenario = intrusion
    data = load_replay(path)
    t_world = next(e.t_s for e in result.events if e.kind == "world")
    rows, cols = _intruder_cells(scenario, data.grid)
    assert not data.grid_at(t_world - 0.5).occupied[rows, cols].any()
    assert data.grid_at(t_world + 0.5).occupied[rows, cols].all()
    assert data.fields_at(t_world + 0.5).inflated[rows, cols].all()  # the fields are the new map's
    before, after = data.frame_at(t_world - 0.5), data.frame_at(t_world + 0.5)
    assert after.grid_version > before.grid_version  # so the layers send the new map image
    assert len(after.raw_path_xy) >= 2  # the plan is recorded too
    trail = data.trail_at(t_world + 0.5)
    assert np.allclose(trail[0], scenario.start_xy, atol=0.05) and np.allclose(trail[-1], after.pose_xyp[:2])


def test_replayed_movers_are_drawn_where_they_were(tmp_path):
    from workbench.ui.replay import load_replay

    path, result, _ = record_run(tmp_path, "dynamic-crossing")
    data = load_replay(path)
    t_spawn = next(e.t_s for e in result.events if e.kind == "world")
    assert len(data.frame_at(t_spawn - 0.5).movers_xy) == 0
    t, movers = result.movers[len(result.movers) // 2]
    frame = data.frame_at(t)
    assert np.allclose(frame.movers_xy, movers[:, :2]) and np.allclose(frame.movers_radius_m, movers[:, 4])
    assert frame.mover_predictions_xy.shape[0] == len(movers)  # predicted from the recorded velocity


def test_frames_follow_the_recorded_poses(recording):
    from workbench.ui.replay import load_replay

    path, result, scenario = recording
    data = load_replay(path)
    assert data.grid.shape == scenario.grid.shape
    assert (data.grid.occupied == scenario.grid.occupied).all()
    assert data.duration_s == pytest.approx(result.log["t"][-1])
    mid = result.log["t"][len(result.log["t"]) // 2]
    frame = data.frame_at(mid)
    i = int(np.searchsorted(result.log["t"], mid))
    assert frame.pose_xyp[:2] == pytest.approx((result.log["x"][i], result.log["y"][i]), abs=1e-6)
    assert frame.footprint_xy.shape == (4, 2)
    assert len(frame.reference) > 1 and frame.reference.shape[1] == 6
    assert np.isfinite(frame.telemetry["e_y"])
    assert result.success and data.frame_at(1e9).status == "goal"
    assert data.frame_at(0.0).status == "replay"


def test_plot_window_is_the_last_30_s(recording):
    from workbench.ui.replay import load_replay

    data = load_replay(recording[0])
    t, e_y, v = data.plot_window(data.duration_s, ("e_y", "V"))
    assert len(t) == len(e_y) == len(v) > 10
    assert t[-1] - t[0] <= 30.0 + 1e-9


def test_scene_draws_a_replay_frame(recording):
    viser = pytest.importorskip("viser")
    from workbench.ui.layers import SceneLayers
    from workbench.ui.replay import load_replay

    data = load_replay(recording[0])
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        layers = SceneLayers(server.scene)
        layers.draw(data.frame_at(2.0), data.grid, data.fields, data.config.risk, now_s=0.0)
        assert layers.images_sent == 1 and "/trajectory/spline" in layers._handles
    finally:
        server.stop()


def test_a_bad_file_is_refused(tmp_path):
    from workbench.ui.replay import load_replay

    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file")
    with pytest.raises(InputError):
        load_replay(bad)
    with pytest.raises(InputError):
        load_replay(tmp_path / "missing.mcap")


def test_replay_controls_take_over_the_scene_and_give_it_back(recording):
    pytest.importorskip("viser")
    from fake_episode import FakeEpisode

    from workbench.ui.app import WorkbenchApp
    from workbench.ui.session import Session

    app = WorkbenchApp(Session(FakeEpisode, source="fake"), host="127.0.0.1", port=0).start()
    try:
        assert app.session.wait_ready(10.0)
        app.replay.load(recording[0])
        assert app.replay.active and app.replay.time.max == pytest.approx(app.replay.data.duration_s)
        app.replay.show(3.0)
        x, y, _ = app.replay.data.frame_at(3.0).pose_xyp
        pts = app.layers._handles["/robot/outline"].points
        assert np.allclose(pts[:4, 0, :2].mean(axis=0), (x, y), atol=1e-3)  # the recorded robot
        trail = app.replay.trail.points
        assert len(trail) > 10 and np.allclose(trail[-1, 1, :2], (x, y))  # and its way there
        app.replay.stop()
        assert not app.replay.active and app.replay.trail is None
        live = app.session.latest()[1]
        assert _wait_for(lambda: np.allclose(
            app.layers._handles["/robot/outline"].points[:4, 0, :2].mean(axis=0), live.pose_xyp[:2], atol=1e-3))
    finally:
        app.stop()


def _wait_for(pred, timeout=5.0):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.02)
    return False


def test_the_replay_draws_the_intruder_on_the_map_image(intrusion):
    pytest.importorskip("viser")
    from fake_episode import FakeEpisode

    from workbench.ui.app import WorkbenchApp
    from workbench.ui.session import Session

    path, result, scenario = intrusion
    t_world = next(e.t_s for e in result.events if e.kind == "world")
    app = WorkbenchApp(Session(FakeEpisode, source="fake"), host="127.0.0.1", port=0).start()
    try:
        assert app.session.wait_ready(10.0)
        app.replay.load(path)
        rows, cols = _intruder_cells(scenario, app.replay.data.grid)
        centre = rows[len(rows) // 2], cols[len(cols) // 2]

        def drawn_at(t_s):
            app.replay.show(t_s)
            return np.asarray(app.layers._handles["/grid/image"].image)[centre][:3].astype(int)

        floor, intruder = drawn_at(t_world - 0.5), drawn_at(t_world + 0.5)
        assert floor.min() > 200 and intruder.max() < 110, (floor, intruder)  # free floor, then an obstacle
        assert drawn_at(t_world - 0.5).min() > 200  # scrubbing back takes it away again
    finally:
        app.stop()
