"""Is a planning problem solvable, and are its endpoints valid?

    fields = static_fields(grid, config)
    check_endpoints(fields, (2, 2), (55, 54))    # InputError naming start or goal if bad
    reachable(fields, (2, 2), (55, 54))          # True if connected in the inflated free space

``reachable`` is the "solvable map" test of the planning benchmark: start and goal lie in
the same connected region of the inflated free space. Regions are 4-connected (cells
sharing an edge): two free cells that touch only at a corner, with both cells beside
them blocked, do not form a passage a disc of the inflation radius can pass through
(the gap at that corner is narrower than a cell), so counting them as connected would
call maps solvable that no planner can solve.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from workbench.core.maps.fields import StaticFields
from workbench.core.validity import validity_checker
from workbench.errors import InputError, PlanningError

_FOUR_CONNECTED = ndimage.generate_binary_structure(2, 1)


def _cell(fields: StaticFields, name: str, xy) -> tuple[int, int]:
    """(row, col) of a point, or InputError naming it when it is NaN or off the map."""
    try:
        x, y = float(xy[0]), float(xy[1])
    except (TypeError, ValueError, IndexError):
        raise InputError(f"{name} must be a point (x, y), got {xy!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{name} ({x}, {y}) is not a finite point")
    grid = fields.grid
    if not bool(grid.in_bounds((x, y))):
        xmin, ymin, xmax, ymax = grid.bounds_m
        raise InputError(f"{name} ({x:g}, {y:g}) is off the map [{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}] m")
    ix, iy = grid.world_to_cell((x, y))
    return int(iy), int(ix)


def check_endpoints(fields: StaticFields, start_xy, goal_xy) -> None:
    """Raise InputError if start or goal is NaN, off the map, or inside an inflated obstacle.

    The message names which endpoint and whether it sits on an obstacle cell or only
    within the inflation radius of one (with the clearance there).
    """
    for name, xy in (("start", start_xy), ("goal", goal_xy)):
        r, c = _cell(fields, name, xy)
        x, y = float(xy[0]), float(xy[1])
        if fields.grid.occupied[r, c]:
            raise InputError(f"{name} ({x:g}, {y:g}) is inside an obstacle")
        if not validity_checker(fields).state_free(x, y):
            raise InputError(
                f"{name} ({x:g}, {y:g}) is too close to an obstacle: clearance "
                f"{fields.clearance_m[r, c]:.2f} m <= inflation radius {fields.inflation_radius_m:.2f} m"
            )


def free_regions(fields: StaticFields) -> tuple[np.ndarray, int]:
    """Labels of the 4-connected regions of the inflated free space (0 = blocked), and their count."""
    labels, n = ndimage.label(~fields.inflated, structure=_FOUR_CONNECTED)
    return labels, int(n)


def reachable(fields: StaticFields, start_xy, goal_xy) -> bool:
    """True if start and goal are free and connected in the inflated free space.

    Endpoints that are off the map, NaN or blocked give False (use ``check_endpoints``
    first for a message saying why).
    """
    try:
        rs, cs = _cell(fields, "start", start_xy)
        rg, cg = _cell(fields, "goal", goal_xy)
    except InputError:
        return False
    if not validity_checker(fields).points_free(np.array([start_xy, goal_xy], dtype=float)).all():
        return False
    # One labelling pass is linear in the cells (a flood fill by repeated dilation is not).
    labels, _ = free_regions(fields)
    return bool(labels[rs, cs] == labels[rg, cg])


def check_reachable(fields: StaticFields, start_xy, goal_xy) -> None:
    """``check_endpoints``, then PlanningError if the goal is cut off from the start.

    An unreachable goal is a property of the task, not a malformed input, hence
    PlanningError (exit code 1) rather than InputError.
    """
    check_endpoints(fields, start_xy, goal_xy)
    if not reachable(fields, start_xy, goal_xy):
        raise PlanningError(
            f"goal ({float(goal_xy[0]):g}, {float(goal_xy[1]):g}) is not reachable from start "
            f"({float(start_xy[0]):g}, {float(start_xy[1]):g}): no free corridor wider than "
            f"twice the inflation radius ({2 * fields.inflation_radius_m:.2f} m) connects them"
        )


def proven_unreachable(fields: StaticFields, start_xy, goal_xy) -> bool:
    """True only when no plan can exist: start and goal both free in the inflated grid
    and in different regions of it. An endpoint inside the inflation band proves nothing
    (a planner may still back out of it), so that case is False, as is a reachable goal.
    Obstacles only ever add to what the robot knows, so a goal proven cut off in its map
    stays cut off until someone erases cells."""
    if not validity_checker(fields).points_free(np.array([start_xy, goal_xy], dtype=float)).all():
        return False
    return not reachable(fields, start_xy, goal_xy)
