"""Editing with the mouse: a click becomes one command for the episode thread.

The geometry is pure and headless-testable::

    xy = ray_to_ground(event.ray_origin, event.ray_direction)      # click on z = 0
    rows, cols = brush_cells(grid, xy, radius_m=0.3)
    command = click_command("paint", grid, xy, brush_m=0.3)         # PaintCells(...)

:func:`attach_editing` wires the viser click handler and the Edit folder's controls.
"""

from __future__ import annotations

import numpy as np

from workbench.sim.commands import AddMover, PaintCells, SetGoal, SetStart, Undo

EDIT_MODES = ("view", "paint", "erase", "mover", "start", "goal")


def ray_to_ground(origin, direction, z: float = 0.0) -> tuple[float, float] | None:
    """Where a click ray meets the plane z; None if it points away or runs parallel."""
    o = np.asarray(origin, dtype=float)
    d = np.asarray(direction, dtype=float)
    if abs(d[2]) < 1e-9:
        return None
    t = (z - o[2]) / d[2]
    if t < 0:
        return None
    p = o + t * d
    return float(p[0]), float(p[1])


def brush_cells(grid, xy, radius_m: float) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(rows, cols) of the cells whose centres lie within ``radius_m`` of xy (at least the
    cell under xy), clipped to the map."""
    res = grid.resolution_m
    ix, iy = (int(v) for v in grid.world_to_cell(np.asarray(xy, dtype=float)))
    r = max(int(np.ceil(radius_m / res)), 0)
    cols = np.arange(ix - r, ix + r + 1)
    rows = np.arange(iy - r, iy + r + 1)
    cc, rr = np.meshgrid(cols, rows)
    centers = grid.cell_to_world(np.stack([cc, rr], axis=-1))
    inside = np.linalg.norm(centers - np.asarray(xy, dtype=float), axis=-1) <= radius_m + 1e-9
    inside |= (cc == ix) & (rr == iy)
    inside &= (cc >= 0) & (cc < grid.width) & (rr >= 0) & (rr < grid.height)
    return tuple(int(v) for v in rr[inside]), tuple(int(v) for v in cc[inside])


def click_command(mode: str, grid, xy, brush_m: float = 0.3, mover_velocity_xy=(0.5, 0.0), mover_radius_m: float = 0.3):
    """The command a click in ``mode`` stands for (None for 'view' or off-map paint)."""
    if mode in ("paint", "erase"):
        rows, cols = brush_cells(grid, xy, brush_m)
        if not rows:
            return None
        return PaintCells(rows, cols, occupied=(mode == "paint"))
    if mode == "mover":
        v = tuple(float(c) for c in mover_velocity_xy)
        return AddMover((float(xy[0]), float(xy[1])), v, float(mover_radius_m))
    if mode == "start":
        return SetStart((float(xy[0]), float(xy[1])))
    if mode == "goal":
        return SetGoal((float(xy[0]), float(xy[1])))
    if mode == "view":
        return None
    raise ValueError(f"unknown edit mode '{mode}' (valid: {', '.join(EDIT_MODES)})")


class EditControls:
    """The Edit folder: mode, brush size, mover velocity and radius, undo."""

    def __init__(self, gui, session, current_grid, guard):
        self.session = session
        self.current_grid = current_grid  # () -> OccupancyGrid of the episode now
        with gui.add_folder("Edit"):
            self.mode = gui.add_dropdown("Click mode", EDIT_MODES, initial_value="view")
            self.brush_m = gui.add_slider("Brush radius (m)", 0.0, 3.0, 0.05, 0.3)
            self.mover_velocity = gui.add_vector2("Mover velocity (m/s)", (0.5, 0.0), step=0.05)
            self.mover_radius = gui.add_slider("Mover radius (m)", 0.1, 2.0, 0.05, 0.3)
            self.undo = gui.add_button("Undo edit")
        self.undo.on_click(guard(lambda event: session.submit(Undo())))

    def handle_click(self, origin, direction) -> object | None:
        """Turn one click ray into a command and submit it; returns the command."""
        xy = ray_to_ground(origin, direction)
        if xy is None:
            return None
        grid = self.current_grid()
        if grid is None:
            return None  # the scenario is still loading
        command = click_command(
            self.mode.value,
            grid,
            xy,
            brush_m=float(self.brush_m.value),
            mover_velocity_xy=tuple(self.mover_velocity.value),
            mover_radius_m=float(self.mover_radius.value),
        )
        if command is not None:
            self.session.submit(command)
        return command


def attach_editing(server, session, current_grid, guard) -> EditControls:
    controls = EditControls(server.gui, session, current_grid, guard)

    @server.scene.on_click()
    def _(event) -> None:
        guard(lambda ev: controls.handle_click(ev.ray_origin, ev.ray_direction))(event)

    return controls
