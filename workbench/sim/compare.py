"""Several methods on one world, in lockstep: the episodes of a side-by-side comparison.

Every method gets its own :class:`~workbench.sim.episode.Episode` built from the same
scenario object (map, start, goal, movers), config and seed, so each one's run is the
run ``workbench run --method M --seed N`` makes. One :meth:`LockstepEpisodes.tick`
ticks all of them, so they always stand at the same sim time; a slow machine slows
the tick, never one method against another. Commands are queued here and handed to
every episode before any of them ticks, so an edit (paint, erase, a mover, start or
goal, a parameter, a config) lands in every episode in the same planning period::

    run = LockstepEpisodes("unknown-intrusion", ("ipc", "rrtstar-pid"), Config(), seed=3)
    run.submit(PaintCells((50,), (70,)))     # thread-safe; applied to all before the next tick
    run.tick()
    frame = run.frame()                      # a LockstepFrame: frame.lanes[i] is method i's Frame
    results = run.run_to_end()               # one EpisodeResult per method

It offers the episode's interface (``submit``, ``apply_commands``, ``tick``, ``frame``,
``frame_listener``, ``config``, ``grid``, ...), so the browser session runs it as it
runs one episode; with a single method its frames are that episode's own frames.
A :class:`~workbench.sim.commands.SetMethods` command changes the compared methods
(every episode restarts at t = 0 on the current, edited scenario).
"""

from __future__ import annotations

import dataclasses
import gc
import queue
import time
from dataclasses import dataclass

from workbench.config import Config
from workbench.core.navigation.registry import method_spec
from workbench.errors import InputError
from workbench.sim import commands as cmd
from workbench.sim.episode import Episode, EpisodeResult
from workbench.sim.scenario import Scenario, load_scenario

# The page draws at most this many methods at once (four colours stay apart on a map).
MAX_COMPARED = 4


def check_methods(names, at_most: int | None = None) -> tuple[str, ...]:
    """The method names as registered, refusing unknown or repeated ones (and more than
    ``at_most``)."""
    out = tuple(method_spec(str(n).strip()).name for n in names)
    if not out:
        raise InputError("compare: choose at least one method")
    if len(set(out)) != len(out):
        raise InputError(f"compare: a method is listed twice ({', '.join(out)})")
    if at_most is not None and len(out) > at_most:
        raise InputError(f"compare: at most {at_most} methods at once, got {len(out)}")
    return out


@dataclass(frozen=True, eq=False)
class LockstepFrame(cmd.Frame):
    """The first method's Frame (so shared layers and readers of one frame keep working)
    plus every method's own Frame at the same sim time in ``lanes``. ``t_s`` is the shared
    sim time (the latest of the lanes: a finished method's frame stays at its end), and
    ``status`` is "running" while any method runs."""

    lanes: tuple = ()
    methods: tuple = ()


def combine_frames(methods: tuple[str, ...], lanes: tuple) -> LockstepFrame:
    first = lanes[0]
    shared = {f.name: getattr(first, f.name) for f in dataclasses.fields(cmd.Frame)}
    running = any(f.status == "running" for f in lanes)
    shared.update(
        t_s=max(f.t_s for f in lanes),
        status="running" if running else first.status,
        plan_count=sum(f.plan_count for f in lanes),
        # Each method's telemetry under its name, for plots that overlay one signal.
        telemetry={**first.telemetry, "lanes": {m: f.telemetry for m, f in zip(methods, lanes)}},
    )
    return LockstepFrame(**shared, lanes=tuple(lanes), methods=tuple(methods))


