"""Where to paint so that every method of a comparison finds its path blocked."""

import numpy as np


def points_ahead_on_every_path(frame, ahead_m: float = 2.0, same_m: float = 0.3) -> list[np.ndarray]:
    """One point per lane, ``ahead_m`` along its reference from its robot (inside the
    triggers' 4 m look-ahead), with a lane's point dropped where an earlier one lies within
    ``same_m`` of it: discs painted there block every path ahead of its robot, however far
    the robots have come apart (the clock may run on before a pause lands, and the methods
    may have taken different gaps)."""
    points: list[np.ndarray] = []
    for lane in frame.lanes:
        xy = lane.reference[:, 1:3]
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
        i = int(np.argmin(np.hypot(*(xy - lane.pose_xyp[:2]).T)))
        p = xy[min(int(np.searchsorted(s, s[i] + ahead_m)), len(xy) - 1)]
        if all(np.hypot(*(p - q)) > same_m for q in points):
            points.append(p)
    return points
