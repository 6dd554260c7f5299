"""End to end in real headless Chromium (Debian's /usr/bin/chromium via Playwright).

The browser renders in software at a few frames per second here, so every assertion is
on server state (session, episode, config) or on a screenshot taken after waiting for
the server; never on frame rate. Screenshots go to artifacts/.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from chromium import ARTIFACTS, VIEWPORT, require_chromium

from workbench.config import config_to_dict, parse_toml

pytestmark = pytest.mark.browser
require_chromium()


# The real closed loop on the small built-in hall, paused: every edit goes through
# the episode's command queue exactly as in `workbench serve`.
SERVE = ("known-static",)  # the `app` fixture's (source, method): tests/ui/conftest.py


def world_to_pixel(app, xy):
    """Where the opening top-down camera shows world point xy (perspective, straight down)."""
    from workbench.ui.app import PANEL_PX, top_down_camera

    w, h = VIEWPORT["width"], VIEWPORT["height"]
    position, look_at = top_down_camera(app.current_grid().bounds_m, aspect=w / h, usable_fraction=1 - PANEL_PX / w)
    height = position[2]
    m_per_px = 2.0 * height * np.tan(np.deg2rad(75.0) / 2) / VIEWPORT["height"]
    u = VIEWPORT["width"] / 2 + (xy[0] - look_at[0]) / m_per_px
    v = VIEWPORT["height"] / 2 - (xy[1] - look_at[1]) / m_per_px
    return float(u), float(v)


def _wait(pred, timeout=15.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return False


def _mode(app):
    """The click mode of the module's page: the first tab that connected."""
    return app.editing.mode_of(min(app.editing.tabs))


def _open_folder(page, label):
    page.get_by_text(label, exact=True).first.click()


def _control_for(page, label):
    """The input a viser label points at (labels carry for=<input id>)."""
    target = page.locator("label", has_text=label).first.get_attribute("for")
    return page.locator(f"[id='{target}']")


def _slider_box(page, label):
    row = page.locator("label", has_text=label).first.locator("xpath=ancestor::div[.//*[@role='slider']][1]")
    return row.get_by_role("textbox")


def test_page_shows_the_map(app, page):
    from PIL import Image

    shot = ARTIFACTS / "browser-map.png"
    wall_xy, floor_xy = _deep_cells(app.current_grid())

    def patch(img, xy):
        # medians of a patch, so a thin tree line crossing it does not matter
        u, v = world_to_pixel(app, xy)
        return np.median(img[int(v) - 2 : int(v) + 3, int(u) - 2 : int(u) + 3].reshape(-1, 3), axis=0)

    def drawn():
        page.screenshot(path=str(shot))
        img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
        return patch(img, wall_xy), patch(img, floor_xy)

    # The map image is encoded, sent and decoded at a few software-rendered frames per
    # second: look until it is drawn (or the wait runs out), then judge the last screenshot.
    _wait(lambda: (lambda w, f: w.max() < 110 and f.min() > 180)(*drawn()), timeout=20.0)
    wall, floor = drawn()
    # Deep inside an obstacle the page is dark; far from every obstacle it is near-white.
    assert wall.max() < 110, f"no obstacle drawn at {wall_xy}: {wall}"
    assert floor.min() > 180, f"no free floor drawn at {floor_xy}: {floor}"


def _deep_cells(grid):
    """World points deepest inside an obstacle and farthest from any obstacle."""
    from scipy import ndimage

    # Pad with free cells so a wall along the map edge is not "deep" (its edge pixels
    # blend with the page background).
    inside = ndimage.distance_transform_edt(np.pad(grid.occupied, 1))[1:-1, 1:-1]
    outside = ndimage.distance_transform_edt(~grid.occupied)
    iy, ix = np.unravel_index(np.argmax(inside), grid.shape)
    fy, fx = np.unravel_index(np.argmax(outside), grid.shape)
    return tuple(grid.cell_to_world((ix, iy))), tuple(grid.cell_to_world((fx, fy)))


def test_slider_text_box_changes_config_and_replans(app, page):
    session = app.session
    _open_folder(page, "Parameters")
    _open_folder(page, "Risk field (eq. 8)")
    box = _slider_box(page, "lambda1")
    box.wait_for(timeout=10_000)
    plans = session.latest()[1].plan_count
    box.fill("2.5")
    box.press("Enter")
    assert _wait(lambda: session.config.risk.lambda1 == 2.5)
    assert _wait(lambda: session.episode.config.risk.lambda1 == 2.5)
    assert _wait(lambda: session.latest()[1].plan_count > plans)
    page.screenshot(path=str(ARTIFACTS / "browser-slider.png"))


