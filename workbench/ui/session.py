"""The UI-side session: one episode, the thread that runs it in sim time, the latest frame.

The sim thread owns the episode. UI callbacks only call :meth:`Session.submit` (which
forwards a command to the episode's thread-safe queue) or the transport controls
(play, pause, step, speed); they never touch episode state. The frame pump reads
:meth:`Session.latest` whenever it likes and draws only frames it has not drawn yet::

    session = Session(make_episode, source="random-nav", method="ipc", config=Config())
    session.start()                     # sim thread; paused until play()
    session.play(); session.set_speed(2.0)
    session.submit(SetParam("risk.lambda1", 2.0))
    seq, frame = session.latest()
    session.close()

``make_episode(source, method, config, seed)`` builds the episode; tests pass a fake
one, :func:`default_episode_factory` builds the real closed loop (a
``workbench.sim.compare.LockstepEpisodes``: one method's episode, or several side by side).

Frames come at the episode's control rate, not only once per planning tick: an episode
with a ``frame_listener`` attribute hands the session a frame after every control step
(50 Hz sim time), and the session holds each one back until wall time catches up with
its sim time at the chosen speed. A tick's physics therefore runs spread over its
period, and the pose changes between planning ticks reach the page. Every published
frame's telemetry is also kept for the plots (:meth:`Session.pop_samples`), so a plot
misses no control step even when the pump draws only the newest frame.

While a tree planner searches (in the sim thread), each tree it reports is published
at once as the last frame with that tree in place, so the page shows the tree growing
before the new path arrives (:func:`workbench.core.planning.pipeline.tree_progress`).
"""

from __future__ import annotations

import dataclasses
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from workbench.config import Config, config_to_dict, get_value, with_value
from workbench.core.navigation.registry import method_spec
from workbench.core.planning.pipeline import tree_progress
from workbench.errors import InputError
from workbench.sim.commands import Frame, LoadScenario, Reset, SetConfig, SetMethod, SetParam

# One planning period of sim time per tick (the episode's 20 Hz planning rate).
TICK_S = 0.05
# A frame more than this late (a slow plan, an overloaded machine) restarts the pacing
# from now instead of rushing the backlog through.
MAX_LAG_S = TICK_S
SPEED_MIN, SPEED_MAX = 0.25, 10.0

DEFAULT_SCENARIO = "known-static"
# Settings only the page uses (the Run PSO button); the running episode never needs them,
# so changing one must not disturb the run.
UI_ONLY_SECTIONS = ("pso",)


def default_episode_factory(source: str, method: str, config: Config, seed: int):
    """The real closed loop for a scenario name or file: one method's episode, which a
    SetMethods command turns into several side by side (workbench.sim.compare; imported
    late on purpose: the UI tests run with a fake episode and must not need the sim stack)."""
    from workbench.sim.compare import LockstepEpisodes

    return LockstepEpisodes(source, (method,), config, seed)


@dataclass(frozen=True)
class Notice:
    """Something the page should show once as a notification."""

    title: str
    body: str
    error: bool = True


