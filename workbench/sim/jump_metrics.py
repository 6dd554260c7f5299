"""How far a run drives past the new line after each sideways jump of its reference.

    overshoot_after_jumps_m(run.xy, member.trajectory, member.jumps)   # one value per sideways jump

A sideways jump of ``o`` m moves the line along its left normal: a robot still on the old
line sits at lateral offset -o from the new one, and a hand-over that drives past the
new line shows as a lateral offset of the jump's own sign. The overshoot of a jump is
the largest such offset (0 if none) over the robot samples whose closest point lies on
the ``OVERSHOOT_WINDOW_M`` of new line after the jump (the hand-over, not the curves
beyond it).
"""

from __future__ import annotations

import numpy as np

from workbench.core.trajectory import Trajectory
from workbench.sim.metrics import project_on_polyline

OVERSHOOT_WINDOW_M = 3.0


def overshoot_after_jumps_m(xy: np.ndarray, reference: Trajectory, jumps) -> list[float]:
    """Per sideways jump of ``jumps`` (reference_family.Jump), the overshoot in m (see module doc)."""
    sideways = [j for j in jumps if j.kind == "sideways"]
    if not sideways or len(xy) == 0:
        return [0.0] * len(sideways)
    proj = project_on_polyline(xy, reference.xy)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(reference.x_m), np.diff(reference.y_m)))])
    out = []
    for jump in sideways:
        first = jump.index + 1  # the first segment of the new line
        last = int(np.searchsorted(arc, arc[first] + OVERSHOOT_WINDOW_M))
        on_new = (proj.segment >= first) & (proj.segment < last)
        beyond = np.sign(jump.size) * proj.lateral_m[on_new]
        out.append(float(max(0.0, beyond.max())) if beyond.size else 0.0)
    return out
