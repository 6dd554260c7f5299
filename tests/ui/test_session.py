"""Headless UI state logic: commands in, frames out, layer arrays, panel helpers. No browser."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from fake_episode import FakeEpisode, small_grid

from workbench.config import Config, field_bounds, get_value
from workbench.errors import InputError
from workbench.sim.commands import AddMover, PaintCells, SetGoal, SetStart, Undo
from workbench.sim.scenario import scenario_names
from workbench.ui import editing, layers, notify, panels
from workbench.ui.app import episode_fields, episode_grid, top_down_camera
from workbench.ui.session import Session


@pytest.fixture
def session():
    s = Session(FakeEpisode, source="fake").start()
    assert s.wait_ready(10.0)
    yield s
    s.close()


def _wait(pred, timeout=5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return False


# --- session ---------------------------------------------------------------------------


def test_paint_while_paused_shows_in_the_next_frame(session):
    seq0, f0 = session.latest()
    session.submit(PaintCells((10, 10), (5, 6), occupied=True))
    frame = session.wait_for(lambda f: f.grid_version == f0.grid_version + 1)
    assert frame is not None
    assert frame.t_s == f0.t_s  # paused: no sim time passed
    assert episode_grid(session.episode).occupied[10, 5]
    assert session.latest()[0] > seq0


def test_step_advances_exactly_the_asked_ticks(session):
    session.step(3)
    frame = session.wait_for(lambda f: f.t_s >= 0.15 - 1e-9)
    assert frame is not None and frame.t_s == pytest.approx(0.15)
    time.sleep(0.1)
    assert session.latest()[1].t_s == pytest.approx(0.15)
    assert not session.playing


def test_play_runs_in_sim_time_and_pause_stops(session):
    session.set_speed(10.0)
    session.play()
    assert session.wait_for(lambda f: f.t_s >= 1.0) is not None
    session.pause()
    time.sleep(0.1)
    t = session.latest()[1].t_s
    time.sleep(0.2)
    assert session.latest()[1].t_s == t


def test_speed_is_clamped():
    s = Session(FakeEpisode)
    s.set_speed(100)
    assert s.speed == 10.0
    s.set_speed(0.01)
    assert s.speed == 0.25


def test_set_param_validates_before_sending(session):
    with pytest.raises(InputError):
        session.set_param("risk.lambda1", -5.0)
    assert session.config.risk.lambda1 == Config().risk.lambda1
    plans = session.latest()[1].plan_count
    session.set_param("risk.lambda1", 2.5)
    assert session.wait_for(lambda f: f.plan_count > plans) is not None
    assert session.episode.config.risk.lambda1 == 2.5
    assert session.config.risk.lambda1 == 2.5


def test_a_failing_tick_pauses_and_reports_but_the_thread_lives(session):
    session.episode.method = "explode"  # the fake raises inside tick()
    session.play()
    assert _wait(lambda: session.tick_errors > 0)
    assert _wait(lambda: not session.playing)
    notices = session.pop_notices()
    assert any("boom in tick" in n.body for n in notices)
    assert session.alive
    session.episode.method = "ipc"
    t = session.latest()[1].t_s
    session.step(1)
    assert session.wait_for(lambda f: f.t_s > t) is not None


def test_unknown_method_is_refused(session):
    with pytest.raises(InputError, match="valid"):
        session.set_method("teleport")


def test_two_sources_of_edits_apply_in_one_order(session):
    # Two "tabs" submitting at once: every command arrives, none is lost.
    def tab(row):
        for k in range(20):
            session.submit(PaintCells((row,), (k + 2,), occupied=True))

    threads = [threading.Thread(target=tab, args=(r,)) for r in (5, 8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert _wait(lambda: episode_grid(session.episode).occupied[[5, 8], 2:22].all())


# --- layer arrays ------------------------------------------------------------------------


def test_grid_rgba_marks_obstacles_and_inflation():
    grid = small_grid()
    fields = FakeEpisode().fields
    rgba = layers.grid_rgba(grid.occupied, fields.inflated)
    assert rgba.shape == grid.shape + (4,) and rgba.dtype == np.uint8
    assert tuple(rgba[30, 40]) == layers.OBSTACLE_RGBA  # inside the wall
    band = fields.inflated & ~grid.occupied
    assert band.any() and (rgba[band] == layers.INFLATION_RGBA).all()
    assert tuple(rgba[30, 10]) == layers.FREE_RGBA


def test_downsample_keeps_small_peaks():
    a = np.zeros((601, 450))
    a[300, 200] = 1.0
    small = layers.downsample(a, max_px=200)
    assert max(small.shape) <= 200
    assert small.max() == 1.0


def test_heatmap_is_transparent_where_risk_is_zero():
    v = np.zeros((50, 50))
    v[10:20, 10:20] = 1.0
    rgba = layers.heatmap_rgba(v)
    assert rgba[0, 0, 3] == 0 and rgba[15, 15, 3] > 200


def test_field_values_of_each_choice():
    ep = FakeEpisode()
    ep.movers = [((4.0, 1.5), (0.5, 0.0), 0.3)]
    frame = ep.frame()
    risk = Config().risk
    d = layers.field_values("D", ep.fields, frame, risk)
    assert d.shape == ep.grid.shape and d.max() > 0.5
    phi = layers.field_values("Phi", ep.fields, frame, risk)
    np.testing.assert_allclose(phi, ep.fields.static_risk(risk) + risk.lambda2 * d)
    assert layers.field_values("O", ep.fields, frame, risk) is ep.fields.occupancy_risk
    with pytest.raises(ValueError):
        layers.field_values("X", ep.fields, frame, risk)


def test_movers_velocity_recovered_from_predictions():
    ep = FakeEpisode()
    ep.movers = [((4.0, 1.5), (0.5, -0.2), 0.4)]
    (m,) = layers.movers_from_frame(ep.frame(), prediction_step_s=0.25)
    assert m.velocity_xy == pytest.approx((0.5, -0.2))
    assert m.radius_m == 0.4


def test_rollout_segments_colour_by_score_and_grey_rejected():
    frame = FakeEpisode().frame()
    pts, cols = layers.rollout_segments(frame.rollouts_xy, frame.rollout_scores)
    n, s, _ = frame.rollouts_xy.shape
    assert pts.shape == (n * (s - 1), 2, 3) == cols.shape
    per = cols.reshape(n, s - 1, 2, 3)
    assert np.allclose(per[0], 0.6)  # NaN score: rejected, grey
    assert per[-1, 0, 0, 1] > per[5, 0, 0, 1]  # best score greener than the worst kept
    assert np.allclose(pts[..., 2], layers.Z_ROLLOUT)


def test_trajectory_coloured_by_speed():
    frame = FakeEpisode().frame()
    pts, cols = layers.trajectory_segments(frame.reference, v_max_mps=1.2)
    assert len(pts) == len(frame.reference) - 1
    assert cols[-1, 1, 1] > cols[0, 0, 1]  # faster end greener
    assert cols[-1, 1, 0] < cols[0, 0, 0]


def test_obstacle_mesh_is_boxes_in_world_metres():
    occ = np.zeros((10, 10), bool)
    occ[2:4, 3:8] = True
    verts, faces = layers.obstacle_box_mesh(occ, 0.5, (1.0, -2.0), height_m=0.6)
    assert verts.shape == (8, 3) and faces.shape == (12, 3)
    np.testing.assert_allclose(verts.min(0), (1.0 + 1.5, -2.0 + 1.0, 0.0))
    np.testing.assert_allclose(verts.max(0), (1.0 + 4.0, -2.0 + 2.0, 0.6))


def test_footprint_and_rings():
    frame = FakeEpisode().frame()
    seg = layers.footprint_segments(frame.footprint_xy, frame.pose_xyp)
    assert seg.shape == (5, 2, 3)  # 4 sides + heading
    assert seg[-1, 1, 0] > frame.pose_xyp[0]  # heading 0 points to +x
    rings = layers.ring_segments(np.array([[1.0, 1.0], [2.0, 2.0]]), np.array([0.3, 0.5]), 0.1, sides=12)
    assert rings.shape == (24, 2, 3)
    r = np.linalg.norm(rings[12:, 0, :2] - (2.0, 2.0), axis=1)
    np.testing.assert_allclose(r, 0.5)


def test_scene_layers_resend_images_only_on_change():
    viser = pytest.importorskip("viser")
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        ep = FakeEpisode()
        sl = layers.SceneLayers(server.scene)
        sl.set_visible("risk", True)
        sl.set_field_choice("O")
        for k in range(5):
            sl.draw(ep.frame(), ep.grid, ep.fields, Config().risk, now_s=k * 0.05)
        assert sl.images_sent == 2  # grid + O field once each
        ep.submit(PaintCells((30,), (10,)))
        ep.tick()
        sl.draw(ep.frame(), ep.grid, ep.fields, Config().risk, now_s=1.0)
        assert sl.images_sent == 4
        sl.set_3d(True)
        sl.draw(ep.frame(), ep.grid, ep.fields, Config().risk, now_s=1.1)
        assert "/grid/mesh" in sl._handles and "/robot/box" in sl._handles
        sl.set_visible("rollouts", False)
        assert not sl._handles["/rollouts/all"].visible
    finally:
        server.stop()


def test_top_down_camera_sees_the_whole_map():
    position, look_at = top_down_camera((0.0, 0.0, 60.0, 60.0))
    assert position[2] > 30.0 / np.tan(np.deg2rad(37.5))
    assert look_at[2] == 0.0 and abs(position[0] - look_at[0]) < 1e-9


# --- editing -------------------------------------------------------------------------------


def test_ray_to_ground():
    assert editing.ray_to_ground((1.0, 2.0, 10.0), (0.0, 0.0, -1.0)) == (1.0, 2.0)
    assert editing.ray_to_ground((0, 0, 10), (1.0, 0.0, -1.0)) == pytest.approx((10.0, 0.0))
    assert editing.ray_to_ground((0, 0, 10), (0.0, 0.0, 1.0)) is None
    assert editing.ray_to_ground((0, 0, 10), (1.0, 0.0, 0.0)) is None


def test_brush_cells_disc_and_clipping():
    grid = small_grid()
    rows, cols = editing.brush_cells(grid, (2.05, 3.05), radius_m=0.0)
    assert (rows, cols) == ((30,), (20,))
    rows, cols = editing.brush_cells(grid, (2.05, 3.05), radius_m=0.3)
    centers = grid.cell_to_world(np.column_stack([cols, rows]))
    assert np.all(np.linalg.norm(centers - (2.05, 3.05), axis=1) <= 0.3 + 1e-9)
    assert len(rows) == 29  # cells within 3 of the centre cell
    rows, cols = editing.brush_cells(grid, (0.01, 0.01), radius_m=0.5)
    assert min(rows) >= 0 and min(cols) >= 0


def test_click_commands():
    grid = small_grid()
    assert isinstance(editing.click_command("paint", grid, (2, 3)), PaintCells)
    erase = editing.click_command("erase", grid, (2, 3))
    assert isinstance(erase, PaintCells) and not erase.occupied
    mover = editing.click_command("mover", grid, (2, 3), mover_velocity_xy=(0.1, 0.2), mover_radius_m=0.4)
    assert mover == AddMover((2.0, 3.0), (0.1, 0.2), 0.4)
    assert editing.click_command("start", grid, (2, 3)) == SetStart((2.0, 3.0))
    assert editing.click_command("goal", grid, (2, 3)) == SetGoal((2.0, 3.0))
    assert editing.click_command("view", grid, (2, 3)) is None
    assert editing.click_command("paint", grid, (-5, -5), brush_m=0.1) is None


def test_paint_then_undo_through_the_session(session):
    session.submit(editing.click_command("paint", episode_grid(session.episode), (2.05, 3.05), brush_m=0.2))
    assert _wait(lambda: episode_grid(session.episode).occupied[30, 20])
    session.submit(Undo())
    assert _wait(lambda: not episode_grid(session.episode).occupied[30, 20])
    assert episode_fields(session.episode).grid is episode_grid(session.episode)


# --- panels ----------------------------------------------------------------------------------


def test_slider_ranges_come_from_field_bounds():
    defaults = Config()
    for path in panels.SLIDER_PATHS:
        lo, hi = panels.slider_range(path)
        blo, bhi, _ = field_bounds(path)
        assert blo <= lo < hi <= bhi
        assert lo <= get_value(defaults, path) <= hi
    assert set(panels.SLIDER_PATHS) >= {"risk.lambda1", "global_planner.eta", "local_planner.d", "pso.c2", "fuzzy.lambda_v"}


def test_plot_history_keeps_the_last_window():
    h = panels.PlotHistory(("e_y", "V"), window_s=30.0)
    for k in range(1000):
        h.add(k * 0.05, {"e_y": k, "V": None})
    t, ey, _v = h.arrays()
    assert len(t) == 0  # V never known: no plottable row (uPlot draws nothing given a NaN)
    h2 = panels.PlotHistory(("e_y",), window_s=30.0)
    for k in range(1000):
        h2.add(k * 0.05, {"e_y": k if k > 3 else float("nan")})
    t, ey = h2.arrays()
    assert t[-1] - t[0] <= 30.0 and t[-1] == pytest.approx(49.95)
    assert ey[-1] == 999 and np.isfinite(ey).all()
    h2.add(0.0, {"e_y": 1.0})  # reset: time went back
    assert len(h2.arrays()[0]) == 1


def test_metrics_markdown_lists_the_readouts():
    text = panels.metrics_markdown(FakeEpisode().frame())
    for label in ("Tracking error", "Max lateral error", "Recovery time", "Min clearance", "Planning time"):
        assert label in text
    assert "0.050" in text


class _Client:
    def __init__(self):
        self.notes = []

    def add_notification(self, title, body, **kw):
        self.notes.append((title, body))


class _Server:
    def __init__(self):
        self.client = _Client()

    def get_clients(self):
        return {0: self.client}


def test_guarded_turns_exceptions_into_notifications():
    server = _Server()

    def bad(event):
        raise InputError("config: risk.lambda1 = -1 is out of range")

    def crash(event):
        raise ZeroDivisionError("division by zero")

    assert notify.guarded(server, bad)(None) is None
    notify.guarded(server, crash)(None)
    assert server.client.notes[0] == ("Invalid input", "config: risk.lambda1 = -1 is out of range")
    assert server.client.notes[1][1].startswith("ZeroDivisionError")


def test_pso_tuner_reports_progress_and_result():
    seen, done = [], []

    def tune(cfg, progress, method, cancel):
        for k in range(1, 4):
            progress(k, 3, 10.0 - k)
        return cfg, 7.0

    tuner = panels.PsoTuner(tune)
    tuner.start(Config(), on_progress=lambda d, n, j: seen.append((d, n, j)), on_done=lambda c, j, e: done.append((c, j, e)))
    tuner.join()
    assert seen[-1] == (3, 3, 7.0)
    assert done[0][1] == 7.0 and done[0][2] is None


def test_pso_tuner_failure_is_reported_not_raised():
    done = []

    def tune(cfg, progress, method, cancel):
        raise RuntimeError("no references")

    tuner = panels.PsoTuner(tune)
    tuner.start(Config(), on_progress=lambda d, n, j: None, on_done=lambda c, j, e: done.append(e))
    tuner.join()
    assert isinstance(done[0], RuntimeError)


def test_pso_worker_process_tunes_and_applies_bounds():
    # A tiny real swarm in the worker process: 2 particles, 1 iteration.
    from workbench.config import with_value
    from workbench.ui.tuning_worker import controller_for_method, tune_in_worker

    cfg = with_value(with_value(Config(), "pso.particles", 2), "pso.iterations", 1)
    seen = []
    tuned, best = tune_in_worker(cfg, controller_for_method("ipc"), lambda d, n, j: seen.append((d, n, j)))
    assert seen and seen[-1][0] == seen[-1][1] == 16 and np.isfinite(best)  # (1 + 1) x 2 particles x 4 references
    lo, hi = tuned.tracker.k_y_range
    assert lo <= tuned.tracker.k_y <= hi


def test_a_stopped_pso_is_cancelled_with_its_best_so_far():
    import threading

    from workbench.config import with_value
    from workbench.core.control.registry import controller_entry
    from workbench.ui.session import changed_leaves
    from workbench.ui.tuning_worker import TuningCancelled, tune_in_worker

    cfg = with_value(with_value(Config(), "pso.particles", 2), "pso.iterations", 50)
    cancel = threading.Event()
    seen = []

    def progress(done, total, best_j):
        seen.append(done)
        if done >= 12:  # the initial swarm (8 runs) has a best; stop during the first iteration
            cancel.set()

    with pytest.raises(TuningCancelled) as stopped:
        tune_in_worker(cfg, "pid", progress, cancel)
    err = stopped.value
    assert err.total == 51 * 2 * 4 and 12 <= err.done < err.total and err.done == seen[-1]
    assert err.config is not None and np.isfinite(err.best_j)
    tuned = {name for name, _ in controller_entry("pid").parameter_space}
    assert set(changed_leaves(cfg, err.config)) <= tuned  # the best so far changes only the tuned gains


def test_pso_progress_shows_evaluations_and_eta():
    from workbench.ui.pso_panel import PSO_PRESETS, pso_evaluations, pso_progress_text

    assert pso_evaluations(30, 120) == 14_520
    assert pso_progress_text(120, 14_520, 95.0, 3.21) == (
        "120 / 14,520 evaluations (0.8 %) · 1.6 min elapsed · ETA 3.2 h · best J so far **3.21**")
    assert "ETA ?" in pso_progress_text(0, 100, 1.0, float("inf"))
    assert [p[1:] for p in PSO_PRESETS] == [(6, 10), (30, 120)]


def test_pso_refuses_an_untunable_controller():
    from workbench.ui.tuning_worker import tune_in_worker

    with pytest.raises(InputError, match="cannot tune"):
        tune_in_worker(Config(), "teleport", lambda f, j: None)


def test_commands_before_the_episode_exists_are_kept():
    import threading as th

    gate = th.Event()

    def slow_factory(*args):
        gate.wait(5.0)
        return FakeEpisode(*args)

    s = Session(slow_factory, source="fake").start()
    try:
        assert s.latest()[1] is None and s.episode is None
        s.submit(PaintCells((12,), (7,)))
        gate.set()
        assert s.wait_ready(10.0)
        assert _wait(lambda: episode_grid(s.episode).occupied[12, 7])
    finally:
        s.close()


def test_a_failed_build_is_reported_and_another_scenario_loads():
    def factory(source, *args):
        if source == "broken":
            raise InputError("scenario broken.toml: missing [goal]")
        return FakeEpisode(source, *args)

    s = Session(factory, source="broken").start()
    try:
        assert not s.wait_ready(10.0)
        assert "missing [goal]" in s.build_error and s.alive
        assert any("missing [goal]" in n.body for n in s.pop_notices())
        s.load_scenario("fake")
        assert _wait(lambda: s.episode is not None)
        assert s.wait_for(lambda f: f.status == "running") is not None
    finally:
        s.close()


def test_scenario_choices_list_builtins_then_map_files(tmp_path):
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "known-static.toml").write_text("")
    (tmp_path / "scenarios" / "corridor.toml").write_text("")
    (tmp_path / "office.yaml").write_text("")
    (tmp_path / "office.pgm").write_text("")
    choices = panels.scenario_choices(tmp_path)
    assert choices[:4] == tuple(scenario_names())  # the built-in scenarios, by name
    assert str(tmp_path / "office.yaml") in choices and str(tmp_path / "scenarios" / "corridor.toml") in choices
    assert not any(c.endswith(("known-static.toml", ".pgm")) for c in choices)


def test_map_export_is_a_ros_zip_of_the_edited_grid(tmp_path):
    import io
    import zipfile

    from workbench.core.maps.mapio import load_map
    from workbench.ui.app import WorkbenchApp

    class Event:
        def __init__(self):
            self.client = self
            self.files = []

        def send_file_download(self, name, data, save_immediately=False):
            self.files.append((name, data))

    app = WorkbenchApp(Session(FakeEpisode, source="fake"), host="127.0.0.1", port=0).start()
    try:
        assert app.session.wait_ready(10.0)
        app.session.submit(PaintCells((15,), (15,)))
        assert _wait(lambda: app.current_grid().occupied[15, 15])
        event = Event()
        app.panels._on_export_map(event)
        name, data = event.files[0]
        assert name.endswith(".zip")
        zipfile.ZipFile(io.BytesIO(data)).extractall(tmp_path)
        grid = load_map(next(tmp_path.glob("*.yaml")))
        assert (grid.occupied == app.current_grid().occupied).all()
        assert grid.resolution_m == app.current_grid().resolution_m
        app.panels._on_export_config(event)
        from workbench.config import config_to_dict, parse_toml

        assert config_to_dict(parse_toml(event.files[1][1].decode())) == config_to_dict(app.session.config)
    finally:
        app.stop()


def test_set_config_as_edits_sends_only_changed_leaves(session):
    from workbench.config import with_value
    from workbench.sim.commands import SetConfig, SetParam
    from workbench.ui.session import changed_leaves

    tuned = with_value(with_value(session.config, "tracker.k_y", 2.2), "tracker.k_v", 0.7)
    assert changed_leaves(session.config, tuned) == ["tracker.k_y", "tracker.k_v"]
    session.set_config(tuned, as_edits=True)
    assert _wait(lambda: session.episode.config.tracker.k_y == 2.2 and session.episode.config.tracker.k_v == 0.7)
    def sent():
        return [type(c) for c in session.episode.applied if isinstance(c, (SetParam, SetConfig))]

    assert _wait(lambda: len(sent()) == 2)
    assert sent() == [SetParam, SetParam]
    assert session.config.tracker.k_y == 2.2


def test_a_refused_edit_while_paused_is_reported_as_such():
    class Picky(FakeEpisode):
        def _apply(self, cmd):
            if isinstance(cmd, SetStart) and cmd.xy[0] > 100:
                raise InputError("start (200.0, 1.0) is off the map")
            super()._apply(cmd)

    s = Session(Picky, source="fake").start()
    try:
        assert s.wait_ready(10.0)
        s.submit(SetStart((200.0, 1.0)))
        assert _wait(lambda: any(n.title == "Edit refused" for n in s._notices))
        assert s.tick_errors == 0 and s.alive
        s.submit(SetStart((2.0, 2.0)))
        assert s.wait_for(lambda f: f.start_xy == (2.0, 2.0)) is not None
    finally:
        s.close()