class Session:
    """Owns the episode and its sim thread; the UI talks to it only through this API."""

    def __init__(
        self,
        make_episode: Callable,
        source: str = DEFAULT_SCENARIO,
        method: str = "ipc",
        config: Config | None = None,
        seed: int = 0,
        speed: float = 1.0,
    ):
        self._make_episode = make_episode
        self.source = source
        self.method = method
        self.seed = seed
        self._config = config or Config()
        # Built by the sim thread on start(), so the page can load while it builds.
        self.episode = None
        self.build_error: str | None = None
        self._ready = threading.Event()
        self._early: list = []  # commands submitted before the episode exists
        self._speed = _clamp_speed(speed)
        self._playing = False
        self._pending_steps = 0
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._seq = 0
        self._frame: Frame | None = None
        self._notices: deque[Notice] = deque(maxlen=50)
        self._commands_pending = False
        self._samples: deque[tuple[float, dict]] = deque(maxlen=10_000)
        self._pace: tuple[float, float, float] | None = None  # (wall_s, sim_s, speed) anchor
        self.tick_count = 0
        self.tick_errors = 0
        self.sim_cpu_s = 0.0  # CPU time of the sim thread (to tell UI work from sim work)

    # --- lifecycle -------------------------------------------------------------------
    def start(self) -> Session:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="workbench-sim", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def wait_ready(self, timeout_s: float = 60.0) -> bool:
        """Block until the episode is built (True) or building failed / timed out (False)."""
        self._ready.wait(timeout_s)
        return self.episode is not None

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # --- transport -------------------------------------------------------------------
    @property
    def playing(self) -> bool:
        return self._playing

    @property
    def speed(self) -> float:
        return self._speed

    def play(self) -> None:
        self._pace = None  # sim time restarts from the wall time of this press
        self._playing = True
        self._wake.set()

    def pause(self) -> None:
        self._playing = False

    def step(self, ticks: int = 1) -> None:
        """Advance ``ticks`` planning periods, then stay paused."""
        with self._lock:
            self._playing = False
            self._pending_steps += max(int(ticks), 0)
        self._wake.set()

    def set_speed(self, speed: float) -> None:
        self._speed = _clamp_speed(speed)
        self._wake.set()

    def reset(self) -> None:
        self.submit(Reset())
        self._refresh_when_paused()

    # --- config and commands -----------------------------------------------------------
    @property
    def config(self) -> Config:
        """The config the UI last sent (validated); the episode applies it between ticks."""
        return self._config

    def set_param(self, path: str, value) -> Config:
        """Validate one leaf change here (so a bad value changes nothing) and send it."""
        cfg = with_value(self._config, path, value)
        self._config = cfg
        if path.split(".")[0] not in UI_ONLY_SECTIONS:
            self.submit(SetParam(path, get_value(cfg, path)))
        return cfg

    def set_config(self, cfg: Config, as_edits: bool = False) -> None:
        """Replace the whole config (SetConfig: the episode restarts its run), or with
        ``as_edits`` send only the changed leaves as SetParam (tuned gains apply live)."""
        if not isinstance(cfg, Config):
            raise InputError("set_config needs a workbench.config.Config")
        if not as_edits:
            self._config = cfg
            self.submit(SetConfig(cfg))
            return
        for path in changed_leaves(self._config, cfg):
            self.set_param(path, get_value(cfg, path))

    def set_method(self, name: str) -> None:
        method_spec(name)  # InputError naming the valid ones
        self.method = name
        self.submit(SetMethod(name))

    def load_scenario(self, source: str) -> None:
        self.source = source
        self.submit(LoadScenario(source))

    def submit(self, command) -> None:
        """Queue a command for the episode (thread-safe; applied between ticks)."""
        with self._lock:
            episode = self.episode
            if episode is None:
                self._early.append(command)
        if episode is not None:
            episode.submit(command)
        self._refresh_when_paused()

    def _refresh_when_paused(self) -> None:
        # While paused the sim thread still applies commands, so edits show at once.
        self._commands_pending = True
        self._wake.set()

    # --- frames and notices ----------------------------------------------------------
    def latest(self) -> tuple[int, Frame | None]:
        """(sequence number, newest frame; None until the episode is built). The number
        grows by one per published frame."""
        with self._lock:
            return self._seq, self._frame

    def pop_samples(self) -> list[tuple[float, dict]]:
        """(t_s, telemetry) of every frame published since the last call, oldest first."""
        out = []
        while self._samples:
            out.append(self._samples.popleft())
        return out

    def notify(self, title: str, body: str, error: bool = True) -> None:
        self._notices.append(Notice(title, body, error))

    def pop_notices(self) -> list[Notice]:
        out = []
        while self._notices:
            out.append(self._notices.popleft())
        return out

    def wait_for(self, predicate: Callable[[Frame], bool], timeout_s: float = 5.0) -> Frame | None:
        """Block until the newest frame satisfies ``predicate`` (for tests and scripts)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            _, frame = self.latest()
            if frame is not None and predicate(frame):
                return frame
            time.sleep(0.01)
        return None

    # --- the sim thread ------------------------------------------------------------------
    def _publish(self) -> None:
        self._publish_frame(self.episode.frame())

    def _publish_frame(self, frame: Frame, sample: bool = True) -> None:
        with self._lock:
            if frame is self._frame:
                return  # nothing new (a finished run keeps its last frame): no redraw
            self._frame = frame
            self._seq += 1
        if sample:
            self._samples.append((frame.t_s, frame.telemetry))

    def _on_partial_tree(self, edges) -> None:
        """A tree planner's tree so far (sim thread, mid-plan): the last frame with it."""
        frame = self._frame
        if frame is None:
            return
        tree = np.array(edges, dtype=float).reshape(-1, 2, 2)  # a copy: frames are never mutated
        tree.setflags(write=False)
        self._publish_frame(dataclasses.replace(frame, tree_edges=tree), sample=False)

    def _on_control_frame(self, frame: Frame) -> None:
        """The episode's frame listener (sim thread, inside a tick): pace, then publish."""
        self._hold_until(frame.t_s)
        self._publish_frame(frame)

    def _hold_until(self, t_s: float) -> None:
        """Sleep until wall time reaches sim time ``t_s`` at the current speed (while
        playing; a step or a pause runs without waiting)."""
        now = time.monotonic()
        pace = self._pace
        if pace is None or pace[2] != self._speed or t_s < pace[1]:
            self._pace = (now, t_s, self._speed)  # first frame, a new speed, or a reset
            return
        due = pace[0] + (t_s - pace[1]) / pace[2]
        if now - due > MAX_LAG_S:
            self._pace = (now, t_s, self._speed)
            return
        # Woken early by commands; stop waiting on pause, stop, play or a new speed.
        while due > now and self._playing and self._pace is pace and self._speed == pace[2]:
            if self._stop.is_set():
                return
            self._wake.wait(timeout=due - now)
            self._wake.clear()
            now = time.monotonic()

    def _apply_while_paused(self) -> None:
        """Apply queued commands without advancing sim time, if the episode can."""
        apply = getattr(self.episode, "apply_commands", None)
        if apply is None or not self._commands_pending:
            return
        self._commands_pending = False
        try:
            apply()
        finally:
            self._publish()  # a refused edit still leaves the others applied

    def _build(self) -> None:
        """Build the episode (first start, or a LoadScenario after a failed build)."""
        with self._lock:
            early, self._early = self._early, []
        for c in early:  # a scenario chosen before the first one was built wins
            if isinstance(c, LoadScenario):
                self.source = c.source
        rest = [c for c in early if not isinstance(c, LoadScenario)]
        try:
            episode = self._make_episode(self.source, self.method, self._config, self.seed)
        except Exception as exc:  # noqa: BLE001
            self.build_error = _one_line(exc) if not isinstance(exc, InputError) else str(exc)
            self.notify("Cannot load scenario", self.build_error)
            self._ready.set()
            return
        for c in rest:
            episode.submit(c)
        if hasattr(episode, "frame_listener"):
            episode.frame_listener = self._on_control_frame
        with self._lock:
            self.episode = episode
            self.build_error = None
            late, self._early = self._early, []
        for c in late:
            episode.submit(c)
        self._commands_pending = bool(rest or late)
        self._publish()
        self._ready.set()

    def _run(self) -> None:
        with tree_progress(self._on_partial_tree):  # every plan of this thread shows its tree
            self._run_loop()

    def _run_loop(self) -> None:
        cpu0 = time.thread_time()
        self._build()
        while not self._stop.is_set():
            self.sim_cpu_s = time.thread_time() - cpu0
            if self.episode is None:  # building failed: wait for another scenario
                self._wake.wait(timeout=0.1)
                self._wake.clear()
                if any(isinstance(c, LoadScenario) for c in list(self._early)):
                    self._build()
                continue
            with self._lock:
                stepping = self._pending_steps > 0
                if stepping:
                    self._pending_steps -= 1
            if not (self._playing or stepping):
                self._wake.wait(timeout=0.1)
                self._wake.clear()
                self._guarded(self._apply_while_paused)
                self._pace = None
                continue
            self._commands_pending = False  # the tick applies them
            before = self.episode.frame()
            try:
                self.episode.tick()
                self.tick_count += 1
            except InputError as exc:  # a refused edit: say so, the run goes on
                self.notify("Edit refused", str(exc))
            except Exception as exc:  # noqa: BLE001
                # A failing tick would fail again at once: pause and let the user act.
                self.tick_errors += 1
                self.notify("Simulation error", _one_line(exc))
                traceback.print_exc()
                self._playing = False
                self._guarded(self._publish)
                continue
            frame = self.episode.frame()
            if not stepping and before is not None and frame.t_s == before.t_s:
                self._wake.wait(timeout=TICK_S / self._speed)  # the run is over: no sim time to pace
                self._wake.clear()
            elif not stepping:
                self._hold_until(frame.t_s)  # the tick's last frame is due at its end time
            self._guarded(self._publish)

    def _guarded(self, fn) -> bool:
        try:
            fn()
            return True
        except InputError as exc:  # a refused edit (start inside a wall, ...): say so
            self.notify("Edit refused", str(exc))
            return False
        except Exception as exc:  # noqa: BLE001  # the sim thread must survive anything a tick raises
            self.tick_errors += 1
            self.notify("Simulation error", _one_line(exc))
            traceback.print_exc()
            return False


def changed_leaves(old: Config, new: Config) -> list[str]:
    """Dotted paths of the leaves that differ between two configs."""
    a, b = config_to_dict(old), config_to_dict(new)
    return [f"{section}.{key}" for section in b for key in b[section] if a[section][key] != b[section][key]]


def _clamp_speed(speed: float) -> float:
    return float(min(max(float(speed), SPEED_MIN), SPEED_MAX))


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"
