"""A soak of the browser workbench: hours of use compressed into minutes, with the
process's memory, the page's frame rate, exceptions and queue depths sampled as it goes.

    python -m workbench.ui.measure soak --minutes 30            # random-nav at x10, one headless tab
    python -m workbench.ui.measure soak --minutes 2 --no-browser

Every ``every_s`` seconds one action, in turn: reset, paint a brush disc at a random
free place, move a slider (risk.lambda1), undo, switch the method, as a user would click
them (through the same session calls the panels make). Random choices come from one
seeded Generator. A row is printed every ``sample_s`` seconds; the summary compares the
RSS at 2 minutes (after the caches and the first plans have settled) with the end.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np

SETTLED_S = 120.0  # growth is measured from here: first plans, caches and JIT-like warm-up done
METHODS = ("ipc", "rrtstar-pid", "dwa-fixed", "hybrid-astar-mpc")


@dataclass
class SoakRow:
    t_s: float
    rss_mb: float
    updates_per_s: float  # frames the pump drew per second since the last row
    exceptions: int  # pump and raster errors and failed actions, since the start
    command_queue: int  # commands waiting for the episode
    sample_queue: int  # plot samples waiting for the pump
    actions: int


def rss_mb() -> float:
    """Resident set size of this process, from /proc (what the OOM killer counts)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


class Actions:
    """The cycle of user actions, each through the session as the panels call it."""

    def __init__(self, app, rng: np.random.Generator):
        self.app, self.rng = app, rng
        self.count = 0
        self.failed = 0
        self._cycle = (self.reset, self.paint, self.slider, self.undo, self.method)

    def next(self) -> None:
        action = self._cycle[self.count % len(self._cycle)]
        self.count += 1
        try:
            action()
        except Exception as exc:  # noqa: BLE001  # counted and shown: a soak reports, it does not stop
            self.failed += 1
            print(f"soak: {action.__name__} failed: {type(exc).__name__}: {exc}", file=sys.stderr)

    def reset(self) -> None:
        self.app.session.reset()

    def paint(self) -> None:
        from workbench.ui.editing import click_command

        grid = self.app.current_grid()
        free = np.argwhere(~grid.occupied)
        iy, ix = free[self.rng.integers(len(free))]
        xy = grid.cell_to_world((ix, iy))
        self.app.session.submit(click_command("paint", grid, xy, brush_m=float(self.rng.uniform(0.2, 0.8))))

    def slider(self) -> None:
        self.app.session.set_param("risk.lambda1", round(float(self.rng.uniform(0.5, 3.0)), 2))

    def undo(self) -> None:
        from workbench.sim.commands import Undo

        self.app.session.submit(Undo())

    def method(self) -> None:
        self.app.session.set_method(METHODS[(self.count // len(self._cycle)) % len(METHODS)])


def run_soak(minutes: float, every_s: float = 5.0, sample_s: float = 30.0, speed: float = 10.0,
             browser: bool = True, seed: int = 0, scenario: str = "random-nav", warmup_s: float = 0.0,
             out=sys.stderr) -> list[SoakRow]:
    """Run the soak; the rows, one per ``sample_s`` (and one at the start and the end).
    With ``warmup_s`` the actions start that long before the first row (caches filled,
    every method built once), and the rows' times count from the end of the warm-up."""
    from workbench.ui.headless import browser_page, no_browser, serve_app
    from workbench.ui.session import default_episode_factory

    app = serve_app(default_episode_factory, scenario)
    rows: list[SoakRow] = []
    try:
        app.session.set_speed(speed)
        with (browser_page() if browser else no_browser()) as page:
            if page is not None:
                page.goto(app.url)
                page.get_by_role("button", name="Play").wait_for(timeout=60_000)
            if not app.session.wait_ready(120.0):
                raise RuntimeError(app.session.build_error or "the scenario did not load")
            app.session.play()
            actions = Actions(app, np.random.default_rng(seed))
            warm_end = time.monotonic() + warmup_s
            while time.monotonic() < warm_end:
                actions.next()
                _wait(page, min(every_s, max(warm_end - time.monotonic(), 0.0)))
            t0 = time.monotonic()
            end = t0 + minutes * 60.0
            next_action, next_sample = t0 + every_s, t0
            drawn_before, sampled_at = app.pump.drawn, t0
            print(f"{'t_s':>7} {'rss_mb':>8} {'updates/s':>9} {'exceptions':>10} {'commands':>8} "
                  f"{'samples':>7} {'actions':>7}", file=out, flush=True)
            while True:
                now = time.monotonic()
                if now >= next_sample or now >= end:
                    drawn = app.pump.drawn
                    row = SoakRow(
                        t_s=round(now - t0, 1), rss_mb=round(rss_mb(), 1),
                        updates_per_s=round((drawn - drawn_before) / max(now - sampled_at, 1e-9), 1),
                        exceptions=app.pump.draw_errors + app.rasters.errors + actions.failed,
                        command_queue=_queue_depth(app.session.episode), sample_queue=len(app.session._samples),
                        actions=actions.count)
                    rows.append(row)
                    print(f"{row.t_s:7.1f} {row.rss_mb:8.1f} {row.updates_per_s:9.1f} {row.exceptions:10d} "
                          f"{row.command_queue:8d} {row.sample_queue:7d} {row.actions:7d}", file=out, flush=True)
                    drawn_before, sampled_at = drawn, now
                    next_sample += sample_s
                    if now >= end:
                        break
                if now >= next_action:
                    actions.next()
                    next_action += every_s
                _wait(page, max(min(next_action, next_sample, end) - time.monotonic(), 0.0))
    finally:
        app.stop()
    return rows


def _wait(page, seconds: float) -> None:
    if page is not None:
        page.wait_for_timeout(seconds * 1000)  # keeps the page's event loop serviced
    else:
        time.sleep(seconds)


def _queue_depth(episode) -> int:
    q = getattr(episode, "_queue", None)
    return q.qsize() if q is not None else 0


def slope_mb_per_min(rows: list[SoakRow], from_s: float = 0.0) -> float:
    """Least-squares slope of the RSS over the rows from ``from_s`` on."""
    t = np.array([r.t_s for r in rows if r.t_s >= from_s])
    rss = np.array([r.rss_mb for r in rows if r.t_s >= from_s])
    if len(t) < 2:
        return float("nan")
    return float(np.polyfit(t / 60.0, rss, 1)[0])


def summary(rows: list[SoakRow], settled_s: float = SETTLED_S) -> dict:
    settled = min(rows, key=lambda r: abs(r.t_s - settled_s))
    last = rows[-1]
    rates = [r.updates_per_s for r in rows[1:]]
    return {
        "minutes": round(last.t_s / 60.0, 2),
        "rss_start_mb": rows[0].rss_mb,
        f"rss_at_{settled.t_s:g}s_mb": settled.rss_mb,
        "rss_end_mb": last.rss_mb,
        "growth_after_settled_pct": round(100.0 * (last.rss_mb - settled.rss_mb) / settled.rss_mb, 1),
        "slope_after_settled_mb_per_min": round(slope_mb_per_min(rows, settled.t_s), 2),
        "updates_per_s_mean": round(float(np.mean(rates)), 1) if rates else None,
        "updates_per_s_min": round(float(np.min(rates)), 1) if rates else None,
        "exceptions": last.exceptions,
        "actions": last.actions,
        "max_command_queue": max(r.command_queue for r in rows),
        "max_sample_queue": max(r.sample_queue for r in rows),
    }


def rows_as_dicts(rows: list[SoakRow]) -> list[dict]:
    return [asdict(r) for r in rows]
