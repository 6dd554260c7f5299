"""Scene layers: pure functions that turn a Frame (and the grid) into arrays, and the
:class:`SceneLayers` drawer that sends them to viser only when they change.

The array functions are what the headless tests check::

    rgba = grid_rgba(grid.occupied, fields.inflated)            # (H, W, 4) uint8
    pts, cols = rollout_segments(frame.rollouts_xy, frame.rollout_scores)
    verts, faces = obstacle_box_mesh(grid.occupied, 0.1, (0, 0), height_m=0.6)

Heights above the ground plane keep layers from z-fighting (grid at 0, field above,
lines above that).
"""

from __future__ import annotations

import numpy as np

from workbench.core.maps.fields import Mover, dynamic_risk
from workbench.core.maps.grid import merged_boxes

LAYER_NAMES = ("grid", "risk", "tree", "path", "trajectory", "rollouts", "robot", "movers", "markers")
FIELD_CHOICES = ("Phi", "O", "D", "S")

Z_GRID, Z_FIELD, Z_TREE, Z_PATH, Z_TRAJ, Z_ROLLOUT, Z_ROBOT = 0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06
# Largest side of a heatmap image sent to the browser (fields are downsampled to it).
HEATMAP_MAX_PX = 128

# --- colours ------------------------------------------------------------------------

_COLORMAP_ANCHORS = np.array(
    [  # a perceptually ordered dark-blue -> teal -> yellow ramp (viridis-like anchors)
        [68, 1, 84],
        [59, 82, 139],
        [33, 145, 140],
        [94, 201, 98],
        [253, 231, 37],
    ],
    dtype=float,
)


def colormap(values: np.ndarray) -> np.ndarray:
    """RGB uint8 of values in [0, 1] (clipped; NaN maps to 0), same leading shape + (3,)."""
    v = np.nan_to_num(np.clip(np.asarray(values, dtype=float), 0.0, 1.0))
    x = v * (len(_COLORMAP_ANCHORS) - 1)
    stops = np.arange(len(_COLORMAP_ANCHORS))
    rgb = np.stack([np.interp(x, stops, _COLORMAP_ANCHORS[:, c]) for c in range(3)], axis=-1)
    return rgb.astype(np.uint8)


def ramp_red_green(values: np.ndarray) -> np.ndarray:
    """Float RGB in [0, 1]: 0 -> red, 1 -> green (for scores and speeds)."""
    v = np.clip(np.nan_to_num(np.asarray(values, dtype=float)), 0.0, 1.0)
    return np.stack([1.0 - v, 0.2 + 0.7 * v, 0.15 * np.ones_like(v)], axis=-1)


# --- rasters ------------------------------------------------------------------------

FREE_RGBA = (250, 250, 250, 255)
INFLATION_RGBA = (250, 200, 150, 255)
OBSTACLE_RGBA = (40, 40, 48, 255)


def grid_rgba(occupied: np.ndarray, inflated: np.ndarray | None = None) -> np.ndarray:
    """Occupancy image, row 0 = smallest y (viser shows image row 0 at -Y, so no flip)."""
    occ = np.asarray(occupied, dtype=bool)
    out = np.empty(occ.shape + (4,), dtype=np.uint8)
    out[:] = FREE_RGBA
    if inflated is not None:
        out[np.asarray(inflated, dtype=bool) & ~occ] = INFLATION_RGBA
    out[occ] = OBSTACLE_RGBA
    return out


