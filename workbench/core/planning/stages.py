"""Where a plan's time went: wall-clock seconds per pipeline stage.

    clock = StageClock()          # starts timing
    guide = coarse_guide(...)
    clock.lap("guide")            # the time since the last lap (or the start) is the guide's
    stats["stage_times_s"] = clock.times      # {"guide": 0.012, ...}

``plan --json`` reports them as ``stats.stage_times_s`` and ``bench planning`` writes one
``stage_time_<stage>_s`` column per stage, so a regression shows up in the stage it is in.
The times are measurements only: no stage's work depends on them.
"""

from __future__ import annotations

import time


class StageClock:
    def __init__(self):
        self.times: dict[str, float] = {}
        self._last = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.times[stage] = self.times.get(stage, 0.0) + now - self._last
        self._last = now

    def add(self, times: dict[str, float]) -> None:
        """Add stages timed elsewhere (a planner's own) that ran up to now."""
        for stage, seconds in times.items():
            self.times[stage] = self.times.get(stage, 0.0) + seconds
        self._last = time.perf_counter()
