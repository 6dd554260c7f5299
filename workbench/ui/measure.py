"""Measure the browser workbench's targets once, in real headless Chromium (not a test).

    python -m workbench.ui.measure startup              # `workbench serve` -> usable page
    python -m workbench.ui.measure throughput --seconds 20   # random-nav 60 x 60 m, all layers on
    python -m workbench.ui.measure throughput --methods ipc,ipc-no-adapt,rrtstar-pid,dwa-fixed   # compare mode
    python -m workbench.ui.measure throughput --methods ... --precomputed 10   # the UI alone: frames of a
                                                          # 10 s run computed first, then published at x1
    python -m workbench.ui.measure replan --density 0.25     # slider change -> new plan drawn
    python -m workbench.ui.measure soak --minutes 30         # memory, frame rate, errors over time

Each prints one JSON object. Needs /usr/bin/chromium and Playwright's Python package.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time

from workbench.ui.headless import CHROMIUM, browser_page, no_browser, serve_app


def measure_startup(extra: list[str]) -> dict:
    with browser_page() as page:
        page.goto("about:blank")
        t0 = time.monotonic()
        proc = subprocess.Popen(["workbench", "serve", "--port", "0", *extra],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            url = None
            for line in proc.stdout:
                m = re.search(r"(http://\S+)", line)
                if m and line.startswith("workbench:"):
                    url = m.group(1)
                    break
            t_url = time.monotonic() - t0
            page.goto(url)
            page.get_by_role("button", name="Play").wait_for(timeout=60_000)
            t_gui = time.monotonic() - t0
            page.screenshot(path="/dev/null" if os.name != "nt" else "NUL", type="png")
            t_frame = time.monotonic() - t0
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=10)
    return {"url_printed_s": round(t_url, 2), "usable_page_s": round(t_gui, 2), "first_frame_s": round(t_frame, 2)}


class PrecomputedRun:
    """The frames of a real lockstep run on random-nav, computed first and then published
    again tick by tick (looping): the session paces them as the live run's, so the page's
    update rate and the UI's CPU share are measured without the sims' work."""

    def __init__(self, methods: tuple[str, ...], sim_s: float, seed: int = 0):
        from workbench.sim.compare import LockstepEpisodes

        run = LockstepEpisodes("random-nav", methods, seed=seed)
        buffer: list = []
        run.frame_listener = buffer.append
        self._ticks = []
        for _ in range(int(sim_s * run.config.sim.planning_hz)):
            run.tick()
            self._ticks.append((tuple(buffer), run.frame()))
            buffer.clear()
        self.methods, self.config, self.scenario = run.methods, run.config, run.scenario
        self.grid, self.fields = run.grid, run.fields
        self.lane_cpu_s = dict.fromkeys(self.methods, 0.0)  # no sim work while publishing
        self.frame_listener = None
        self._frame = self._ticks[0][1]
        self._next = 0

    def submit(self, command) -> None:
        pass  # nothing to edit: the frames are fixed

    def apply_commands(self) -> None:
        pass

    def tick(self) -> None:
        controls, end = self._ticks[self._next % len(self._ticks)]
        self._next += 1
        for frame in controls:
            if self.frame_listener is not None:
                self.frame_listener(frame)
        self._frame = end

    def frame(self):
        return self._frame


def measure_throughput(seconds: float, speed: float, browser: bool = True, methods: tuple[str, ...] = (),
                       precomputed_s: float = 0.0) -> dict:
    from workbench.ui.session import default_episode_factory

    factory = default_episode_factory
    if precomputed_s > 0:
        canned = PrecomputedRun(methods or ("ipc",), precomputed_s)

        def factory(source, method, cfg, seed):
            return canned

    app = serve_app(factory, "random-nav")
    try:
        if methods and not precomputed_s:  # compare mode, as "Compare checked methods" starts it
            from workbench.sim.commands import SetMethods

            app.session.wait_ready()
            app.session.submit(SetMethods(tuple(methods)))
            deadline = time.monotonic() + 120.0
            while app.session.episode.methods != tuple(methods) and time.monotonic() < deadline:
                time.sleep(0.1)
        for box in app.panels.layer_boxes.values():  # every layer on, as a user would tick them
            box.value = True
        app.panels.field_choice.value = "Phi"
        app.session.set_speed(speed)
        with (browser_page() if browser else no_browser()) as page:
            received = [0]  # websocket messages the page received (viser sends one per window)

            def count_messages(ws) -> None:
                ws.on("framereceived", lambda _: received.__setitem__(0, received[0] + 1))

            if page is not None:
                page.on("websocket", count_messages)
                page.goto(app.url)
                page.get_by_role("button", name="Play").wait_for(timeout=60_000)
            else:
                app.session.wait_ready()
            app.session.play()
            time.sleep(2.0)  # past the first plan
            app.pump.reset_stats()
            ws0 = received[0]
            sim0, ticks0 = app.session.sim_cpu_s, app.session.tick_count
            lanes0 = dict(app.session.episode.lane_cpu_s)
            proc0, t0 = time.process_time(), time.monotonic()
            seq0, frame0 = app.session.latest()
            main0 = time.thread_time()  # this thread runs Playwright's client: not UI work
            if page is not None:
                page.wait_for_timeout(seconds * 1000)  # lets Playwright count the messages as they come
            else:
                time.sleep(seconds)
            wall = time.monotonic() - t0
            harness_cpu = time.thread_time() - main0
            ws1 = received[0]
            stats = app.pump.stats()
            sim_cpu = app.session.sim_cpu_s - sim0
            proc_cpu = time.process_time() - proc0
            seq1, frame1 = app.session.latest()
            ticks1 = app.session.tick_count
            lanes1 = dict(app.session.episode.lane_cpu_s)
            sim_s = frame1.t_s - frame0.t_s
            pace_note = app.compare.pace.content
    finally:
        app.stop()
    return {
        "scenario": "random-nav (60 x 60 m)",
        "speed": speed,
        "browser_connected": browser,
        "wall_s": round(wall, 1),
        "state_updates_per_s": round(stats["updates_per_s"], 1),
        "publish_periods_per_s": round(stats["periods_per_s"], 1),
        "frames_published_per_s": round((seq1 - seq0) / wall, 1),
        "browser_ws_messages_per_s": round((ws1 - ws0) / wall, 1) if browser else None,
        "sim_ticks_per_s": round((ticks1 - ticks0) / wall, 1),
        "sim_time_per_wall_s": round((frame1.t_s - frame0.t_s) / wall, 2),
        "frame_pump_cpu_fraction": round(stats["ui_cpu_fraction"], 3),
        "ui_cpu_fraction_excluding_sim": round((proc_cpu - sim_cpu - harness_cpu) / wall, 3),
        "playwright_client_cpu_fraction": round(harness_cpu / wall, 3),
        "sim_cpu_fraction": round(sim_cpu / wall, 3),
        "images_sent": app.layers.images_sent,
        "status": frame1.status,
        "methods": list(lanes1),
        # Each method's share of a core (its ticks in the sim thread), and what the page said.
        "method_cpu_fraction": {m: round((lanes1[m] - lanes0.get(m, 0.0)) / wall, 3) for m in lanes1},
        # ... and the CPU seconds it needs per sim second: above 1 in all, x1 needs more than a core.
        "method_cpu_s_per_sim_s": {m: round((lanes1[m] - lanes0.get(m, 0.0)) / sim_s, 3) if sim_s > 0 else None
                                   for m in lanes1},
        "page_pace_note": pace_note,
        "precomputed_frames": precomputed_s > 0,
    }


def measure_replan(density: float, repeats: int) -> dict:
    from workbench.sim.episode import Episode
    from workbench.sim.scenario import load_scenario

    def factory(source, method, cfg, seed):
        return Episode(load_scenario("random-nav", density=density, seed=seed), method, cfg, seed)

    app = serve_app(factory, "random-nav")
    latencies, plan_times = [], []
    try:
        with browser_page() as page:
            page.goto(app.url)
            page.get_by_role("button", name="Play").wait_for(timeout=60_000)
            page.get_by_text("Parameters", exact=True).first.click()
            page.get_by_text("Global planner (eq. 9-10)", exact=True).first.click()
            label = page.locator("label", has_text="goal_bias").first
            box = label.locator("xpath=ancestor::div[.//*[@role='slider']][1]").get_by_role("textbox")
            for k in range(repeats):
                value = 0.2 + 0.05 * k
                before = app.pump.drawn_plan_count
                box.fill(f"{value:.2f}")
                t0 = time.monotonic()
                box.press("Enter")
                deadline = t0 + 30.0
                while app.pump.drawn_plan_count == before and time.monotonic() < deadline:
                    time.sleep(0.002)
                latencies.append(round(app.pump.plan_drawn_at - t0, 3))
                plan_times.append(round(app.session.latest()[1].planning_time_s, 3))
                time.sleep(0.5)
    finally:
        app.stop()
    return {"density": density, "slider_to_new_plan_drawn_s": latencies, "planning_time_s": plan_times}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m workbench.ui.measure")
    sub = p.add_subparsers(dest="what", required=True)
    s = sub.add_parser("startup")
    s.add_argument("serve_args", nargs="*", help="extra `workbench serve` arguments")
    t = sub.add_parser("throughput")
    t.add_argument("--seconds", type=float, default=20.0)
    t.add_argument("--speed", type=float, default=1.0)
    t.add_argument("--no-browser", action="store_true", help="no tab connected (the server's own cost only)")
    t.add_argument("--methods", default="", help="comma-separated: compare these methods side by side (up to 4)")
    t.add_argument("--precomputed", type=float, default=0.0, metavar="SIM_S",
                   help="publish the frames of a SIM_S s run computed first (the UI's cost without the sims')")
    r = sub.add_parser("replan")
    r.add_argument("--density", type=float, default=0.25)
    r.add_argument("--repeats", type=int, default=3)
    k = sub.add_parser("soak", help="actions every few seconds; RSS, frame rate, exceptions, queues over time")
    k.add_argument("--minutes", type=float, default=30.0)
    k.add_argument("--every", type=float, default=5.0, help="seconds between actions (default 5)")
    k.add_argument("--sample", type=float, default=30.0, help="seconds between rows (default 30)")
    k.add_argument("--speed", type=float, default=10.0)
    k.add_argument("--seed", type=int, default=0)
    k.add_argument("--no-browser", action="store_true", help="no tab connected")
    args = p.parse_args(argv)
    if args.what == "soak":
        from workbench.ui.soak import run_soak, summary

        if args.no_browser or os.path.exists(CHROMIUM):
            rows = run_soak(args.minutes, args.every, args.sample, args.speed, browser=not args.no_browser,
                            seed=args.seed)
            print(json.dumps(summary(rows)))
            return 0
    if not os.path.exists(CHROMIUM):
        print(f"error: {CHROMIUM} is missing", file=sys.stderr)
        return 2
    if args.what == "startup":
        out = measure_startup(args.serve_args)
    elif args.what == "throughput":
        methods = tuple(m for m in args.methods.split(",") if m)
        out = measure_throughput(args.seconds, args.speed, browser=not args.no_browser, methods=methods,
                                 precomputed_s=args.precomputed)
    else:
        out = measure_replan(args.density, args.repeats)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