def downsample(values: np.ndarray, max_px: int = HEATMAP_MAX_PX, reduce: str = "max") -> np.ndarray:
    """Block-reduce a raster so its larger side is at most ``max_px`` (max keeps small blobs)."""
    a = np.asarray(values, dtype=float)
    k = int(np.ceil(max(a.shape) / max_px))
    if k <= 1:
        return a
    h, w = (-(-a.shape[0] // k)) * k, (-(-a.shape[1] // k)) * k
    fill = -np.inf if reduce == "max" else np.nan
    padded = np.full((h, w), fill)
    padded[: a.shape[0], : a.shape[1]] = a
    blocks = padded.reshape(h // k, k, w // k, k)
    if reduce == "max":
        return blocks.max(axis=(1, 3))
    return np.nanmean(blocks, axis=(1, 3))


def heatmap_rgba(values: np.ndarray, vmax: float | None = None, max_px: int = HEATMAP_MAX_PX) -> np.ndarray:
    """A translucent heatmap (alpha grows with the value, so low risk shows the map)."""
    small = downsample(values, max_px)
    top = float(np.nanmax(small)) if vmax is None and small.size else (vmax or 1.0)
    norm = small / top if top > 0 else np.zeros_like(small)
    norm = np.clip(np.nan_to_num(norm), 0.0, 1.0)
    out = np.empty(norm.shape + (4,), dtype=np.uint8)
    out[..., :3] = colormap(norm)
    out[..., 3] = (40 + 190 * norm).astype(np.uint8) * (norm > 0.01)
    return out


def field_vmax(choice: str, risk_cfg) -> float:
    """The fixed top of a field's colour scale: O, D and S lie in [0, 1] and Phi (eq. 8)
    in [0, lambda1 + lambda2 + lambda3], so a colour means the same value on every map
    (scaling to each map's own maximum turned obstacles yellow on one map, green on another)."""
    if choice == "Phi":
        top = risk_cfg.lambda1 + risk_cfg.lambda2 + risk_cfg.lambda3
        return top if top > 0 else 1.0
    return 1.0


FIELD_TITLES = {"Phi": "risk Phi = l1 O + l2 D + l3 S (eq. 8)", "O": "occupancy risk O", "D": "mover risk D",
                "S": "narrow-passage risk S"}


def colorbar_html(choice: str, vmax: float) -> str:
    """A legend for the heatmap: the colormap as a gradient from 0 to ``vmax``."""
    stops = ", ".join(f"rgb({r:.0f},{g:.0f},{b:.0f})" for r, g, b in _COLORMAP_ANCHORS)
    ticks = "".join(f"<span>{v:.3g}</span>" for v in np.linspace(0.0, vmax, 5))
    return (f'<div style="font-size:0.8em;padding:0 0.75em">{FIELD_TITLES[choice]}'
            f'<div style="height:10px;border-radius:2px;background:linear-gradient(to right, {stops})"></div>'
            f'<div style="display:flex;justify-content:space-between">{ticks}</div></div>')


def movers_from_frame(frame, prediction_step_s: float) -> list[Mover]:
    """Movers as the risk field sees them; velocity from the first predicted step."""
    xy = np.asarray(frame.movers_xy, dtype=float).reshape(-1, 2)
    radius = np.asarray(frame.movers_radius_m, dtype=float).reshape(-1)
    pred = np.asarray(frame.mover_predictions_xy, dtype=float)
    out = []
    for k in range(len(xy)):
        v = (0.0, 0.0)
        if pred.ndim == 3 and pred.shape[0] > k and pred.shape[1] >= 2:
            v = tuple((pred[k, 1] - pred[k, 0]) / prediction_step_s)
        out.append(Mover(tuple(xy[k]), v, float(radius[k]) if k < len(radius) else 0.3))
    return out


def field_values(choice: str, fields, frame, risk_cfg) -> np.ndarray:
    """The raster of one risk term: Phi (eq. 8), O, D or S."""
    if choice == "O":
        return fields.occupancy_risk
    if choice == "S":
        return fields.passage_risk
    movers = movers_from_frame(frame, risk_cfg.prediction_step_s)
    d = dynamic_risk(fields.grid, movers, risk_cfg)
    if choice == "D":
        return d
    if choice == "Phi":
        return fields.static_risk(risk_cfg) + risk_cfg.lambda2 * d
    raise ValueError(f"unknown field '{choice}' (valid: {', '.join(FIELD_CHOICES)})")


# --- line geometry --------------------------------------------------------------------


def lift(xy: np.ndarray, z: float) -> np.ndarray:
    """(..., 2) -> (..., 3) at height z."""
    xy = np.asarray(xy, dtype=float)
    return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), z)], axis=-1)


def polyline_segments(xy: np.ndarray, z: float) -> np.ndarray:
    """(N, 2) polyline -> (N-1, 2, 3) segments."""
    p = lift(np.asarray(xy, dtype=float).reshape(-1, 2), z)
    if len(p) < 2:
        return np.zeros((0, 2, 3))
    return np.stack([p[:-1], p[1:]], axis=1)


def tree_segments(tree_edges: np.ndarray, z: float = Z_TREE) -> np.ndarray:
    edges = np.asarray(tree_edges, dtype=float).reshape(-1, 2, 2)
    return lift(edges, z)


