"""Where an obstacle blocks both methods of a two-method comparison."""

import numpy as np


def point_on_both_paths(frame, ahead_m: float = 2.0) -> np.ndarray:
    """``ahead_m`` along lane 0's reference from its robot, moved halfway to where lane
    1's reference passes closest: a disc there lies on both paths."""
    ref = frame.lanes[0].reference
    x, y = frame.lanes[0].pose_xyp[:2]
    s = np.r_[0.0, np.cumsum(np.hypot(np.diff(ref[:, 1]), np.diff(ref[:, 2])))]
    i = int(np.argmin(np.hypot(ref[:, 1] - x, ref[:, 2] - y)))
    j = min(int(np.searchsorted(s, s[i] + ahead_m)), len(ref) - 1)
    other = frame.lanes[1].reference[:, 1:3]
    k = int(np.argmin(np.hypot(other[:, 0] - ref[j, 1], other[:, 1] - ref[j, 2])))
    return 0.5 * (ref[j, 1:3] + other[k])
