"""Replay in real headless Chromium: the recording of unknown-intrusion shows the
intruding obstacle on the map from the moment it appeared, and the robot's trail."""

from __future__ import annotations

import numpy as np
import pytest
from chromium import ARTIFACTS, require_chromium, serving
from recorded_runs import record_run
from test_browser import _control_for, _open_folder, _slider_box, _wait, world_to_pixel

pytestmark = pytest.mark.browser
require_chromium()


@pytest.fixture(scope="module")
def intrusion(tmp_path_factory):
    return record_run(tmp_path_factory.mktemp("rec"), "unknown-intrusion")


@pytest.fixture(scope="module")
def app(intrusion):
    """The workbench on the same 14 x 10 m hall as the recording, its folder as --recordings."""
    with serving("known-static", recordings_dir=intrusion[0].parent) as app:
        yield app


def test_the_replay_shows_the_intruder_after_it_appeared(app, page, intrusion):
    from PIL import Image

    path, result, scenario = intrusion
    t_world = next(e.t_s for e in result.events if e.kind == "world")
    x0, _, x1, y1 = scenario.events[0].rect_xyxy
    # Inside the intruder near its upper edge, off the planned path (which runs through its middle).
    u, v = world_to_pixel(app, ((x0 + x1) / 2, y1 - 0.2))
    _open_folder(page, "Replay")
    _control_for(page, "Recording").click()
    page.get_by_role("option", name=path.name, exact=True).click()
    page.get_by_role("button", name="Open recording").click()
    assert _wait(lambda: app.replay.active, timeout=30.0)

    def shown_at(t_s, name):
        box = _slider_box(page, "Replay time (s)")
        box.fill(f"{t_s:.2f}")
        box.press("Enter")
        assert _wait(lambda: abs(app.replay.time.value - t_s) < 0.06)
        shot = ARTIFACTS / name

        def pixel():
            page.screenshot(path=str(shot))
            img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
            return np.median(img[int(v) - 2: int(v) + 3, int(u) - 2: int(u) + 3].reshape(-1, 3), axis=0)
        return pixel

    before = shown_at(t_world - 1.0, "browser-replay-before.png")
    assert _wait(lambda: before().min() > 180, timeout=20.0), before()  # free floor where it will appear
    after = shown_at(t_world + 2.0, "browser-replay-after.png")
    assert _wait(lambda: after().max() < 110, timeout=20.0), after()  # the intruder, drawn dark
    trail = app.replay.trail.points
    assert np.allclose(trail[0, 0, :2], scenario.start_xy, atol=0.05) and len(trail) > 20


def test_the_live_run_downloads_as_a_recording_with_its_edits(app, page, tmp_path):
    from workbench.sim.commands import PaintCells
    from workbench.sim.record import read_recording

    app.session.submit(PaintCells((10, 10, 10), (30, 31, 32)))
    assert _wait(lambda: any(e.text == "3 cells painted" for e in app.session.latest()[1].events))
    with page.expect_download() as download:
        page.get_by_role("button", name="Download this run (MCAP)").click()
    saved = tmp_path / "run.mcap"
    download.value.save_as(saved)
    rec = read_recording(saved)
    assert len(rec.grids()) == 2 and rec.grids()[1][1].occupied[10, 30:33].all()
    assert any(e.text == "3 cells painted" for e in rec.events())