def trajectory_segments(reference: np.ndarray, v_max_mps: float, z: float = Z_TRAJ):
    """Segments of the tracked reference (t, x, y, psi, v, kappa), coloured by speed."""
    ref = np.asarray(reference, dtype=float).reshape(-1, 6)
    pts = polyline_segments(ref[:, 1:3], z)
    if len(pts) == 0:
        return pts, np.zeros((0, 2, 3))
    v = ref[:, 4] / max(v_max_mps, 1e-9)
    colors = np.stack([ramp_red_green(v[:-1]), ramp_red_green(v[1:])], axis=1)
    return pts, colors


def inside_prefix(rollouts_xy: np.ndarray, bounds_m) -> np.ndarray:
    """(N, S) bool: the samples of each rollout before it first leaves the map. A rollout
    runs on past the border in the local planner's arithmetic, but the border is a wall:
    what lies beyond it is nowhere the robot can go, so it is not drawn."""
    r = np.asarray(rollouts_xy, dtype=float)
    if bounds_m is None:
        return np.ones(r.shape[:2], bool)
    xmin, ymin, xmax, ymax = bounds_m
    inside = (r[..., 0] >= xmin) & (r[..., 0] <= xmax) & (r[..., 1] >= ymin) & (r[..., 1] <= ymax)
    return np.cumprod(inside, axis=1).astype(bool)


def rollout_segments(rollouts_xy: np.ndarray, scores: np.ndarray, z: float = Z_ROLLOUT, bounds_m=None):
    """All rollouts as segments coloured by normalized score; rejected (NaN) ones grey;
    with ``bounds_m`` (xmin, ymin, xmax, ymax) each cut where it leaves the map."""
    r = np.asarray(rollouts_xy, dtype=float)
    if r.ndim != 3 or r.shape[0] == 0 or r.shape[1] < 2:
        return np.zeros((0, 2, 3)), np.zeros((0, 2, 3))
    n, s, _ = r.shape
    p = lift(r, z)
    pts = np.stack([p[:, :-1], p[:, 1:]], axis=2).reshape(-1, 2, 3)
    sc = np.asarray(scores, dtype=float).reshape(-1)[:n]
    ok = np.isfinite(sc)
    norm = np.zeros(n)
    if ok.any():
        lo, hi = sc[ok].min(), sc[ok].max()
        norm[ok] = (sc[ok] - lo) / (hi - lo) if hi > lo else 1.0
    rgb = ramp_red_green(norm)
    rgb[~ok] = (0.6, 0.6, 0.6)
    colors = np.repeat(rgb[:, None, None, :], s - 1, axis=1).repeat(2, axis=2).reshape(-1, 2, 3)
    keep = inside_prefix(r, bounds_m)[:, 1:].reshape(-1)
    return pts[keep], colors[keep]


def ring_segments(centers_xy: np.ndarray, radii: np.ndarray, z: float, sides: int = 16) -> np.ndarray:
    """Circles as closed polygons: (K * sides, 2, 3)."""
    c = np.asarray(centers_xy, dtype=float).reshape(-1, 2)
    if len(c) == 0:
        return np.zeros((0, 2, 3))
    rad = np.broadcast_to(np.asarray(radii, dtype=float).reshape(-1), (len(c),))
    a = np.linspace(0, 2 * np.pi, sides + 1)
    ring = np.stack([np.cos(a), np.sin(a)], axis=-1)  # (sides+1, 2)
    pts = c[:, None, :] + rad[:, None, None] * ring[None]
    p = lift(pts, z)
    return np.stack([p[:, :-1], p[:, 1:]], axis=2).reshape(-1, 2, 3)


def footprint_segments(footprint_xy: np.ndarray, pose_xyp, z: float = Z_ROBOT) -> np.ndarray:
    """The robot outline (closed) plus a heading tick from the centre to the front."""
    corners = np.asarray(footprint_xy, dtype=float).reshape(-1, 2)
    closed = np.vstack([corners, corners[:1]])
    outline = polyline_segments(closed, z)
    x, y, psi = pose_xyp
    half_len = 0.5 * np.max(np.linalg.norm(corners - (x, y), axis=1)) if len(corners) else 0.4
    tip = (x + half_len * 1.6 * np.cos(psi), y + half_len * 1.6 * np.sin(psi))
    heading = polyline_segments(np.array([[x, y], tip]), z)
    return np.concatenate([outline, heading], axis=0)


