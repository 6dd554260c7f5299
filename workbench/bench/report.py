"""Benchmark outputs: CSV of every trial, markdown summary tables, PNG plots.

All files are written atomically (``workbench.fileio``).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from workbench.fileio import write_bytes_atomic, write_text_atomic


def write_csv(path: str | Path, rows: Sequence[dict]) -> None:
    """Every row as one CSV line; the header is the union of keys in first-seen order."""
    keys: list[str] = []
    for row in rows:
        keys.extend(k for k in row if k not in keys)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in keys})
    write_text_atomic(path, buf.getvalue())


def _cell(value):
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return ";".join(str(v) for v in value)
    return value


def fmt(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A GitHub markdown table; floats formatted to 3 decimals, NaN as an en dash."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


def nanmedian(values) -> float:
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(np.median(arr)) if arr.size else float("nan")


def nanmean(values) -> float:
    arr = np.asarray([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(np.mean(arr)) if arr.size else float("nan")


def percent(flags) -> float:
    flags = list(flags)
    return 100.0 * sum(bool(f) for f in flags) / len(flags) if flags else float("nan")


def save_figure(fig, path: str | Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    write_bytes_atomic(path, buf.getvalue())


_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_DODGE = 0.012  # share of the x range between neighbouring series' points


def line_plot(path, series: dict[str, tuple[Sequence[float], Sequence[float]]], xlabel: str, ylabel: str, title: str) -> None:
    """One line per named series (x, y), saved as PNG. Series often agree exactly (every
    planner at 100 %), so each gets its own marker and is shifted sideways a little, and
    one x value alone (a single density) is drawn as labelled bars side by side: points
    on top of each other would hide all but the last series."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    xs = sorted({float(v) for x, _ in series.values() for v in x})
    if len(xs) == 1:
        names = list(series)
        values = [float(y[0]) if len(y) else np.nan for _, y in series.values()]
        bars = ax.bar(names, values, color=[f"C{i}" for i in range(len(names))])
        ax.bar_label(bars, labels=[f"{v:.3g}" for v in values], padding=2)
        ax.set_xlabel(f"{xlabel} = {xs[0]:g}")
        ax.tick_params(axis="x", labelrotation=20)
    else:
        step = _DODGE * (xs[-1] - xs[0])
        for i, (name, (x, y)) in enumerate(series.items()):
            shift = (i - (len(series) - 1) / 2) * step
            ax.plot(np.asarray(x, float) + shift, y, marker=_MARKERS[i % len(_MARKERS)], label=name, alpha=0.85)
        ax.set_xticks(xs)
        ax.set_xlabel(xlabel)
        ax.legend()
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)
    plt.close(fig)


def stacked_bar_plot(path, bars: dict[str, dict[str, float]], ylabel: str, title: str) -> None:
    """One bar per label, stacked from its parts (name -> value), saved as PNG. A part
    keeps its colour on every bar; parts a bar lacks count 0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parts = list(dict.fromkeys(name for stack in bars.values() for name in stack))
    labels = list(bars)
    fig, ax = plt.subplots(figsize=(max(6.4, 0.8 * len(labels) + 2.0), 4.4))
    bottom = np.zeros(len(labels))
    for i, name in enumerate(parts):
        values = np.array([bars[label].get(name, 0.0) for label in labels], dtype=float)
        ax.bar(labels, values, bottom=bottom, label=name, color=f"C{i % 10}")
        bottom += values
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small", ncol=2)
    save_figure(fig, path)
    plt.close(fig)
