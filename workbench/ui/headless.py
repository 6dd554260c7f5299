"""A workbench on a free port and a headless Chromium tab, for the measurement commands.

Debian's Chromium (``apt-get install chromium``) driven by Playwright's Python package,
with the flags that run it without a GPU or a sandbox and keep it off the network.
"""

from __future__ import annotations

import tempfile
from contextlib import contextmanager

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run"]
VIEWPORT = {"width": 1280, "height": 800}


@contextmanager
def browser_page():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True, args=ARGS,
                                                   viewport=VIEWPORT)
        try:
            yield ctx.new_page()
        finally:
            ctx.close()


def serve_app(factory, source: str):
    """The workbench on ``source`` with episodes from ``factory``, started on a free port."""
    from workbench.ui.app import WorkbenchApp
    from workbench.ui.session import Session

    session = Session(factory, source=source)
    return WorkbenchApp(session, host="127.0.0.1", port=0).start()


@contextmanager
def no_browser():
    """Stands in for :func:`browser_page` when no tab is to connect."""
    yield None