def predictions_segments(predictions_xy: np.ndarray, z: float = Z_PATH) -> np.ndarray:
    """Each mover's predicted positions as a polyline: (K*(P-1), 2, 3)."""
    p = np.asarray(predictions_xy, dtype=float)
    if p.ndim != 3 or p.shape[1] < 2:
        return np.zeros((0, 2, 3))
    q = lift(p, z)
    return np.stack([q[:, :-1], q[:, 1:]], axis=2).reshape(-1, 2, 3)


# --- 3D obstacles -------------------------------------------------------------------


_BOX_CORNERS = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float
)
_BOX_FACES = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    dtype=np.int64,
)


def obstacle_box_mesh(occupied, resolution_m: float, origin_xy, height_m: float = 0.6):
    """(vertices (8B, 3), faces (12B, 3)) of the merged obstacle boxes, in world metres."""
    boxes = merged_boxes(occupied)  # (row0, row1, col0, col1)
    if len(boxes) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    ox, oy = origin_xy
    row0, row1, col0, col1 = boxes.T
    lo = np.column_stack([ox + col0 * resolution_m, oy + row0 * resolution_m, np.zeros(len(boxes))])
    size = np.column_stack([(col1 - col0) * resolution_m, (row1 - row0) * resolution_m, np.full(len(boxes), height_m)])
    verts = lo[:, None, :] + _BOX_CORNERS[None] * size[:, None, :]
    faces = _BOX_FACES[None] + 8 * np.arange(len(boxes))[:, None, None]
    return verts.reshape(-1, 3), faces.reshape(-1, 3)


