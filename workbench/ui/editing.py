"""Editing with the mouse: a click or a drag becomes one command for the episode thread.

A click paints (or erases) a brush disc, drops a mover or sets start or goal; in the
paint and erase modes a drag paints (or erases) every cell inside the dragged
rectangle, as one command, so one Undo takes it back. The geometry is pure and
headless-testable::

    xy = ray_to_ground(event.ray_origin, event.ray_direction)      # click on z = 0
    rows, cols = brush_cells(grid, xy, radius_m=0.3)
    command = click_command("paint", grid, xy, brush_m=0.3)         # PaintCells(...)
    view = CameraView.of(client.camera)                             # a tab's camera
    rows, cols = screen_rect_cells(grid, view, (0.2, 0.3), (0.5, 0.6))

viser reports a drag (its "rect-select") by the rectangle's corners on the screen only,
so the cells are found by projecting their centres with the tab's camera.
:func:`attach_editing` wires the viser click and drag handlers and the Edit folder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.sim.commands import AddMover, PaintCells, SetGoal, SetStart, Undo

EDIT_MODES = ("view", "paint", "erase", "mover", "start", "goal")
DRAG_MODES = ("paint", "erase")  # the modes in which a drag paints a rectangle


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


@dataclass(frozen=True)
class CameraView:
    """A pinhole camera as viser reports a tab's: position, orientation ``wxyz`` (camera
    to world, OpenCV axes: +Z looks ahead, +Y points down the image), vertical field of
    view and aspect (width / height). Screen points are viser's normalised image
    coordinates: (0, 0) top left, (1, 1) bottom right."""

    position: np.ndarray
    wxyz: np.ndarray
    fov_rad: float
    aspect: float

    @classmethod
    def of(cls, camera) -> CameraView:
        return cls(np.asarray(camera.position, float), np.asarray(camera.wxyz, float), float(camera.fov),
                   float(camera.aspect))

    @property
    def rotation(self) -> np.ndarray:
        """R_world_camera (3, 3) of the unit quaternion wxyz."""
        w, x, y, z = self.wxyz / np.linalg.norm(self.wxyz)
        return np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ])

    def _half_extent(self) -> np.ndarray:
        """Half the image plane at depth 1: (x, y)."""
        t = np.tan(self.fov_rad / 2)
        return np.array([t * self.aspect, t])

    def ray_directions(self, uv) -> np.ndarray:
        """World directions (..., 3) of the rays through screen points uv (..., 2)."""
        uv = np.asarray(uv, float)
        xy = (2.0 * uv - 1.0) * self._half_extent()
        d = np.concatenate([xy, np.ones(uv.shape[:-1] + (1,))], axis=-1)
        return d @ self.rotation.T

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(uv (..., 2), in front of the camera (...,)) of world points (..., 3)."""
        p = (np.asarray(points, float) - self.position) @ self.rotation  # into the camera frame
        depth = p[..., 2]
        ahead = depth > 1e-9
        safe = np.where(ahead, depth, 1.0)[..., None]
        uv = (p[..., :2] / safe / self._half_extent() + 1.0) / 2.0
        return uv, ahead


def screen_rect_cells(grid, view: CameraView, screen_min, screen_max) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the cells whose centres (on z = 0) the camera shows inside the
    screen rectangle [screen_min, screen_max].

    The plane region a screen rectangle covers is the quadrilateral of its corner rays'
    ground points, so only the cells in their bounding box are projected (all cells if
    a corner ray misses the ground, as when the camera looks at the horizon).
    """
    lo, hi = np.minimum(screen_min, screen_max), np.maximum(screen_min, screen_max)
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    hits = [ray_to_ground(view.position, d) for d in view.ray_directions(corners)]
    ix0, iy0, ix1, iy1 = 0, 0, grid.width - 1, grid.height - 1
    if all(h is not None for h in hits):
        ij = grid.world_to_cell(np.array(hits))
        ix0, iy0 = np.maximum(ij.min(axis=0), 0)
        ix1, iy1 = np.minimum(ij.max(axis=0), (grid.width - 1, grid.height - 1))
    if ix0 > ix1 or iy0 > iy1:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)  # the rectangle lies off the map
    cc, rr = np.meshgrid(np.arange(ix0, ix1 + 1), np.arange(iy0, iy1 + 1))
    centers = grid.cell_to_world(np.stack([cc, rr], axis=-1))
    uv, ahead = view.project(np.concatenate([centers, np.zeros(centers.shape[:-1] + (1,))], axis=-1))
    inside = ahead & np.all((uv >= lo) & (uv <= hi), axis=-1)
    return rr[inside], cc[inside]


def rect_command(mode: str, grid, view: CameraView, screen_min, screen_max, brush_m: float = 0.3):
    """The command a drag in ``mode`` stands for: PaintCells over the rectangle in the
    paint and erase modes (a rectangle too small to hold a cell centre, a click that
    slipped, paints the brush at its centre), None in the others."""
    if mode not in DRAG_MODES:
        return None
    rows, cols = screen_rect_cells(grid, view, screen_min, screen_max)
    if len(rows) == 0:
        centre = 0.5 * (np.asarray(screen_min, float) + np.asarray(screen_max, float))
        xy = ray_to_ground(view.position, view.ray_directions(centre))
        return None if xy is None else click_command(mode, grid, xy, brush_m=brush_m)
    return PaintCells(tuple(rows.tolist()), tuple(cols.tolist()), occupied=(mode == "paint"))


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
        self.undo.on_click(guard(lambda event: self.undo_last()))

    def undo_last(self) -> None:
        self.session.submit(Undo())
        self.session.notify("Undo", "Taking back a start, goal or mover starts the run again from t = 0; "
                            "taking back painted cells does not.", error=False)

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
            if isinstance(command, (SetStart, SetGoal)):  # the episode restarts on them: say so
                what = "start" if isinstance(command, SetStart) else "goal"
                self.session.notify(f"New {what}", f"The run starts again from t = 0 with {what} "
                                    f"({command.xy[0]:.2f}, {command.xy[1]:.2f}); Undo edit takes it back.", error=False)
        return command

    def handle_drag(self, view: CameraView, screen_min, screen_max) -> object | None:
        """Turn one dragged screen rectangle into a command and submit it; returns it."""
        grid = self.current_grid()
        if grid is None:
            return None
        command = rect_command(self.mode.value, grid, view, screen_min, screen_max, brush_m=float(self.brush_m.value))
        if command is not None:
            self.session.submit(command)
        return command


def attach_editing(server, session, current_grid, guard) -> EditControls:
    controls = EditControls(server.gui, session, current_grid, guard)

    @server.scene.on_click()
    def _(event) -> None:
        guard(lambda ev: controls.handle_click(ev.ray_origin, ev.ray_direction))(event)

    def on_drag(event) -> None:
        guard(lambda ev: controls.handle_drag(CameraView.of(ev.client.camera), ev.screen_min, ev.screen_max))(event)

    registered = []

    def sync_drag(_event=None) -> None:
        # A registered rect-select turns every left drag into a rectangle and holds the
        # camera still meanwhile, so it is on only in the modes where a drag paints; in
        # the others a left drag orbits the camera as usual.
        want = controls.mode.value in DRAG_MODES
        if want and not registered:
            server.scene.on_rect_select()(on_drag)
            registered.append(on_drag)
        elif registered and not want:
            server.scene.remove_rect_select_callback(on_drag)
            registered.clear()

    controls.mode.on_update(guard(sync_drag))
    sync_drag()
    return controls
