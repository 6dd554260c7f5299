"""The events panel's table (headless): newest first, kinds in words, levels marked."""

from workbench.core.events import Event
from workbench.ui.events_panel import events_markdown


def test_newest_first_with_labels_and_marks():
    events = (Event(0.0, "replan_start", "global (initial)"), Event(0.0, "replan_end", "global failed: no path"),
              Event(2.5, "hold", "stopped"), Event(9.0, "collision", "with static"))
    rows = events_markdown(events).splitlines()[2:]
    assert rows[0] == "| 9.00 | ✖ collision | with static |"
    assert rows[1] == "| 2.50 | ⚠ monitor hold | stopped |"
    assert rows[2] == "| 0.00 | ⚠ plan result | global failed: no path |"
    assert rows[3] == "| 0.00 |  plan attempt | global (initial) |"


def test_a_long_stream_shows_the_newest_and_says_how_many_are_left_out():
    events = tuple(Event(float(i), "trigger", f"t{i}") for i in range(50))
    text = events_markdown(events, limit=10)
    assert "| 49.00 |" in text and "| 40.00 |" in text and "| 39.00 |" not in text
    assert text.endswith("40 earlier events not shown.")
    assert events_markdown(()) == "No events yet."
