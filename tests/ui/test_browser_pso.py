"""PSO from the page in real headless Chromium: presets, progress with ETA, Stop = cancelled, apply the best so far."""

from __future__ import annotations

import re

import pytest
from chromium import ARTIFACTS, require_chromium
from test_browser import _wait

pytestmark = pytest.mark.browser
require_chromium()

SERVE = ("known-static", "rrtstar-pid")  # the `app` fixture's (source, method): tests/ui/conftest.py


def _done(page) -> int:
    m = re.search(r"([\d,]+) / ([\d,]+) evaluations", page.locator("body").inner_text())
    return int(m.group(1).replace(",", "")) if m else -1


def test_a_stopped_pso_reports_cancelled_and_offers_its_best(app, page):
    session = app.session
    page.get_by_text("PSO tuning", exact=True).first.click()
    page.get_by_role("button", name="Quick (6 × 10)").click()
    assert _wait(lambda: (session.config.pso.particles, session.config.pso.iterations) == (6, 10))
    assert _wait(lambda: "6 × 10: 264 simulated runs" in page.locator("body").inner_text())
    # A tiny swarm that would run for minutes: 2 particles x 4 references per step.
    session.set_param("pso.particles", 2)
    session.set_param("pso.iterations", 40)
    page.get_by_role("button", name="Run PSO").click()
    # The initial swarm (8 runs) has a best; stop in the first iteration.
    assert _wait(lambda: _done(page) >= 10, timeout=120.0), page.locator("body").inner_text()
    text = page.locator("body").inner_text()
    assert re.search(r"/ 328 evaluations \([\d.]+ %\) · .* elapsed · ETA [\d.]+ (s|min|h) · best J so far", text), text
    page.get_by_role("button", name="Stop PSO").click()
    assert _wait(lambda: "PSO cancelled after" in page.locator("body").inner_text(), timeout=30.0)
    body = page.locator("body").inner_text()
    assert "Failed" not in body and "Invalid input" not in body
    apply = page.get_by_role("button", name="Apply best so far")
    assert _wait(apply.is_enabled)
    best_cfg, _ = app.panels.pso._best
    page.screenshot(path=str(ARTIFACTS / "browser-pso-cancelled.png"))
    apply.click()
    assert _wait(lambda: "Applied the best so far" in page.locator("body").inner_text())
    assert session.config.pid == best_cfg.pid  # the tuned gains of rrtstar-pid's controller are in force