def test_the_scheduler_switch_turns_eq6_on_in_the_running_episode_and_off_again(app, page):
    session = app.session
    if not page.get_by_text("Fuzzy scheduler (Table 2)", exact=True).first.is_visible():
        _open_folder(page, "Parameters")
    _open_folder(page, "Fuzzy scheduler (Table 2)")
    box = _control_for(page, "scheduling")
    box.wait_for(timeout=10_000)
    assert not box.is_checked() and not session.config.fuzzy.scheduling  # off by default
    box.click()
    assert _wait(lambda: session.config.fuzzy.scheduling and session.episode.config.fuzzy.scheduling)
    page.screenshot(path=str(ARTIFACTS / "browser-switch.png"))
    box.click()
    assert _wait(lambda: not session.config.fuzzy.scheduling and not session.episode.config.fuzzy.scheduling)
    _open_folder(page, "Fuzzy scheduler (Table 2)")  # closed again, for the tests after this one


def test_click_on_the_map_paints_there(app, page):
    _control_for(page, "Click mode").click()
    page.get_by_role("option", name="paint", exact=True).click()
    assert _wait(lambda: _mode(app) == "paint")
    before = app.current_grid().occupied.copy()
    _, target = _deep_cells(app.current_grid())  # open floor: paint shows as new cells
    page.mouse.click(*world_to_pixel(app, target))
    assert _wait(lambda: (app.current_grid().occupied & ~before).any())
    new = np.argwhere(app.current_grid().occupied & ~before)  # (iy, ix)
    centre = app.current_grid().cell_to_world(new[:, ::-1]).mean(axis=0)
    assert np.linalg.norm(centre - target) < 0.4, f"painted at {centre}, clicked {target}"
    page.screenshot(path=str(ARTIFACTS / "browser-paint.png"))


def _pick_mode(app, page, mode):
    _control_for(page, "Click mode").click()
    page.get_by_role("option", name=mode, exact=True).click()
    assert _wait(lambda: _mode(app) == mode)
    # The mode switches the page's drag between rect-select and the camera by a message
    # back to the page; the server cannot see when the page has applied it.
    page.wait_for_timeout(1000)


def _slow_drag(page, start_px, end_px, steps=24):
    """A left drag that spans many of the page's animation frames (a few per second in
    software rendering): pointer handling that runs per frame sees it whatever the load."""
    (x0, y0), (x1, y1) = start_px, end_px
    page.mouse.move(x0, y0)
    page.mouse.down()
    for f in np.linspace(0.0, 1.0, steps + 1)[1:]:
        page.mouse.move(x0 + f * (x1 - x0), y0 + f * (y1 - y0))
        page.wait_for_timeout(40)
    page.wait_for_timeout(300)
    page.mouse.up()


def test_a_drag_paints_the_dragged_rectangle_and_one_undo_takes_it_back(app, page):
    _pick_mode(app, page, "paint")
    grid = app.current_grid()
    before = grid.occupied.copy()
    # A square of open floor: inside the disc of the point farthest from every obstacle.
    from scipy import ndimage

    clearance = ndimage.distance_transform_edt(~before) * grid.resolution_m
    iy, ix = np.unravel_index(np.argmax(clearance), grid.shape)
    cx, cy = grid.cell_to_world((ix, iy))
    half = 0.6 * clearance[iy, ix]
    x0, x1, y0, y1 = cx - half, cx + half, cy - half, cy + half
    # from the top-left corner on the screen to the bottom-right one
    _slow_drag(page, world_to_pixel(app, (x0, y1)), world_to_pixel(app, (x1, y0)))
    assert _wait(lambda: (app.current_grid().occupied & ~before).sum() > 100)
    after = app.current_grid().occupied
    centers = grid.cell_to_world(np.stack(np.meshgrid(np.arange(grid.width), np.arange(grid.height)), axis=-1))
    margin = 0.1  # pixel rounding (one pixel is about 2 cm here) and half a cell

    def within(pad):
        return ((centers[..., 0] >= x0 - pad) & (centers[..., 0] <= x1 + pad)
                & (centers[..., 1] >= y0 - pad) & (centers[..., 1] <= y1 + pad))

    assert after[within(-margin)].all(), "cells inside the dragged rectangle were left free"
    assert not (after & ~before)[~within(margin)].any(), "cells outside the dragged rectangle were painted"
    time.sleep(2.0)  # the new map image: encoded by the raster pump, then decoded by the page
    page.screenshot(path=str(ARTIFACTS / "browser-drag-paint.png"))
    page.get_by_role("button", name="Undo edit").click()
    assert _wait(lambda: np.array_equal(app.current_grid().occupied, before))  # one rectangle, one undo
    # In view mode a drag over the same square tilts the camera (an upward drag: the
    # camera is straight overhead, so it can only tilt away) and paints nothing.
    _pick_mode(app, page, "view")
    client = next(iter(app.server.get_clients().values()))
    camera_before, look_at_before = np.array(client.camera.position), np.array(client.camera.look_at)
    _slow_drag(page, world_to_pixel(app, (x0, y0)), world_to_pixel(app, (x1, y1)))
    assert _wait(lambda: np.linalg.norm(np.array(client.camera.position) - camera_before) > 0.05)
    assert np.array_equal(app.current_grid().occupied, before)
    client.camera.look_at = look_at_before  # back to the opening view for the tests after this one
    client.camera.position = camera_before


