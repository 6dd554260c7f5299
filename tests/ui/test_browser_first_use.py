"""First use in real headless Chromium: the run waits for the first tab, says how it
ended, and a refused parameter leaves the box, the slider and the config as they were.

Uses the helpers of test_browser.py and chromium.py; its own server and page, because the run must not have
started before this test's tab connects.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from chromium import ARTIFACTS, chromium_context, open_workbench, require_chromium, serving
from test_browser import _open_folder, _slider_box, _wait

from workbench.config import parse_toml

pytestmark = pytest.mark.browser
require_chromium()


@pytest.fixture(scope="module")
def app():
    # As `workbench serve --speed 10` starts it: built, paused, playing once a tab connects.
    with serving("known-static", speed=10.0, play_on_connect=True) as app:
        yield app


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    with chromium_context(tmp_path_factory.mktemp("chromium-profile")) as ctx:
        yield ctx


@pytest.fixture(scope="module")
def page(app, browser):
    import time

    time.sleep(1.0)  # time in which a run that did not wait would already move
    assert not app.session.playing and app.session.latest()[1].t_s == 0.0
    return open_workbench(browser, app.url)


def test_the_run_waits_for_the_first_tab_then_says_how_it_ended(app, page):
    assert _wait(lambda: app.session.playing, timeout=10.0)
    page.get_by_text("finished: goal reached at t =").first.wait_for(timeout=90_000)
    assert app.session.latest()[1].status == "goal"
    assert page.get_by_text("playing x").count() == 0
    page.get_by_text("start (1.20, 5.00) from the scenario").first.wait_for(timeout=10_000)
    page.screenshot(path=str(ARTIFACTS / "browser-finished.png"))


def _download_config(page):
    _open_folder(page, "Files")
    with page.expect_download(timeout=15_000) as info:
        page.get_by_role("button", name="Download config (TOML)").click()
    cfg = parse_toml(Path(info.value.path()).read_text())
    _open_folder(page, "Files")  # closed again, so the sliders above stay where they are
    return cfg


@pytest.mark.parametrize("label, path, typed", [("eta", "global_planner.eta", "50"),
                                                ("goal_bias", "global_planner.goal_bias", "-1")])
def test_a_refused_value_changes_nothing(app, page, label, path, typed):
    section, key = path.split(".")
    before = getattr(getattr(app.session.config, section), key)
    if not page.get_by_text("Global planner (eq. 9-10)", exact=True).first.is_visible():
        _open_folder(page, "Parameters")
        _open_folder(page, "Global planner (eq. 9-10)")
    box = _slider_box(page, label)
    box.wait_for(timeout=10_000)
    box.fill(typed)
    box.press("Enter")
    page.get_by_text("out of range").first.wait_for(timeout=15_000)
    assert _wait(lambda: float(box.input_value()) == before, timeout=10.0), box.input_value()
    slider = app.panels.sliders[path]
    assert slider.value == before
    box.blur()  # where the page used to send its own clamped value
    page.wait_for_timeout(1000)
    assert getattr(getattr(app.session.config, section), key) == before
    assert getattr(getattr(app.session.episode.config, section), key) == before
    assert getattr(getattr(_download_config(page), section), key) == before
    page.screenshot(path=str(ARTIFACTS / f"browser-refused-{label}.png"))
