"""Headless checks of what the page says and draws for a new user (no browser)."""

import numpy as np

from workbench.config import Config, with_value
from workbench.core.maps.fields import static_fields
from workbench.core.maps.mapgen import builtin_map
from workbench.sim.commands import make_frame
from workbench.ui import layers
from workbench.ui.panels import status_markdown


def _frame(status="running", t_s=3.0, events=(), metrics=None):
    return make_frame(t_s=t_s, status=status, pose_xyp=(1.0, 1.0, 0.0), robot=Config().robot,
                      start_xy=(1.2, 5.0), goal_xy=(12.8, 5.0), events=events,
                      metrics=metrics or {"start_from": "map file", "goal_from": "farthest free pair"})


def test_status_says_playing_or_paused_while_the_run_goes_on():
    text = status_markdown(_frame(), playing=True, speed=2.0)
    assert text.startswith("**playing** x2 · running · t = 3.0 s")
    assert status_markdown(_frame(), playing=False, speed=1.0).startswith("**paused** x1")


def test_status_says_how_a_finished_run_ended_not_playing():
    goal = status_markdown(_frame("goal", 11.79, events=((11.79, "goal", ""),)), playing=True, speed=1.0)
    assert goal.startswith("**finished**: goal reached at t = 11.8 s\n")
    hit = status_markdown(_frame("collided", 0.0, events=((0.0, "collision", "collision with static at (0.10, 0.20)"),)),
                          playing=True, speed=1.0)
    assert hit.startswith("**finished**: collided at t = 0.0 s (collision with static at (0.10, 0.20))")
    cut = status_markdown(_frame("failed", 0.0, events=((0.0, "no_path", "no path to the goal: (55, 54) is cut off"),)),
                          playing=True, speed=1.0)
    assert cut.startswith("**finished**: no path to the goal at t = 0.0 s ((55, 54) is cut off)")
    assert "playing" not in goal + hit + cut


def test_status_says_where_start_and_goal_came_from():
    text = status_markdown(_frame(), playing=True, speed=1.0)
    assert "start (1.20, 5.00) from the map file" in text
    assert "goal (12.80, 5.00) (farthest free pair: the map names none)" in text


def test_the_heatmap_colour_of_a_value_is_the_same_on_every_map():
    cfg = Config()
    colours = []
    for name in ("warehouse", "office"):
        fields = static_fields(builtin_map(name), cfg)
        rgba = layers.heatmap_rgba(fields.occupancy_risk, vmax=layers.field_vmax("O", cfg.risk))
        occupied = layers.downsample(fields.occupancy_risk) >= 0.999
        colours.append(rgba[occupied][:, :3].mean(axis=0))
    assert np.allclose(colours[0], colours[1], atol=1.0)  # obstacles: the top of the scale on both
    assert layers.field_vmax("Phi", with_value(cfg, "risk.lambda3", 2.0).risk) == 4.0


def test_the_colorbar_spans_the_fixed_scale():
    html = layers.colorbar_html("Phi", 3.0)
    assert "linear-gradient" in html and "<span>0</span>" in html and "<span>3</span>" in html


def test_rollouts_are_cut_where_they_leave_the_map():
    t = np.linspace(0.0, 2.0, 11)
    inside = np.stack([1.0 + t, np.full_like(t, 1.0)], axis=-1)  # stays on the 0..5 m map
    leaving = np.stack([4.0 + t, np.full_like(t, 2.0)], axis=-1)  # crosses x = 5 at t = 1
    pts, colours = layers.rollout_segments(np.stack([inside, leaving]), np.array([1.0, 0.5]), bounds_m=(0, 0, 5, 5))
    assert len(pts) == len(colours) == 10 + 5
    assert pts[..., 0].max() <= 5.0
    pts_all, _ = layers.rollout_segments(np.stack([inside, leaving]), np.array([1.0, 0.5]))
    assert len(pts_all) == 20  # without bounds: everything, as before


def test_start_goal_and_undo_say_that_they_restart_the_run():
    import viser
    from fake_episode import FakeEpisode

    from workbench.ui.app import episode_grid
    from workbench.ui.editing import EditControls
    from workbench.ui.session import Session

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    session = Session(FakeEpisode, source="fake").start()
    try:
        assert session.wait_ready(10.0)
        edit = EditControls(server.gui, session, lambda: episode_grid(session.episode), lambda fn: fn)
        edit.mode.value = "goal"
        edit.handle_click((2.123456789, 3.0, 10.0), (0.0, 0.0, -1.0))
        edit.undo_last()
        notices = session.pop_notices()
        assert [n.title for n in notices] == ["New goal", "Undo"] and not any(n.error for n in notices)
        assert "starts again from t = 0 with goal (2.12, 3.00)" in notices[0].body
        assert "starts the run again from t = 0" in notices[1].body
    finally:
        session.close()
        server.stop()
