"""Compare mode end to end in real headless Chromium: two methods, an obstacle painted on
their paths, both replan in the same tick, the table fills, the download parses.

The page fixture is conftest's (tests/ui/chromium.py), the helpers are test_browser.py's;
this module brings its own server (two methods whose first plans succeed on this hall
and seed).
"""

from __future__ import annotations

import csv
import io
import zipfile

import numpy as np
import pytest
from chromium import ARTIFACTS, require_chromium, serving
from compare_paths import points_ahead_on_every_path
from test_browser import _control_for, _open_folder, _slider_box, _wait, world_to_pixel

from workbench.config import Config, parse_toml, with_value

require_chromium()

pytestmark = pytest.mark.browser
METHODS = ("ipc", "rrtstar-pid")


@pytest.fixture(scope="module")
def app():
    cfg = with_value(Config(), "pso.particles", 12)  # a value of its own, for the downloaded config
    with serving("known-static", "ipc", cfg, seed=2) as app:
        yield app


def test_two_methods_side_by_side_replan_together_and_download(app, page, tmp_path):
    session = app.session
    _open_folder(page, "Compare")
    _control_for(page, "rrtstar-pid").first.check()
    page.get_by_role("button", name="Compare checked methods").click()
    assert _wait(lambda: getattr(session.episode, "methods", ()) == METHODS, timeout=30.0)
    assert _wait(lambda: app.compare.methods == METHODS)
    page.get_by_text("show rrtstar-pid").first.wait_for(timeout=10_000)  # a toggle per method

    page.get_by_role("button", name="Play").click()
    assert _wait(lambda: session.latest()[1].t_s >= 1.0, timeout=30.0)
    page.get_by_role("button", name="Pause").click()
    assert _wait(lambda: not session.playing)
    frame = session.latest()[1]
    assert [f.t_s for f in frame.lanes] == [frame.t_s] * 2  # the same sim time

    targets = points_ahead_on_every_path(frame)
    box = _slider_box(page, "Brush radius")
    box.fill("0.5")
    box.press("Enter")
    tab = app.editing.tabs[min(app.editing.tabs)]  # this page's own Edit controls
    assert _wait(lambda: tab.brush_m.value == 0.5)
    _control_for(page, "Click mode").click()
    page.get_by_role("option", name="paint", exact=True).click()
    assert _wait(lambda: tab.mode.value == "paint")
    episodes = session.episode.episodes
    before = [ep.grid.occupied.copy() for ep in episodes]
    n_events = [len(ep.events) for ep in episodes]
    for target in targets:
        page.mouse.click(*world_to_pixel(app, target))
    centres = episodes[0].grid.world_to_cell(np.array(targets))  # (col, row) per disc
    # Applied while paused to every episode alike, before any sim time passes.
    assert _wait(lambda: all(ep.grid.occupied[centres[:, 1], centres[:, 0]].all() for ep in episodes))
    painted = [ep.grid.occupied & ~b for ep, b in zip(episodes, before)]
    assert np.array_equal(painted[0], painted[1])
    t_paint = session.latest()[1].t_s
    page.get_by_role("button", name="Step").click()
    assert _wait(lambda: session.latest()[1].t_s > t_paint)

    replans = [[e for e in ep.events[n:] if e[1] == "replan_start"] for ep, n in zip(episodes, n_events)]
    assert all(replans), replans
    assert replans[0][0][0] == replans[1][0][0] == pytest.approx(t_paint)  # both in the same tick

    page.get_by_role("button", name="Play").click()
    assert _wait(lambda: session.latest()[1].t_s > t_paint + 1.0, timeout=30.0)
    page.get_by_text("Monitor holds").first.wait_for(timeout=10_000)  # the table, in the page
    assert _wait(lambda: len(app.compare.last_rows) == 2 and app.compare.last_rows[0]["time_s"] > t_paint)
    page.screenshot(path=str(ARTIFACTS / "browser-compare.png"))
    page.get_by_role("button", name="Pause").click()

    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Download comparison").click()
    with zipfile.ZipFile(info.value.path()) as zf:
        zf.extractall(tmp_path)
        names = set(zf.namelist())
    assert {"comparison.csv", "comparison-trails.png", "comparison-config.toml", "comparison-scenario.toml"} <= names
    rows = list(csv.DictReader(io.StringIO((tmp_path / "comparison.csv").read_text())))
    assert [r["method"] for r in rows] == list(METHODS)
    assert all(float(r["time_s"]) > t_paint and int(r["replans"]) >= 2 for r in rows)
    from PIL import Image

    assert Image.open(tmp_path / "comparison-trails.png").size[0] > 300
    cfg = parse_toml((tmp_path / "comparison-config.toml").read_text())
    assert cfg.pso.particles == 12
    from workbench.sim.scenario import load_scenario

    scenario = load_scenario(tmp_path / "comparison-scenario.toml")
    assert np.array_equal(scenario.grid.occupied, episodes[0].grid.occupied)  # the painted map
    assert scenario.start_xy == session.episode.scenario.start_xy
    assert app.pump.draw_errors == 0
