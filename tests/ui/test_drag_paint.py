"""Painting by dragging, headless: the camera geometry from a screen rectangle to grid
cells, the drag command, and one Undo for one rectangle."""

from __future__ import annotations

import numpy as np
import pytest
from fake_episode import FakeEpisode, small_grid

from workbench.sim.commands import PaintCells, Undo
from workbench.ui.app import episode_grid
from workbench.ui.editing import CameraView, rect_command, screen_rect_cells
from workbench.ui.session import Session

FOV = np.deg2rad(75.0)


def top_down(cx=4.0, cy=3.0, height=10.0, aspect=1.6) -> CameraView:
    # Straight down with the image's up along +y: pi about x (x stays, y and z flip).
    return CameraView(np.array([cx, cy, height]), np.array([0.0, 1.0, 0.0, 0.0]), FOV, aspect)


def random_view(rng) -> CameraView:
    q = rng.normal(size=4)
    return CameraView(rng.uniform(-5, 5, 3) + (0, 0, 12), q / np.linalg.norm(q), rng.uniform(0.5, 1.5), rng.uniform(0.8, 2))


def test_the_quaternion_convention_is_viser_s():
    tf = pytest.importorskip("viser.transforms")
    rng = np.random.default_rng(0)
    for _ in range(20):
        view = random_view(rng)
        np.testing.assert_allclose(view.rotation, tf.SO3(view.wxyz).as_matrix(), atol=1e-12)


def test_rays_and_projection_are_inverse():
    rng = np.random.default_rng(1)
    for _ in range(20):
        view = random_view(rng)
        uv = rng.uniform(0, 1, (50, 2))
        d = view.ray_directions(uv)
        back, ahead = view.project(view.position + rng.uniform(0.5, 20, (50, 1)) * d)
        assert ahead.all()
        np.testing.assert_allclose(back, uv, atol=1e-9)
    _behind, ahead = top_down().project(np.array([[4.0, 3.0, 20.0]]))  # above the camera
    assert not ahead[0]


def test_a_top_down_screen_rectangle_selects_the_cells_under_it():
    grid = small_grid()
    view = top_down()
    lo, hi = (0.40, 0.35), (0.55, 0.60)
    rows, cols = screen_rect_cells(grid, view, hi, lo)  # corners in any order
    # The same rectangle in world metres: u grows with x, v grows as y falls.
    half_h = 10.0 * np.tan(FOV / 2)  # half the ground the camera sees, vertically
    x0, x1 = (4.0 + (2 * u - 1) * half_h * 1.6 for u in (lo[0], hi[0]))
    y1, y0 = (3.0 - (2 * v - 1) * half_h for v in (lo[1], hi[1]))
    c = grid.cell_to_world(np.stack(np.meshgrid(np.arange(grid.width), np.arange(grid.height)), axis=-1))
    want = (c[..., 0] >= x0) & (c[..., 0] <= x1) & (c[..., 1] >= y0) & (c[..., 1] <= y1)
    got = np.zeros(grid.shape, bool)
    got[rows, cols] = True
    assert want.sum() > 100 and np.array_equal(got, want)


def look_at(position, target, aspect=1.5) -> CameraView:
    """A camera at ``position`` aimed at ``target`` with the world's +z up in the image."""
    from scipy.spatial.transform import Rotation

    z = np.subtract(target, position) / np.linalg.norm(np.subtract(target, position))
    x = np.cross(z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)  # OpenCV: +y points down the image
    qx, qy, qz, qw = Rotation.from_matrix(np.column_stack([x, y, z])).as_quat()
    return CameraView(np.asarray(position, float), np.array([qw, qx, qy, qz]), FOV, aspect)


def test_a_tilted_camera_selects_the_quadrilateral_it_sees():
    grid = small_grid()
    view = look_at((4.0, -3.0, 5.0), (4.0, 3.0, 0.0))  # from the south, looking down at 40 degrees
    rows, cols = screen_rect_cells(grid, view, (0.3, 0.2), (0.7, 0.5))
    assert len(rows) > 0
    centers = np.column_stack([grid.cell_to_world(np.column_stack([cols, rows])), np.zeros(len(rows))])
    uv, ahead = view.project(centers)
    assert ahead.all() and np.all((uv >= (0.3, 0.2)) & (uv <= (0.7, 0.5)))
    # Perspective: the rectangle's far edge (top of the screen) covers more cells than its near edge.
    span = [np.ptp(cols[rows == r]) for r in (rows.min(), rows.max())]
    assert span[1] > span[0]


def test_drag_commands_per_mode():
    grid = small_grid()
    view = top_down()
    paint = rect_command("paint", grid, view, (0.4, 0.4), (0.5, 0.5))
    erase = rect_command("erase", grid, view, (0.4, 0.4), (0.5, 0.5))
    assert isinstance(paint, PaintCells) and paint.occupied and not erase.occupied
    assert paint.rows == erase.rows and len(paint.rows) > 50
    for mode in ("view", "mover", "start", "goal"):
        assert rect_command(mode, grid, view, (0.4, 0.4), (0.5, 0.5)) is None
    # A rectangle that holds no cell centre (a click that slipped) paints the brush there.
    slip = rect_command("paint", grid, view, (0.5, 0.5), (0.5005, 0.5005), brush_m=0.3)
    assert isinstance(slip, PaintCells) and 20 <= len(slip.rows) <= 40
    assert rect_command("paint", grid, top_down(cx=100.0), (0.4, 0.4), (0.5, 0.5)) is None  # off the map


def test_one_rectangle_is_one_undo_step():
    s = Session(FakeEpisode, source="fake").start()
    try:
        assert s.wait_ready(10.0)
        before = episode_grid(s.episode).occupied.copy()
        s.submit(rect_command("paint", episode_grid(s.episode), top_down(), (0.3, 0.3), (0.6, 0.6)))
        assert s.wait_for(lambda f: f.grid_version == 1) is not None
        painted = episode_grid(s.episode).occupied & ~before
        assert painted.sum() > 500
        s.submit(Undo())
        assert s.wait_for(lambda f: f.grid_version == 2) is not None
        assert np.array_equal(episode_grid(s.episode).occupied, before)
    finally:
        s.close()
