"""Frames between planning ticks: the episode's control-step frames, the session's pacing
of them in wall time, the pump's steady publishing rate, and layers that re-send a
plan's arrays only when a new plan brings new ones. Headless (no browser)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from fake_episode import FakeEpisode

from workbench.sim.commands import Replan
from workbench.ui import layers
from workbench.ui.session import Session


def test_the_episode_hands_its_listener_a_frame_every_control_step():
    from workbench.sim.episode import Episode

    ep = Episode("known-static", "ipc")
    frames = []
    ep.frame_listener = frames.append
    for _ in range(4):
        ep.tick()
    t = np.array([f.t_s for f in frames])
    np.testing.assert_allclose(t, 0.02 * np.arange(10), atol=1e-9)  # 50 Hz over four 50 ms ticks
    assert len({f.pose_xyp for f in frames}) > 1  # the robot moves between planning ticks
    # A plan's arrays are built once and shared by every frame until the next plan, so a
    # viewer can tell "new plan" from "same plan" by identity and re-send only the new.
    same_plan = [f for f in frames if f.plan_count == frames[0].plan_count]
    assert all(f.tree_edges is same_plan[0].tree_edges and f.raw_path_xy is same_plan[0].raw_path_xy for f in same_plan)
    assert not frames[0].tree_edges.flags.writeable


def test_the_session_paces_control_frames_in_wall_time():
    s = Session(FakeEpisode, source="fake").start()
    try:
        assert s.wait_ready(10.0)
        s.pop_samples()
        t_sim0, t_wall0 = s.latest()[1].t_s, time.monotonic()
        seq0 = s.latest()[0]
        s.play()
        time.sleep(1.0)
        s.pause()
        wall = time.monotonic() - t_wall0
        seq1, frame = s.latest()
        samples = s.pop_samples()
    finally:
        s.close()
    sim = frame.t_s - t_sim0
    assert 0.5 * wall <= sim <= 1.1 * wall  # x1: sim time follows wall time (slower only if starved)
    t = np.array([t for t, _ in samples])
    assert np.all(np.diff(t) <= 0.03 + 1e-9)  # every control step's sample is kept for the plots
    assert (seq1 - seq0) / sim >= 50  # 60 frames per sim second: two control steps and the tick's end


def test_the_pump_pushes_a_steady_stream_of_new_state():
    pytest.importorskip("viser")
    from workbench.ui.app import PUBLISH_HZ, WorkbenchApp

    app = WorkbenchApp(Session(FakeEpisode, source="fake"), host="127.0.0.1", port=0).start()
    try:
        assert app.session.wait_ready(10.0)
        app.session.play()
        time.sleep(0.5)
        app.pump.reset_stats()
        time.sleep(2.0)
        stats = app.pump.stats()
        app.session.pause()
        time.sleep(0.3)
        app.pump.reset_stats()
        time.sleep(0.5)
        paused = app.pump.stats()
    finally:
        app.stop()
    assert 20.0 <= stats["updates_per_s"] <= PUBLISH_HZ + 1.0
    assert paused["drawn"] == 0  # nothing new while paused: nothing sent


def test_layers_resend_a_plan_only_when_its_arrays_change():
    viser = pytest.importorskip("viser")
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        sl = layers.SceneLayers(server.scene)
        sent = []
        draw_segments = sl._segments
        sl._segments = lambda name, *a: (sent.append(name), draw_segments(name, *a))
        ep = FakeEpisode()
        first = ep.frame()
        sl.draw_vectors(first)
        assert {"/tree/edges", "/path/raw", "/trajectory/spline", "/rollouts/all"} <= set(sent)
        sent.clear()
        ep.t_s = 0.02  # a control step: the same plan, a new pose
        sl.draw_vectors(ep.frame())
        assert "/tree/edges" not in sent and "/path/raw" not in sent and "/robot/outline" in sent
        ep.submit(Replan())
        ep.apply_commands()
        sent.clear()
        sl.draw_vectors(ep.frame())
        assert "/tree/edges" in sent and "/path/raw" in sent
    finally:
        server.stop()


def test_a_replan_in_the_session_publishes_the_growing_tree(monkeypatch):
    from workbench.core.planning.planners import guided_rrtstar
    from workbench.sim.episode import Episode
    from workbench.sim.scenario import load_scenario

    # A report every 32 iterations whatever the machine's speed (the default is every 20 ms).
    monkeypatch.setattr(guided_rrtstar, "PROGRESS_PERIOD_S", 0.0)

    def random_nav(source, method, config, seed):
        return Episode(load_scenario("random-nav", density=0.25, seed=seed), method, config, seed)

    s = Session(random_nav, source="random-nav").start()
    try:
        assert s.wait_ready(60.0), s.build_error
        published = []
        publish = s._publish_frame
        monkeypatch.setattr(s, "_publish_frame", lambda f, sample=True: (published.append(f), publish(f, sample)))
        before = s.latest()[1]
        s.submit(Replan())  # paused: the sim thread plans at once
        assert s.wait_for(lambda f: f.plan_count > before.plan_count, timeout_s=30.0) is not None
    finally:
        s.close()
    new_plan = next(i for i, f in enumerate(published) if f.plan_count > before.plan_count)
    partial = [f for f in published[:new_plan] if f.tree_edges is not before.tree_edges]
    sizes = [len(f.tree_edges) for f in partial]
    assert len(partial) >= 3, sizes  # the tree layer changes several times before the new path
    assert sizes == sorted(sizes) and sizes[-1] > sizes[0]
    # A partial frame is the last frame with the tree swapped in: the old path stays shown.
    assert all(f.raw_path_xy is before.raw_path_xy and f.t_s == before.t_s for f in partial)
