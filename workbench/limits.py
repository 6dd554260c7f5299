"""Input limits: how much work and memory one input may ask for, checked before allocating.

Inputs that pass every format check can still ask for gigabytes (a 165 KB PNG of
12000 x 12000 pixels) or for hours (a footprint check along a 100 km path). Each limit is
checked where the size is first known (an image header, a map header, a scenario's hall
size), so a refused input costs nothing. The defaults fit a 4 GB machine; each can be
raised through an environment variable, and every refusal names that variable::

    WORKBENCH_MAX_CELLS=40000000 workbench plan --map big.yaml ...

``WORKBENCH_MAX_CELLS`` (16 million): cells of one map, pixels of one map image.
``WORKBENCH_MAX_MAP_M`` (5000 m): a map's side in metres (planning and checking a path
cost time in proportion to its length).
``WORKBENCH_MAX_FILE_MB`` (256 MB): bytes of one input file.
``WORKBENCH_MAX_REFERENCE_POINTS`` (200000): rows of a reference CSV.
An episode's sim time is at most ``MAX_EPISODE_S`` (one hour), in any scenario file, and a
map's cells are at least ``MIN_RESOLUTION_M`` (1 mm).
"""

from __future__ import annotations

import math
import os

from workbench.errors import InputError

MAX_EPISODE_S = 3600.0
# Cells finer than a millimetre mean nothing for a robot, and the fields' kernels, sized
# in metres, would span billions of such cells even on a 4 x 4 map.
MIN_RESOLUTION_M = 1e-3

_DEFAULTS = {
    "WORKBENCH_MAX_CELLS": 16_000_000,
    "WORKBENCH_MAX_MAP_M": 5000,
    "WORKBENCH_MAX_FILE_MB": 256,
    "WORKBENCH_MAX_REFERENCE_POINTS": 200_000,
}


def limit(name: str) -> int:
    """The limit ``name`` (one of the variables above): the environment's value or the default.
    Read on every call, so a test or a long-lived server sees a changed variable."""
    text = os.environ.get(name)
    if text is None or not text.strip():
        return _DEFAULTS[name]
    try:
        value = int(float(text))
    except ValueError:
        raise InputError(f"{name} must be a positive number, got {text!r}") from None
    if value <= 0:
        raise InputError(f"{name} must be a positive number, got {text!r}")
    return value


def max_file_bytes() -> int:
    return limit("WORKBENCH_MAX_FILE_MB") * 1024 * 1024


def check_cells(width: float, height: float, what: str) -> None:
    """InputError unless a ``width`` x ``height`` raster fits the cell limit."""
    cap = limit("WORKBENCH_MAX_CELLS")
    cells = width * height
    if not math.isfinite(cells) or cells > cap:
        raise InputError(f"{what}: {_count(width)} x {_count(height)} = {_count(cells)} cells, over the limit of "
                         f"{cap:,} (raise it with WORKBENCH_MAX_CELLS=N)")


def _count(n: float) -> str:
    return f"{n:,.0f}" if n < 1e15 else f"{n:.3g}"


def check_extent(width_m: float, height_m: float, what: str) -> None:
    """InputError unless a map of ``width_m`` x ``height_m`` metres fits the size limit."""
    cap = limit("WORKBENCH_MAX_MAP_M")
    side = max(width_m, height_m)
    if not math.isfinite(side) or side > cap:
        raise InputError(f"{what}: {width_m:.4g} x {height_m:.4g} m, over the limit of {cap} m a side "
                         f"(raise it with WORKBENCH_MAX_MAP_M=M)")


def check_raster(width: int, height: int, resolution_m: float, what: str) -> None:
    """The map limits for a raster of ``width`` x ``height`` cells of ``resolution_m``."""
    if not resolution_m >= MIN_RESOLUTION_M:
        raise InputError(f"{what}: resolution {resolution_m:g} m is finer than {MIN_RESOLUTION_M:g} m")
    check_cells(width, height, what)
    check_extent(width * resolution_m, height * resolution_m, what)


def check_file_size(size_bytes: int, what: str) -> None:
    cap = max_file_bytes()
    if size_bytes > cap:
        raise InputError(f"{what}: {size_bytes / 2**20:.1f} MB, over the limit of {cap // 2**20} MB for an input "
                         f"file (raise it with WORKBENCH_MAX_FILE_MB=N)")
