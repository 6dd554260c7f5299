"""In real headless Chromium: what the page may open on the server, bad uploads, and two
tabs editing at once (each with its own click mode, both seeing one map and config)."""

from __future__ import annotations

import numpy as np
import pytest
from chromium import chromium_context, open_workbench, require_chromium, serving
from test_browser import _control_for, _open_folder, _wait

from workbench.config import config_to_dict

pytestmark = pytest.mark.browser
require_chromium()

TINY = """
name = "tiny"
time_limit_s = 2.0
[map]
size_m = [6.0, 4.0]
resolution_m = 0.1
[start]
xy = [1.0, 2.0]
heading_rad = 0.0
[goal]
xy = [5.0, 2.0]
"""


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """A folder with one real recording, a file that only looks like one, and a secret beside it."""
    import tomllib

    from workbench.config import Config
    from workbench.sim.episode import Episode
    from workbench.sim.record import write_recording
    from workbench.sim.scenario import parse_scenario

    base = tmp_path_factory.mktemp("served")
    folder = base / "recordings"
    folder.mkdir()
    scenario = parse_scenario(tomllib.loads(TINY), label="tiny")
    episode = Episode(scenario, "dwa-fixed", Config(), 0, display=False)
    write_recording(folder / "tiny-run.mcap", episode.run_to_end(), scenario, episode.config)
    (folder / "fake.mcap").write_text("root:x:0:0:root:/root:/bin/bash\n")
    (base / "secret.mcap").write_text("SHELL=/bin/secret\n")
    (folder / "link.mcap").symlink_to(base / "secret.mcap")  # a link leading out of the folder
    return folder


@pytest.fixture(scope="module")
def app(recordings):
    with serving("known-static", recordings_dir=recordings) as app:
        yield app


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    with chromium_context(tmp_path_factory.mktemp("profile")) as ctx:
        yield ctx


@pytest.fixture(scope="module")
def page(browser, app):
    pg = open_workbench(browser, app.url)
    yield pg
    pg.close()


def test_replay_opens_only_recordings_of_the_folder(app, page):
    _open_folder(page, "Replay")
    assert page.locator("label", has_text="Recording (.mcap)").count() == 0  # no free path box any more
    _control_for(page, "Recording").click()
    offered = {o.inner_text().strip() for o in page.get_by_role("option").all()}
    # Regular files of the folder only: the link out of it is listed by name but refused when opened.
    assert offered == {"fake.mcap", "link.mcap", "tiny-run.mcap"}
    page.get_by_role("option", name="tiny-run.mcap", exact=True).click()
    page.get_by_role("button", name="Open recording").click()
    assert _wait(lambda: app.replay.active)
    assert app.replay.data.metadata["scenario"] == "tiny"
    page.get_by_role("button", name="Close replay").click()
    assert _wait(lambda: not app.replay.active)


def test_a_file_that_is_not_a_recording_is_refused_without_quoting_it(app, page):
    _control_for(page, "Recording").click()
    page.get_by_role("option", name="fake.mcap", exact=True).click()
    page.get_by_role("button", name="Open recording").click()
    page.get_by_text("not a workbench MCAP recording").first.wait_for(timeout=15_000)
    assert "root:x" not in page.content()
    _control_for(page, "Recording").click()
    page.get_by_role("option", name="link.mcap", exact=True).click()
    page.get_by_role("button", name="Open recording").click()
    page.get_by_text("leads out of the recordings folder").first.wait_for(timeout=15_000)
    assert "SHELL=" not in page.content() and not app.replay.active


@pytest.mark.parametrize("text, message", [
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ("# only a comment\n", "empty config"),
    ("", "empty config"),
])
def test_bad_config_uploads_show_one_line_and_change_nothing(app, page, tmp_path, text, message):
    app.session.set_param("risk.lambda1", 1.7)
    before = config_to_dict(app.session.config)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    _open_folder(page, "Files")
    page.locator("input[type=file]").first.set_input_files(str(bad))
    page.get_by_text(message).first.wait_for(timeout=15_000)
    assert config_to_dict(app.session.config) == before
    assert "Traceback" not in page.content() and app.session.alive
    assert app.panels.upload_config.value.content == b""  # the server keeps no copy of the upload


def _click_until(pg, pixel, pred, attempts=3, timeout=5.0) -> bool:
    """Click ``pixel`` of ``pg`` until ``pred()`` holds, ``attempts`` clicks at most."""
    for _ in range(attempts):
        pg.mouse.click(*pixel)
        if _wait(pred, timeout):
            return True
    return False


def test_two_tabs_each_have_their_own_click_mode_and_share_one_map(app, browser, page):
    other = open_workbench(browser, app.url)
    try:
        assert _wait(lambda: len(app.editing.tabs) == 2)
        first, second = sorted(app.editing.tabs)
        _control_for(page, "Click mode").click()
        page.get_by_role("option", name="paint", exact=True).click()
        assert _wait(lambda: app.editing.mode_of(first) == "paint")
        page.wait_for_timeout(1000)
        assert app.editing.mode_of(second) == "view"  # the other tab did not switch
        assert "paint" not in _control_for(other, "Click mode").input_value()

        _control_for(other, "Click mode").click()
        other.get_by_role("option", name="erase", exact=True).click()
        assert _wait(lambda: app.editing.mode_of(second) == "erase")
        assert app.editing.mode_of(first) == "paint"

        # Both tabs edit at once: tab 1 paints open floor, tab 2 erases a wall, each with
        # its own mode, and both land in the one map.
        grid = app.current_grid()
        before = grid.occupied.copy()
        from scipy import ndimage
        from test_browser import world_to_pixel

        clearance = ndimage.distance_transform_edt(~before)
        iy, ix = np.unravel_index(np.argmax(clearance), grid.shape)
        floor = grid.cell_to_world((ix, iy))
        depth = ndimage.distance_transform_edt(np.pad(before, 1))[1:-1, 1:-1]
        wy, wx = np.unravel_index(np.argmax(depth), grid.shape)
        wall = grid.cell_to_world((wx, wy))
        # Entering paint or erase registers the tab's rect-select listener, which the
        # browser switches on after the server's mode has changed; under load a click in
        # between can be lost (seen once in a full CI run), so each tab clicks again, as a
        # user would, until its own edit lands.
        assert _click_until(page, world_to_pixel(app, floor), lambda: (app.current_grid().occupied & ~before).any())
        assert _click_until(other, world_to_pixel(app, wall), lambda: (before & ~app.current_grid().occupied).any())
        after = app.current_grid().occupied
        assert after[iy, ix] and not after[wy, wx]

        # A slider moved in one tab shows in the other: one config.
        _open_folder(page, "Parameters")
        _open_folder(page, "Risk field (eq. 8)")
        from test_browser import _slider_box

        box = _slider_box(page, "lambda2")
        box.fill("2.25")
        box.press("Enter")
        assert _wait(lambda: app.session.config.risk.lambda2 == 2.25)
        _open_folder(other, "Parameters")
        _open_folder(other, "Risk field (eq. 8)")
        assert _wait(lambda: _slider_box(other, "lambda2").input_value() == "2.25")
    finally:
        other.close()
    assert _wait(lambda: len(app.editing.tabs) == 1)  # a closed tab's controls are dropped
