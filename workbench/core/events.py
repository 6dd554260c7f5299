"""The run's event stream: what happened, when (sim time), in one line each.

Every part of a run that reports something (the supervisor's triggers and plan
attempts, the collision monitor's holds, recoveries, world changes, the end) makes an
:class:`Event`; the episode keeps them in the order they happened, and every reader
(``workbench run`` and its ``--json``, the page's events panel, the MCAP recording)
reads that one stream::

    ev = Event(3.0, "replan_end", "global failed: no path")
    ev.as_dict()        # {"t_s": 3.0, "kind": "replan_end", "text": "global failed: no path"}
    event_level(ev)     # "warning"

An Event is a tuple ``(t_s, kind, text)``, so ``for t, kind, text in events`` reads it.
"""

from __future__ import annotations

from typing import NamedTuple

# What each kind means, for readers that show the stream to people (the page, the CLI).
KIND_LABELS = {
    "replan_start": "plan attempt",
    "replan_end": "plan result",
    "trigger": "trigger",
    "hold": "monitor hold",
    "release": "monitor release",
    "recovery": "recovery",
    "world": "world change",
    "goal": "goal",
    "collision": "collision",
    "timeout": "timeout",
    "no_path": "no path",
}


class Event(NamedTuple):
    """One event of a run: sim time in seconds, its kind (a key of KIND_LABELS), one line of text."""

    t_s: float
    kind: str
    text: str = ""

    def as_dict(self) -> dict:
        return {"t_s": float(self.t_s), "kind": self.kind, "text": self.text}


def event(t_s: float, kind: str, text: str = "") -> Event:
    """An Event at ``t_s`` rounded to 0.1 ms (sim time is a sum of 5 ms steps: no float noise in the logs)."""
    return Event(round(float(t_s), 4), kind, text)


def event_level(ev: Event) -> str:
    """"error" (the run failed), "warning" (a plan failed, a trigger, the monitor holds) or "info"."""
    if ev.kind in ("collision", "timeout", "no_path"):
        return "error"
    if ev.kind in ("trigger", "hold") or (ev.kind == "replan_end" and "failed" in ev.text):
        return "warning"
    return "info"
