"""The events panel in real headless Chromium: a method whose plans fail says why.

rrtstar-pid with its search capped at 5 iterations waits at the start of known-static
while every plan fails ("no path found (iteration cap reached, ...)"); the Events
folder lists every attempt with its outcome and reason, newest first.
"""

from __future__ import annotations

import re

import pytest
from chromium import ARTIFACTS, require_chromium
from test_browser import _wait

from workbench.config import Config, with_value

pytestmark = pytest.mark.browser
require_chromium()

# A search too short to find a path: every plan fails, with its reason.
SERVE = ("known-static", "rrtstar-pid", with_value(Config(), "global_planner.max_iterations", 5))  # conftest: app


def _event_rows(page) -> list[str]:
    """The rows of the Events table as the page shows them, top (newest) first."""
    table = page.locator("table", has=page.locator("th", has_text="detail")).first
    return [r.inner_text() for r in table.locator("tbody tr").all()]


def test_failed_plans_show_with_their_reasons_newest_first(app, page):
    session = app.session
    session.play()
    # The first attempt fails at t = 0, the retries after 1 s and 3 s (a growing pause).
    assert _wait(lambda: sum("global failed" in e.text for e in session.latest()[1].events) >= 2, timeout=60.0)
    session.pause()
    page.get_by_text("Events", exact=True).first.scroll_into_view_if_needed()
    assert _wait(lambda: sum("global failed" in r for r in _event_rows(page)) >= 2, timeout=20.0), _event_rows(page)
    rows = _event_rows(page)
    failed = [r for r in rows if "global failed" in r]
    assert all("no path found (iteration cap reached" in r for r in failed)
    assert any("plan attempt" in r and "global (initial)" in r for r in rows)
    times = [float(re.match(r"\s*([\d.]+)", r).group(1)) for r in rows]
    assert times == sorted(times, reverse=True)  # newest first
    page.screenshot(path=str(ARTIFACTS / "browser-events.png"))
