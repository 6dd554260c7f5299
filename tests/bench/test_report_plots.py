"""Benchmark plots keep every series visible, even where they agree exactly."""

import numpy as np

from workbench.bench import report


def _figure(monkeypatch, series):
    seen = {}
    monkeypatch.setattr(report, "save_figure", lambda fig, path: seen.setdefault("fig", fig))
    monkeypatch.setattr("matplotlib.pyplot.close", lambda fig: None)
    report.line_plot("unused.png", series, "density (%)", "success (%)", "t")
    return seen["fig"].axes[0]


def test_one_density_is_bars_side_by_side(monkeypatch):
    ax = _figure(monkeypatch, {"ipc": ([25.0], [100.0]), "rrtstar": ([25.0], [100.0]), "dwa": ([25.0], [40.0])})
    bars = ax.patches
    assert len(bars) == 3
    assert len({round(b.get_x(), 6) for b in bars}) == 3  # none hidden behind another
    assert [t.get_text() for t in ax.get_xticklabels()] == ["ipc", "rrtstar", "dwa"]


def test_agreeing_lines_are_shifted_and_marked_apart(monkeypatch):
    same = ([15.0, 25.0, 35.0], [100.0, 100.0, 100.0])
    ax = _figure(monkeypatch, {"ipc": same, "rrtstar": same})
    a, b = ax.get_lines()
    assert not np.allclose(a.get_xdata(), b.get_xdata())
    assert a.get_marker() != b.get_marker()
