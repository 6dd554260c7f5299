"""Real headless Chromium for the browser tests (Debian's /usr/bin/chromium via Playwright).

A browser test module calls ``require_chromium()`` at import (it skips the module with
a reason when Chromium or Playwright is missing) and names what to serve in ``SERVE =
(source[, method[, config]])``; the ``app`` fixture of ``conftest.py`` serves it (``serving``) and
its ``page`` fixture opens it in Chromium.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import pytest

from workbench.ui.headless import ARGS, CHROMIUM, VIEWPORT

ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"


def require_chromium():
    """Playwright's sync API, or skip the calling module when Chromium or Playwright is missing."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium)", allow_module_level=True)
    return pytest.importorskip("playwright.sync_api", reason="Playwright's Python package is not installed")


@contextlib.contextmanager
def chromium_context(profile_dir: Path):
    """One headless Chromium profile; its pages share it as a user's tabs do."""
    playwright_sync = require_chromium()
    ARTIFACTS.mkdir(exist_ok=True)
    with playwright_sync.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(str(profile_dir), executable_path=CHROMIUM, headless=True,
                                                   args=ARGS, viewport=VIEWPORT, accept_downloads=True)
        try:
            yield ctx
        finally:
            ctx.close()


def open_workbench(ctx, url: str):
    """A new tab of ``ctx`` on ``url``, once the workbench's GUI is connected."""
    pg = ctx.new_page()
    pg.goto(url)
    # The GUI appears only once the websocket is up: a visible button means connected.
    pg.get_by_role("button", name="Play").wait_for(timeout=30_000)
    return pg


@contextlib.contextmanager
def chromium_page(url: str, profile_dir: Path):
    """A Chromium page on ``url`` once the workbench's GUI is connected."""
    with chromium_context(profile_dir) as ctx:
        yield open_workbench(ctx, url)


@contextlib.contextmanager
def serving(source: str, method: str = "ipc", config=None, *, seed: int = 0, speed: float = 1.0, **app_options):
    """The real workbench (closed loop, paused) on ``source`` with ``method`` (and ``config``, ``seed``,
    ``speed``), on a free port; ``app_options`` go to WorkbenchApp (``tuner``, ``recordings_dir``,
    ``play_on_connect``, ...)."""
    from workbench.ui.app import WorkbenchApp
    from workbench.ui.session import Session, default_episode_factory

    session = Session(default_episode_factory, source=source, method=method, config=config, seed=seed, speed=speed)
    app = WorkbenchApp(session, host="127.0.0.1", port=0, **app_options).start()
    try:
        assert session.wait_ready(60.0), session.build_error
        yield app
    finally:
        app.stop()