def test_the_server_side_camera_reproduces_the_page_s_click_rays(app, page):
    # The drag geometry rests on projecting with the tab's camera as the server knows it;
    # a click carries the page's own ray, so the two can be compared.
    from workbench.ui.editing import CameraView

    _pick_mode(app, page, "view")
    clicks = []
    record = app.server.scene.on_click()(clicks.append)
    try:
        page.mouse.click(VIEWPORT["width"] * 0.3, VIEWPORT["height"] * 0.7)
        assert _wait(lambda: clicks)
    finally:
        app.server.scene.remove_click_callback(record)
    event = clicks[0]
    view = CameraView.of(event.client.camera)
    direction = view.ray_directions(np.asarray(event.screen_pos))
    np.testing.assert_allclose(direction / np.linalg.norm(direction), event.ray_direction, atol=2e-3)
    np.testing.assert_allclose(view.position, event.ray_origin, atol=1e-3)


def test_export_config_downloads_the_same_config(app, page):
    _open_folder(page, "Files")
    with page.expect_download(timeout=15_000) as info:
        page.get_by_role("button", name="Download config (TOML)").click()
    path = info.value.path()
    cfg = parse_toml(Path(path).read_text())
    assert config_to_dict(cfg) == config_to_dict(app.session.config)
    assert cfg.risk.lambda1 == app.session.config.risk.lambda1


def test_invalid_upload_shows_a_message_and_changes_nothing(app, page, tmp_path):
    before = config_to_dict(app.session.config)
    bad = tmp_path / "bad.toml"
    bad.write_text("[risk]\nlambda1 = -3.0\n")
    page.locator("input[type=file]").first.set_input_files(str(bad))
    page.get_by_text("out of range").first.wait_for(timeout=15_000)
    assert config_to_dict(app.session.config) == before
    assert app.session.alive and app.pump._thread.is_alive()
    page.screenshot(path=str(ARTIFACTS / "browser-bad-upload.png"))


def test_an_exception_in_a_callback_shows_in_the_page_and_nothing_stops(app, page):
    def crash(event):
        raise ZeroDivisionError("deliberate failure in a callback")

    button = app.server.gui.add_button("Crash test")
    button.on_click(app.guard(crash))
    page.get_by_role("button", name="Crash test").click()
    page.get_by_text("deliberate failure in a callback").first.wait_for(timeout=15_000)
    t = app.session.latest()[1].t_s
    app.session.step(2)
    assert _wait(lambda: app.session.latest()[1].t_s > t)  # the sim still runs
    assert app.pump._thread.is_alive() and app.session.alive
    page.get_by_role("button", name="Play").wait_for(timeout=5_000)  # the page still serves
    page.screenshot(path=str(ARTIFACTS / "browser-callback-error.png"))
    button.remove()


def test_dropdowns_switch_method_and_scenario(app, page):
    session = app.session
    page.get_by_text("Sim", exact=True).first.scroll_into_view_if_needed()
    _control_for(page, "Method").click()
    page.get_by_role("option", name="rrtstar-pid", exact=True).click()
    assert _wait(lambda: session.episode.method == "rrtstar-pid")
    _control_for(page, "Scenario / map").click()
    page.get_by_role("option", name="dynamic-crossing", exact=True).click()
    assert _wait(lambda: session.episode.scenario.name == "dynamic-crossing", timeout=30.0)
    goal = session.episode.scenario.goal_xy
    assert _wait(lambda: np.allclose(app.layers._handles["/markers/goal"].position[:2], goal))  # drawn
    assert app.pump.draw_errors == 0 and app.rasters.errors == 0
    time.sleep(2.0)  # the browser decodes the new map image asynchronously
    page.screenshot(path=str(ARTIFACTS / "browser-dropdowns.png"))
