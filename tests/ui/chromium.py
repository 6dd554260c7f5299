"""Real headless Chromium for the browser tests (Debian's /usr/bin/chromium via Playwright).

A browser test module calls ``require_chromium()`` at import (it skips the module with
a reason when Chromium or Playwright is missing) and defines a module-scoped ``app``
fixture; the ``page`` fixture of ``conftest.py`` opens that app in Chromium.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"
VIEWPORT = {"width": 1280, "height": 800}
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run"]


def require_chromium():
    """Playwright's sync API, or skip the calling module when Chromium or Playwright is missing."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium)", allow_module_level=True)
    return pytest.importorskip("playwright.sync_api", reason="Playwright's Python package is not installed")


@contextlib.contextmanager
def chromium_page(url: str, profile_dir: Path):
    """A Chromium page on ``url`` once the workbench's GUI is connected."""
    playwright_sync = require_chromium()
    ARTIFACTS.mkdir(exist_ok=True)
    with playwright_sync.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(str(profile_dir), executable_path=CHROMIUM, headless=True,
                                                   args=ARGS, viewport=VIEWPORT, accept_downloads=True)
        pg = ctx.new_page()
        pg.goto(url)
        # The GUI appears only once the websocket is up: a visible button means connected.
        pg.get_by_role("button", name="Play").wait_for(timeout=30_000)
        try:
            yield pg
        finally:
            ctx.close()
