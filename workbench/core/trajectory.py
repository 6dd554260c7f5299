"""Reference trajectories: samples (t, x, y, psi, v, kappa) at fixed arc-length spacing.

What a tracker follows and every planner's smoothing produces
(:func:`workbench.core.planning.smoothing.smooth_path`)::

    traj = Trajectory.from_array(samples)      # (N, 6) columns t, x, y, psi, v, kappa
    traj.xy, traj.arc_m, traj.duration_s
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.errors import InputError


@dataclass(frozen=True, eq=False)
class Trajectory:
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    psi_rad: np.ndarray
    v_mps: np.ndarray
    kappa_1pm: np.ndarray

    def __post_init__(self):
        n = len(self.t_s)
        arrays = [self.t_s, self.x_m, self.y_m, self.psi_rad, self.v_mps, self.kappa_1pm]
        if n < 2:
            raise InputError(f"a reference needs at least 2 samples, got {n}")
        if any(len(a) != n for a in arrays):
            raise InputError("reference columns have different lengths")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise InputError("reference contains NaN or infinite values")
        if np.any(np.diff(self.t_s) <= 0):
            raise InputError("reference time must increase strictly")

    @property
    def xy(self) -> np.ndarray:
        return np.column_stack([self.x_m, self.y_m])

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def __len__(self) -> int:
        return len(self.t_s)

    def as_array(self) -> np.ndarray:
        """(N, 6) columns t, x, y, psi, v, kappa."""
        return np.column_stack([self.t_s, self.x_m, self.y_m, self.psi_rad, self.v_mps, self.kappa_1pm])

    @classmethod
    def from_array(cls, a: np.ndarray) -> Trajectory:
        a = np.asarray(a, dtype=float)
        if a.ndim != 2 or a.shape[1] != 6:
            raise InputError(f"a reference array needs 6 columns (t, x, y, psi, v, kappa), got shape {a.shape}")
        return cls(*(a[:, i].copy() for i in range(6)))

    @property
    def arc_m(self) -> np.ndarray:
        """Cumulative arc length at each sample (0 at the first), along the sample polyline."""
        return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(self.x_m), np.diff(self.y_m)))])

    @property
    def length_m(self) -> float:
        """Arc length of the sampled curve."""
        return float(np.hypot(np.diff(self.x_m), np.diff(self.y_m)).sum())
