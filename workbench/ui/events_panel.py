"""The Events folder: the run's event stream (``workbench.core.events``), newest first.

Plan attempts with their outcome and reason, triggers, collision-monitor holds and
releases, recoveries, world changes and the end of the run, each with its sim time.
The live run and the replay fill it from their frames' ``events``::

    panel = EventsPanel(server.gui)
    panel.update(frame.events)      # re-sent only when the stream changed
"""

from __future__ import annotations

from workbench.core.events import KIND_LABELS, event_level

# Rows shown: the newest; a long run's early events are in `workbench run` and the recording.
SHOWN_EVENTS = 40
_MARKS = {"error": "✖", "warning": "⚠", "info": ""}


def events_markdown(events, limit: int = SHOWN_EVENTS) -> str:
    """A markdown table of ``events`` (Event tuples), newest first, at most ``limit`` rows."""
    if not events:
        return "No events yet."
    rows = []
    for ev in reversed(events[-limit:]):
        mark = _MARKS[event_level(ev)]
        label = KIND_LABELS.get(ev.kind, ev.kind)
        text = ev.text.replace("|", "\\|")
        rows.append(f"| {ev.t_s:.2f} | {mark} {label} | {text} |")
    more = len(events) - limit
    tail = f"\n\n{more} earlier events not shown." if more > 0 else ""
    return "| t (s) | event | detail |\n|---|---|---|\n" + "\n".join(rows) + tail


class EventsPanel:
    """A markdown block under its own folder; ``update`` sends only a changed stream."""

    def __init__(self, gui):
        with gui.add_folder("Events"):
            self.text = gui.add_markdown(events_markdown(()))
        self._shown: tuple | None = None  # (count, last event) of the stream on the page

    def update(self, events) -> None:
        key = (len(events), events[-1] if events else None)
        if key != self._shown:
            self._shown = key
            self.text.content = events_markdown(events)
