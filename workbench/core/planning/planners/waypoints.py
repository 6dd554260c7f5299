"""The waypoints a planner hands to the shared smoother: corners, not a dense trace.

    xy = sparse_waypoints(validity_checker(fields), dense_xy, 0.5)

The shared B-spline smoother expects waypoints with real corners between them; hundreds
of tiny corners of a dense trace (a DWA run, Hybrid A* primitives) make its corner
pieces very short and sharp.
"""

from __future__ import annotations

import numpy as np

from workbench.core.validity import ValidityChecker


def sparse_waypoints(free: ValidityChecker, dense_xy, spacing_m: float) -> np.ndarray:
    """Every ``spacing_m`` of arc length along a free dense polyline, kept collision-free.

    Where a chord between kept points is not a free motion for ``free``, the dense point
    halfway between them is kept as well, until every chord is free (adjacent dense
    points are free by assumption, so this ends), so the result is free whenever the
    input is.
    """
    p = np.asarray(dense_xy, dtype=float).reshape(-1, 2)
    if len(p) <= 2:
        return p
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    marks = np.arange(0.0, arc[-1], spacing_m)
    keep = np.unique(np.append(np.searchsorted(arc, marks), len(p) - 1))
    while True:
        ok = free.segments_free(p[keep[:-1]], p[keep[1:]]) | (np.diff(keep) <= 1)
        if ok.all():
            return p[keep]
        bad = np.flatnonzero(~ok)
        keep = np.union1d(keep, (keep[bad] + keep[bad + 1]) // 2)