class LockstepEpisodes:
    """One episode per method on one scenario, ticked together."""

    def __init__(self, scenario: Scenario | str, methods=("ipc",), config: Config | None = None, seed: int = 0,
                 display: bool = True):
        self._queue: queue.Queue = queue.Queue()
        self.seed = int(seed)
        self.display = display
        self._config = config or Config()
        self._listener = None
        self._pending: list[list] = []  # each lane's control frames of the tick under way
        self.episodes: tuple[Episode, ...] = ()
        self.lane_cpu_s: dict[str, float] = {}  # CPU time of each method's ticks (this thread)
        scenario = load_scenario(scenario, seed=self.seed) if isinstance(scenario, str) else scenario
        self._build(check_methods(methods), scenario)

    def _build(self, methods: tuple[str, ...], scenario: Scenario) -> None:
        # One scenario object for all: a generated map (random-nav) is made once.
        # The config is the one the episodes hold now (slider edits, uploads included).
        config = self.episodes[0].config if self.episodes else self._config
        self.episodes = tuple(Episode(scenario, m, config, self.seed, self.display) for m in methods)
        # The old episodes' pymunk spaces and fields sit in reference cycles: collect them
        # now, or a session that switches methods often grows by an episode per switch.
        gc.collect()
        self.methods = tuple(ep.method for ep in self.episodes)
        self.lane_cpu_s = dict.fromkeys(self.methods, 0.0)
        self._pending = [[] for _ in self.episodes]
        self._wire_listeners()
        self._combine()

    # --- the episode's interface -----------------------------------------------------------
    @property
    def frame_listener(self):
        return self._listener

    @frame_listener.setter
    def frame_listener(self, listener) -> None:
        """Called with a frame after every control step (as Episode.frame_listener); for
        several methods the frames of one tick come after all of them have ticked."""
        self._listener = listener
        self._wire_listeners()

    def _wire_listeners(self) -> None:
        single = len(self.episodes) == 1
        for i, ep in enumerate(self.episodes):
            if self._listener is None:
                ep.frame_listener = None
            elif single:
                ep.frame_listener = self._listener
            else:
                ep.frame_listener = self._pending[i].append

    @property
    def config(self) -> Config:
        return self.episodes[0].config

    @property
    def method(self) -> str:
        return self.methods[0]

    @property
    def scenario(self) -> Scenario:
        return self.episodes[0].scenario

    @property
    def grid(self):
        """The first method's world grid (every edit reaches all; only a scripted obstacle
        that a robot's approach sets off can make the worlds differ)."""
        return self.episodes[0].grid

    @property
    def fields(self):
        return self.episodes[0].fields

    def submit(self, command) -> None:
        """Queue a command (any thread); it reaches every episode before the next tick."""
        self._queue.put(command)

    def frame(self) -> cmd.Frame:
        return self._frame

    def apply_commands(self) -> None:
        """Apply every queued command to every episode now (no sim time passes)."""
        errors = self._hand_out()
        for ep in self.episodes:
            _collect(errors, ep.apply_commands)
        self._combine()
        _raise(errors)

    def tick(self) -> None:
        """One planning period of every episode (an ended one only applies the commands)."""
        errors = self._hand_out()
        for pending in self._pending:
            pending.clear()
        for method, ep in zip(self.methods, self.episodes):
            c0 = time.thread_time()
            _collect(errors, ep.tick)
            self.lane_cpu_s[method] += time.thread_time() - c0
        if self._listener is not None and len(self.episodes) > 1:
            self._publish_control_frames()
        self._combine()
        _raise(errors)

    def run_to_end(self) -> tuple[EpisodeResult, ...]:
        """Tick until every method has ended (goal, collision or its time limit)."""
        max_ticks = int(self.scenario.time_limit_s * self.config.sim.planning_hz) + 3
        for _ in range(max_ticks):
            if all(ep.status != "running" for ep in self.episodes):
                break
            self.tick()
        # An episode ends itself at its time limit, so each one here has ended; its
        # run_to_end only closes it as a run of its own would be closed.
        return tuple(ep.run_to_end() for ep in self.episodes)

    # --- inside ---------------------------------------------------------------------------
    def _hand_out(self) -> list[str]:
        """Move the queued commands to the episodes' queues (all before any tick);
        the ones that change the set of episodes are handled here."""
        errors: list[str] = []
        while True:
            try:
                c = self._queue.get_nowait()
            except queue.Empty:
                return errors
            if isinstance(c, cmd.SetMethods):
                _collect(errors, lambda c=c: self._build(check_methods(c.names, MAX_COMPARED), self.scenario))
            elif isinstance(c, cmd.SetMethod):
                _collect(errors, lambda c=c: self._build(check_methods((c.name,)), self.scenario))
            else:  # a new scenario too: each episode loads it (the same seed, the same map)
                for ep in self.episodes:
                    ep.submit(c)

    def _publish_control_frames(self) -> None:
        """The tick's control frames, one combined frame per control step: lane i's k-th
        frame with the others' k-th (a lane that ended meanwhile shows its last one)."""
        last = [ep.frame() for ep in self.episodes]
        count = max((len(p) for p in self._pending), default=0)
        for k in range(count):
            lanes = tuple(p[k] if k < len(p) else last[i] for i, p in enumerate(self._pending))
            self._listener(combine_frames(self.methods, lanes))

    def _combine(self) -> None:
        lanes = tuple(ep.frame() for ep in self.episodes)
        self._frame = lanes[0] if len(lanes) == 1 else combine_frames(self.methods, lanes)


def _collect(errors: list[str], fn) -> None:
    try:
        fn()
    except InputError as exc:
        if str(exc) not in errors:  # every episode refuses a bad edit alike: say it once
            errors.append(str(exc))


def _raise(errors: list[str]) -> None:
    if errors:
        raise InputError("; ".join(errors))