def yaw_wxyz(psi: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by psi about +Z."""
    return (float(np.cos(psi / 2)), 0.0, 0.0, float(np.sin(psi / 2)))


# --- the drawer -------------------------------------------------------------------------


class SceneLayers:
    """Owns the viser scene nodes of every layer and updates them from frames.

    Large images go out only when their version changes; the dynamic field at most
    ``dynamic_field_hz`` times a second; everything else each drawn frame.
    """

    def __init__(self, scene, v_max_mps: float = 1.2, dynamic_field_hz: float = 4.0):
        self.scene = scene
        self.v_max_mps = v_max_mps
        self.visible = dict.fromkeys(LAYER_NAMES, True)
        self.visible["risk"] = False
        self.field_choice = "Phi"
        self.view_3d = False
        self.dynamic_field_period_s = 1.0 / dynamic_field_hz
        self._grid_key = None
        self._field_key = None
        self._field_sent_at = -1e9
        self._drawn_from: dict[str, tuple] = {}  # vector layer -> the frame arrays drawn last
        self._handles: dict[str, object] = {}
        self._map_bounds = None
        self.images_sent = 0

    @property
    def map_bounds(self):
        """(xmin, ymin, xmax, ymax) of the map drawn last, None before the first."""
        return self._map_bounds

    def invalidate(self) -> None:
        """Forget what was sent: the next draw re-sends every layer (after a replay)."""
        self._grid_key = self._field_key = None
        self._drawn_from.clear()

    # Each layer is a scene subtree "/<layer>/..."; switching one toggles its root.
    def set_visible(self, layer: str, on: bool) -> None:
        self.visible[layer] = bool(on)
        for name, handle in list(self._handles.items()):
            if name.split("/")[1] == layer:
                handle.visible = bool(on) and self._shown_in_mode(name)
        if layer in ("risk",) and on:
            self._field_key = None  # redraw at once

    def set_field_choice(self, choice: str) -> None:
        if choice not in FIELD_CHOICES:
            raise ValueError(f"unknown field '{choice}'")
        self.field_choice = choice
        self._field_key = None

    def set_3d(self, on: bool) -> None:
        self.view_3d = bool(on)
        self._grid_key = None  # rebuild meshes or image
        for name, handle in list(self._handles.items()):
            handle.visible = self.visible[name.split("/")[1]] and self._shown_in_mode(name)

    def _shown_in_mode(self, name: str) -> bool:
        if name in ("/grid/mesh", "/robot/box"):
            return self.view_3d
        return True

    def _put(self, name: str, make):
        """(Re)create the node ``name`` with ``make(visible)``; keep the handle."""
        layer = name.split("/")[1]
        handle = make(self.visible[layer] and self._shown_in_mode(name))
        self._handles[name] = handle
        return handle

    def _segments(self, name: str, points, colors, thickness: float) -> None:
        if len(points) == 0:
            # viser wants at least one segment; a zero-length one draws nothing.
            points = np.zeros((1, 2, 3))
            colors = np.zeros((1, 2, 3))
        points = np.asarray(points, dtype=np.float32)
        colors = _colors_u8(colors, points.shape)
        handle = self._handles.get(name)
        if handle is not None and handle.points.shape == points.shape:
            # Same size: update in place (no new node, no flicker), and only what changed:
            # every property set is one more websocket message.
            if not np.array_equal(handle.points, points):
                handle.points = points
            if not np.array_equal(handle.colors, colors):
                handle.colors = colors
            return
        self._put(
            name,
            lambda vis: self.scene.add_line_segments(
                name, points, colors, thickness=thickness, thickness_units="world", visible=vis
            ),
        )

    # --- per-frame update ----------------------------------------------------------------
    def draw(self, frame, grid, fields, risk_cfg, now_s: float) -> None:
        """Draw one frame: the rasters (when changed), then the vector layers."""
        self.draw_rasters(frame, grid, fields, risk_cfg, now_s)
        self.draw_vectors(frame)

    def draw_rasters(self, frame, grid, fields, risk_cfg, now_s: float) -> None:
        """The grid image (and 3D mesh) and the risk heatmap, only when they changed.

        ``grid`` is the episode's map, or a function returning it (called only when the
        frame's versions say the map changed); ``fields`` its current StaticFields.
        """
        grid_key = (frame.grid_version, frame.field_version, id(fields), self.view_3d)
        if self._grid_key != grid_key:
            grid = grid() if callable(grid) else grid
            if grid is not None:
                self._draw_grid(grid, fields)
                self._grid_key = grid_key
        if fields is not None and self.visible["risk"]:
            self._draw_field(frame, fields, risk_cfg, now_s)

    def draw_vectors(self, frame) -> None:
        """Robot, movers and markers every frame; the tree, the paths and the rollouts
        only when the frame carries new arrays for them (an episode shares one plan's
        arrays between all its frames, so most frames skip them)."""
        if self._new_source("tree", frame.tree_edges):
            self._segments("/tree/edges", tree_segments(frame.tree_edges), (0.55, 0.65, 0.85), 0.02)
        if self._new_source("path", frame.raw_path_xy, frame.reference):
            self._draw_paths(frame)
        if self._new_source("rollouts", frame.rollouts_xy, frame.rollout_scores, frame.chosen_rollout):
            self._draw_rollouts(frame)
        self._draw_dynamic(frame)

    def _new_source(self, layer: str, *sources) -> bool:
        """Whether ``sources`` differ from those drawn last for ``layer`` (by identity:
        holding them keeps their ids from being reused), and remember them."""
        last = self._drawn_from.get(layer)
        if last is not None and len(last) == len(sources) and all(a is b for a, b in zip(last, sources)):
            return False
        self._drawn_from[layer] = sources
        return True

    def _draw_grid(self, grid, fields) -> None:
        inflated = fields.inflated if fields is not None and fields.inflated.shape == grid.shape else None
        self._put_map_image("/grid/image", grid_rgba(grid.occupied, inflated), grid, Z_GRID)
        self._map_bounds = grid.bounds_m
        if self.view_3d:
            import trimesh

            verts, faces = obstacle_box_mesh(grid.occupied, grid.resolution_m, grid.origin_xy)
            if len(faces):
                mesh = trimesh.Trimesh(verts, faces, process=False)
                mesh.visual.face_colors = (90, 90, 110, 255)
                self._put("/grid/mesh", lambda vis: self.scene.add_mesh_trimesh("/grid/mesh", mesh, visible=vis))

    def _put_map_image(self, name: str, rgba: np.ndarray, grid, z_m: float) -> None:
        """An RGBA raster of ``grid``'s shape laid over the map at height ``z_m`` (PNG: lossless)."""
        w_m, h_m = grid.size_m
        xmin, ymin, xmax, ymax = grid.bounds_m
        center = ((xmin + xmax) / 2, (ymin + ymax) / 2, z_m)
        self._put(
            name,
            lambda vis: self.scene.add_image(
                name, rgba, w_m, h_m, format="png", position=center, visible=vis,
                cast_shadow=False, receive_shadow=False,
            ),
        )
        self.images_sent += 1

    def _draw_field(self, frame, fields, risk_cfg, now_s: float) -> None:
        dynamic = self.field_choice in ("Phi", "D") and len(frame.movers_xy) > 0
        key = (self.field_choice, frame.field_version, id(fields), _risk_key(risk_cfg), frame.grid_version)
        if key == self._field_key and not (dynamic and now_s - self._field_sent_at >= self.dynamic_field_period_s):
            return
        values = field_values(self.field_choice, fields, frame, risk_cfg)
        self._put_map_image("/risk/image", heatmap_rgba(values, vmax=field_vmax(self.field_choice, risk_cfg)),
                            fields.grid, Z_FIELD)
        self._field_key = key
        self._field_sent_at = now_s

    def _draw_paths(self, frame) -> None:
        self._segments("/path/raw", polyline_segments(frame.raw_path_xy, Z_PATH), (0.2, 0.3, 0.9), 0.05)
        pts, colors = trajectory_segments(frame.reference, self.v_max_mps)
        self._segments("/trajectory/spline", pts, colors if len(pts) else (0, 0, 0), 0.08)

    def _draw_rollouts(self, frame) -> None:
        pts, colors = rollout_segments(frame.rollouts_xy, frame.rollout_scores, bounds_m=self._map_bounds)
        self._segments("/rollouts/all", pts, colors if len(pts) else (0, 0, 0), 0.015)
        chosen = int(frame.chosen_rollout)
        r = np.asarray(frame.rollouts_xy)
        if 0 <= chosen < len(r):
            best = polyline_segments(r[chosen][inside_prefix(r[chosen : chosen + 1], self._map_bounds)[0]], Z_ROLLOUT + 0.005)
        else:
            best = np.zeros((0, 2, 3))
        self._segments("/rollouts/chosen", best, (0.1, 0.1, 1.0), 0.05)

    def _draw_dynamic(self, frame) -> None:
        self._segments("/robot/outline", footprint_segments(frame.footprint_xy, frame.pose_xyp), (0.9, 0.1, 0.1), 0.05)
        if self.view_3d:
            self._draw_robot_box(frame)
        self._segments(
            "/movers/discs", ring_segments(frame.movers_xy, frame.movers_radius_m, Z_ROBOT), (0.8, 0.2, 0.8), 0.05
        )
        self._segments("/movers/predictions", predictions_segments(frame.mover_predictions_xy), (0.8, 0.5, 0.8), 0.03)
        self._draw_markers(frame)

    def _draw_robot_box(self, frame) -> None:
        corners = np.asarray(frame.footprint_xy, dtype=float).reshape(-1, 2)
        x, y, psi = frame.pose_xyp
        if len(corners) >= 3:
            length = float(np.linalg.norm(corners[1] - corners[0]))
            width = float(np.linalg.norm(corners[2] - corners[1]))
        else:
            length, width = 0.82, 0.58
        handle = self._handles.get("/robot/box")
        if handle is None:
            handle = self._put(
                "/robot/box",
                lambda vis: self.scene.add_box("/robot/box", color=(200, 40, 40), dimensions=(length, width, 0.4), visible=vis),
            )
        handle.position = (x, y, 0.2)
        handle.wxyz = yaw_wxyz(psi)

    def _marker_radius_m(self) -> float | None:
        if self._map_bounds is None:
            return None  # sized to the map: wait until the map is drawn
        xmin, ymin, xmax, ymax = self._map_bounds
        return float(np.clip(0.012 * max(xmax - xmin, ymax - ymin), 0.12, 0.6))

    def _draw_markers(self, frame) -> None:
        for name, xy, color in (("start", frame.start_xy, (30, 160, 60)), ("goal", frame.goal_xy, (220, 150, 0))):
            key = f"/markers/{name}"
            handle = self._handles.get(key)
            if handle is None:
                radius = self._marker_radius_m()
                if radius is None:
                    continue
                handle = self._put(
                    key, lambda vis, c=color, k=key, r=radius: self.scene.add_icosphere(k, radius=r, color=c, visible=vis)
                )
            position = (float(xy[0]), float(xy[1]), 0.3)
            if tuple(handle.position) != position:
                handle.position = position


def _colors_u8(colors, shape) -> np.ndarray:
    """Per-point uint8 colours of ``shape`` from one RGB (0..1 floats) or per-point floats."""
    c = np.asarray(colors, dtype=float)
    if c.max(initial=0.0) <= 1.0:
        c = c * 255.0
    return np.broadcast_to(np.clip(c, 0, 255).astype(np.uint8), shape).copy()


def _risk_key(risk_cfg) -> tuple:
    return (risk_cfg.lambda1, risk_cfg.lambda2, risk_cfg.lambda3, risk_cfg.prediction_horizon_s)
