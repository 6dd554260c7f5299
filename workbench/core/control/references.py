"""Built-in reference trajectories for tracking experiments, and a CSV reader.

    ref = builtin_reference("s-curve")              # straight | curve | s-curve | jump
    ref = load_reference_csv("my_ref.csv")           # columns t,x,y,psi,v,kappa (header)

The built-ins are made from a curvature profile over arc length (sampled every 2 cm),
with a speed profile that accelerates at 0.5 m/s^2 from rest to a cruise speed, respects
the lateral-acceleration limit (``smoothing.a_lat_max_mps2``) and the robot's w_max, and
brakes to rest at the end. ``jump`` is a straight line whose samples step 0.4 m sideways
5 m in, as a replan with a discontinuity does. Any reference by name (a built-in, ``family:SEED``
or a CSV file): ``reference_names.reference_by_name``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from workbench.core.trajectory import Trajectory
from workbench.errors import InputError
from workbench.fileio import open_input
from workbench.limits import MAX_EPISODE_S, limit

BUILTIN_REFERENCES = ("straight", "curve", "s-curve", "jump")
CSV_COLUMNS = ("t", "x", "y", "psi", "v", "kappa")

_DS_M = 0.02
_ACCEL_MPS2 = 0.5
JUMP_OFFSET_M = 0.4
JUMP_AT_M = 5.0


def _kappa_profile(pieces: list[tuple[float, float]], ramp_m: float = 0.3) -> np.ndarray:
    """Piecewise-constant curvature (length_m, kappa) joined by short linear ramps."""
    kappa = np.concatenate([np.full(max(1, int(round(length / _DS_M))), k) for length, k in pieces])
    if ramp_m > 0:
        n = max(1, int(round(ramp_m / _DS_M)))
        kernel = np.ones(n) / n
        kappa = np.convolve(np.pad(kappa, (n // 2, n - 1 - n // 2), mode="edge"), kernel, mode="valid")
    return kappa


def _integrate_path(kappa: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # midpoint rule on heading: psi_i is the heading at sample i
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * _DS_M)])
    mid = 0.5 * (psi[1:] + psi[:-1])
    x = np.concatenate([[0.0], np.cumsum(np.cos(mid) * _DS_M)])
    y = np.concatenate([[0.0], np.cumsum(np.sin(mid) * _DS_M)])
    return x, y, psi


def speed_profile(kappa: np.ndarray, ds_m: float, v_cruise: float, a_lat: float, w_max: float, accel: float) -> np.ndarray:
    """Forward-backward pass: curvature and yaw-rate caps, then accel/brake limits, rest at both ends.

    ``v_cruise`` is one speed or one per sample (speed steps; a 0 is a stop there).
    """
    cap = np.full(len(kappa), v_cruise)
    k = np.maximum(np.abs(kappa), 1e-9)
    cap = np.minimum(cap, np.sqrt(a_lat / k))
    cap = np.minimum(cap, w_max / k)
    cap[0] = cap[-1] = 0.0
    v = cap.copy()
    for i in range(1, len(v)):  # 1-D profile pass over samples, not a hot path
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * accel * ds_m))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * accel * ds_m))
    return v


def _trajectory(x, y, psi, kappa, v) -> Trajectory:
    ds = np.hypot(np.diff(x), np.diff(y))
    v_mid = np.maximum(0.5 * (v[1:] + v[:-1]), 1e-3)
    t = np.concatenate([[0.0], np.cumsum(ds / v_mid)])
    return Trajectory(t, x, y, psi, v, kappa)


def builtin_reference(name: str, config=None) -> Trajectory:
    """One of ``BUILTIN_REFERENCES``; speeds stay within ``config.robot`` (defaults if None)."""
    from workbench.config import Config

    cfg = config or Config()
    v_cruise = min(1.0, 0.85 * cfg.robot.v_max_mps)
    w_max = 0.85 * cfg.robot.w_max_radps
    a_lat = cfg.smoothing.a_lat_max_mps2
    accel = min(_ACCEL_MPS2, cfg.robot.a_max_mps2)
    if name == "straight":
        pieces = [(10.0, 0.0)]
    elif name == "curve":
        # a sharp 90-degree turn of radius 1 m between two straights
        pieces = [(3.0, 0.0), (0.5 * math.pi * 1.0, 1.0), (4.0, 0.0)]
    elif name == "s-curve":
        pieces = [(2.0, 0.0), (0.5 * math.pi * 2.0, 0.5), (0.5 * math.pi * 2.0, -0.5), (3.0, 0.0)]
    elif name == "jump":
        pieces = [(12.0, 0.0)]
    else:
        raise InputError(f"unknown reference '{name}' (choose from {', '.join(BUILTIN_REFERENCES)}, family:SEED or a .csv file)")
    kappa = _kappa_profile(pieces, ramp_m=0.0 if name in ("straight", "jump") else 0.3)
    x, y, psi = _integrate_path(kappa)
    v = speed_profile(kappa, _DS_M, v_cruise, a_lat, w_max, accel)
    if name == "jump":
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
        after = s > JUMP_AT_M
        # shift along the left normal (the path is straight, heading 0)
        y = y + np.where(after, JUMP_OFFSET_M, 0.0)
        # time runs on through the jump: computed from the unshifted arc length
        v_mid = np.maximum(0.5 * (v[1:] + v[:-1]), 1e-3)
        t = np.concatenate([[0.0], np.cumsum(np.diff(s) / v_mid)])
        return Trajectory(t, x, y, psi, v, kappa)
    return _trajectory(x, y, psi, kappa, v)


# Plausible bounds for a ground robot's reference; beyond them the tracker's arithmetic
# overflows (a 1e300 coordinate) long before the numbers mean anything.
_CSV_BOUNDS = {"x": 1e6, "y": 1e6, "psi": 1e3, "v": 100.0, "kappa": 1e3}


def load_reference_csv(path: str | Path) -> Trajectory:
    """A Trajectory from a CSV with header t,x,y,psi,v,kappa (any column order, extra columns ignored).
    Streamed row by row, at most ``WORKBENCH_MAX_REFERENCE_POINTS`` rows, at most
    ``MAX_EPISODE_S`` long."""
    path = Path(path)
    cap = limit("WORKBENCH_MAX_REFERENCE_POINTS")
    rows = []
    try:
        with open_input(path, "reference file", text=True) as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            for row in reader:
                if row and any(c.strip() for c in row):
                    if len(rows) == cap:
                        raise InputError(f"{path}: more than {cap:,} reference points "
                                         f"(raise the limit with WORKBENCH_MAX_REFERENCE_POINTS=N)")
                    rows.append(row)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"cannot read reference file {path}: {str(exc).splitlines()[0]}") from None
    if header is None:
        raise InputError(f"{path}: empty reference file")
    names = [h.strip().lower() for h in header]
    missing = [c for c in CSV_COLUMNS if c not in names]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)} (need header {','.join(CSV_COLUMNS)})")
    cols = [names.index(c) for c in CSV_COLUMNS]
    if len(rows) < 2:
        raise InputError(f"{path}: a reference needs at least 2 points, got {len(rows)}")
    try:
        data = np.array([[float(row[c]) for c in cols] for row in rows], dtype=float)
    except (ValueError, IndexError):
        raise InputError(f"{path}: every row needs a number in each of {','.join(CSV_COLUMNS)}") from None
    if not np.all(np.isfinite(data)):
        bad = int(np.argmax(~np.all(np.isfinite(data), axis=1)))
        raise InputError(f"{path}: NaN or infinite value in data row {bad + 1}")
    for name, bound in _CSV_BOUNDS.items():
        column = data[:, CSV_COLUMNS.index(name)]
        if np.any(np.abs(column) > bound):
            bad = int(np.argmax(np.abs(column) > bound))
            raise InputError(f"{path}: {name} = {column[bad]:g} in data row {bad + 1} is beyond +-{bound:g}")
    dt = np.diff(data[:, 0])
    if np.any(dt <= 0):
        bad = int(np.argmax(dt <= 0))
        raise InputError(f"{path}: time must increase strictly (row {bad + 2} has t={data[bad + 1, 0]} after {data[bad, 0]})")
    if data[-1, 0] - data[0, 0] > MAX_EPISODE_S or abs(data[0, 0]) > MAX_EPISODE_S:
        raise InputError(f"{path}: the reference must start within and last at most {MAX_EPISODE_S:g} s, "
                         f"got t = {data[0, 0]:g} .. {data[-1, 0]:g}")
    if np.any(data[:, 4] < 0):
        raise InputError(f"{path}: negative reference speed in column v")
    return Trajectory.from_array(data)
