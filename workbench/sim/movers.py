"""Moving obstacles: kinematic pymunk bodies (discs or boxes) on scripted paths.

Three kinds of motion (speeds of 0.2-0.8 m/s are typical; 0 parks a mover):

- ``MoverSpec.straight(xy, velocity_xy)``: a straight line at constant speed, reversing
  wherever the next position would overlap an occupied cell or leave the map.
- ``MoverSpec.bounce(a, b, speed)``: back and forth between a and b, reversing at a, at b
  and, as above, at obstacles and map edges.
- ``MoverSpec.loop(points, speed)``: round and round a closed polyline of waypoints.

``MoverSpec.coerce(m)`` also takes a scenario mover (workbench.sim.scenario.MoverSpec:
position + velocity, or position + waypoints + speed).

Kinematic bodies have infinite mass and are never pushed back; so that one never crushes
the robot into a wall, a mover heading into the robot turns round when they touch
(straight, bounce) or waits until the robot is clear (loop). The contact itself is the
episode's collision. The planners see movers as ``workbench.core.maps.fields.Mover``::

    mover = MovingObstacle(space, MoverSpec.bounce((1, 1), (6, 1), 0.5), is_blocked)
    mover.step(0.005)
    mover.as_field_mover()   # Mover(position_xy, velocity_xy, radius_m)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pymunk

from workbench.core.maps.fields import Mover
from workbench.errors import InputError
from workbench.sim.contacts import MOVER

BlockedFn = Callable[[np.ndarray], bool]  # True if any of the (N, 2) world points is blocked


@dataclass(frozen=True)
class MoverSpec:
    """What a mover is and how it moves. Use the ``straight`` / ``bounce`` / ``loop`` constructors."""

    waypoints_xy: tuple[tuple[float, float], ...]
    speed_mps: float
    mode: str = "bounce"  # "straight" | "bounce" | "loop"
    radius_m: float = 0.3  # disc radius; ignored for boxes
    box_size_m: tuple[float, float] | None = None  # (length, width) makes it a box
    box_angle_rad: float = 0.0

    def __post_init__(self):
        pts = np.asarray(self.waypoints_xy, dtype=float)
        if self.mode not in ("straight", "bounce", "loop"):
            raise InputError(f"mover mode must be 'straight', 'bounce' or 'loop', got {self.mode!r}")
        need = 2
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < need or not np.all(np.isfinite(pts)):
            raise InputError(f"a {self.mode} mover needs at least {need} finite (x, y) waypoints, got {self.waypoints_xy!r}")
        if self.mode != "loop" and len(pts) != 2:
            raise InputError(f"a {self.mode} mover takes exactly 2 points, got {len(pts)}")
        if np.any(np.hypot(*np.diff(pts, axis=0).T) <= 0):
            raise InputError("mover waypoints must not repeat consecutively")
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise InputError(f"mover speed must be >= 0, got {self.speed_mps}")
        if self.box_size_m is None:
            if not self.radius_m > 0:
                raise InputError(f"mover radius must be positive, got {self.radius_m}")
        elif len(self.box_size_m) != 2 or min(self.box_size_m) <= 0:
            raise InputError(f"mover box size must be two positive numbers, got {self.box_size_m!r}")

    @classmethod
    def straight(cls, xy, velocity_xy, **shape) -> MoverSpec:
        """From ``xy`` along ``velocity_xy``; a zero velocity parks it."""
        x, y = map(float, xy)
        vx, vy = map(float, velocity_xy)
        speed = math.hypot(vx, vy)
        dx, dy = (vx / speed, vy / speed) if speed > 0 else (1.0, 0.0)
        return cls(waypoints_xy=((x, y), (x + dx, y + dy)), speed_mps=speed, mode="straight", **shape)

    @classmethod
    def coerce(cls, m) -> MoverSpec:
        """A MoverSpec from this class or from a scenario mover (duck-typed)."""
        if isinstance(m, cls):
            return m
        radius = float(getattr(m, "radius_m", 0.3))
        waypoints = tuple(getattr(m, "waypoints_xy", ()) or ())
        if waypoints:
            start = tuple(map(float, m.position_xy))
            points = [start] + [tuple(map(float, p)) for p in waypoints if tuple(map(float, p)) != start]
            if len(points) < 2:
                return cls.straight(start, (0.0, 0.0), radius_m=radius)
            return cls.loop(points, float(m.speed_mps), radius_m=radius)
        return cls.straight(m.position_xy, m.velocity_xy, radius_m=radius)

    @classmethod
    def bounce(cls, a, b, speed_mps: float, **shape) -> MoverSpec:
        return cls(waypoints_xy=(tuple(map(float, a)), tuple(map(float, b))), speed_mps=float(speed_mps), mode="bounce", **shape)

    @classmethod
    def loop(cls, points, speed_mps: float, **shape) -> MoverSpec:
        return cls(waypoints_xy=tuple(tuple(map(float, p)) for p in points), speed_mps=float(speed_mps), mode="loop", **shape)

    @property
    def bounding_radius_m(self) -> float:
        """Radius of the disc that holds the shape: what the planners are told."""
        if self.box_size_m is None:
            return float(self.radius_m)
        return 0.5 * math.hypot(*self.box_size_m)


def _outline_local(spec: MoverSpec, spacing_m: float) -> np.ndarray:
    """Points on the shape's outline (body frame), no further apart than ``spacing_m``."""
    if spec.box_size_m is None:
        n = max(int(math.ceil(2 * math.pi * spec.radius_m / spacing_m)), 8)
        a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        return spec.radius_m * np.column_stack([np.cos(a), np.sin(a)])
    hl, hw = 0.5 * spec.box_size_m[0], 0.5 * spec.box_size_m[1]
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    pts = []
    for p, q in itertools.pairwise(corners):
        n = max(int(math.ceil(np.hypot(*(q - p)) / spacing_m)), 1)
        pts.append(p + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (q - p))
    c, s = math.cos(spec.box_angle_rad), math.sin(spec.box_angle_rad)
    return np.vstack(pts) @ np.array([[c, s], [-s, c]])


class MovingObstacle:
    """One mover in a pymunk space, advanced by ``step(dt)`` before each ``space.step``.

    ``is_blocked(points)`` is the exact test against the map; ``is_clear(x, y, r)`` an
    optional cheap one that may say "certainly free" (a clearance lookup), so that the
    exact test runs only near obstacles. Path arithmetic is on plain floats: numpy's
    per-call overhead would dominate a 5 ms physics step.
    """

    def __init__(
        self,
        space: pymunk.Space,
        spec: MoverSpec,
        is_blocked: BlockedFn,
        check_spacing_m: float = 0.05,
        is_clear: Callable[[float, float, float], bool] | None = None,
    ):
        self.spec = spec
        self._is_blocked = is_blocked
        self._is_clear = is_clear
        self._pts = [tuple(map(float, p)) for p in spec.waypoints_xy]
        self._outline = _outline_local(spec, check_spacing_m)
        self._radius_m = spec.bounding_radius_m
        # Path state: the segment we are on, the distance along it, the direction of travel.
        self._seg = 0
        self._s_m = 0.0
        self._dir = 1.0
        self._xy = self._pts[0]
        self._vxy = (0.0, 0.0)
        self._waiting_for = None  # (robot body, distance) a loop mover waits for

        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.body.position = self._xy
        if spec.box_size_m is None:
            self.shape = pymunk.Circle(self.body, spec.radius_m)
        else:
            self.shape = pymunk.Poly.create_box(self.body, spec.box_size_m)
            self.body.angle = spec.box_angle_rad
        self.shape.collision_type = MOVER
        self.shape.friction = 0.5
        space.add(self.body, self.shape)

    @property
    def position_xy(self) -> tuple[float, float]:
        """Where the path puts the mover at the end of the current physics step."""
        return self._xy

    @property
    def velocity_xy(self) -> tuple[float, float]:
        return self._vxy

    # --- path geometry ---------------------------------------------------------------
    def _advance_loop(self, dist_m: float) -> tuple[float, float]:
        pts = self._pts
        n = len(pts)
        while True:
            (ax, ay), (bx, by) = pts[self._seg], pts[(self._seg + 1) % n]
            length = math.hypot(bx - ax, by - ay)
            if length > 0 and self._s_m + dist_m <= length:
                self._s_m += dist_m
                f = self._s_m / length
                return ax + (bx - ax) * f, ay + (by - ay) * f
            dist_m -= length - self._s_m
            self._seg = (self._seg + 1) % n
            self._s_m = 0.0

    def _blocked_at(self, x: float, y: float) -> bool:
        if self._is_clear is not None and self._is_clear(x, y, self._radius_m):
            return False
        return self._is_blocked(self._outline + (x, y))

    def _advance_line(self, dist_m: float) -> tuple[float, float]:
        (ax, ay), (bx, by) = self._pts
        length = math.hypot(bx - ax, by - ay)
        s_new = self._s_m + self._dir * dist_m
        if self.spec.mode == "bounce":
            # Reverse at the ends a and b (reflect the overshoot).
            if s_new > length:
                s_new, self._dir = 2 * length - s_new, -1.0
            elif s_new < 0.0:
                s_new, self._dir = -s_new, 1.0
        f = s_new / length
        x, y = ax + (bx - ax) * f, ay + (by - ay) * f
        if self._blocked_at(x, y):
            # Something is in the way: turn round and stay put this step.
            self._dir = -self._dir
            return self._xy
        self._s_m = s_new
        return x, y

    # --- the robot -----------------------------------------------------------------
    def robot_contact(self, robot_shape: pymunk.Shape) -> None:
        """Back off from the robot instead of crushing it (called when they start to touch).

        A kinematic body has infinite mass: pushing on, it would squeeze the robot into a
        wall. So a mover heading into the robot turns round (straight, bounce) or, on a
        loop that it must keep to, waits until the robot is clear of it.
        """
        body = robot_shape.body
        rx, ry = body.position
        x, y = self._xy
        vx, vy = self._vxy
        if vx * (rx - x) + vy * (ry - y) <= 0.0:
            return  # moving away or sideways: the robot ran into it
        if self.spec.mode == "loop":
            reach = max(math.hypot(*v) for v in robot_shape.get_vertices())
            self._waiting_for = (body, reach + self._radius_m + 0.05)
        else:
            self._dir = -self._dir

    def _still_waiting(self) -> bool:
        body, clear_m = self._waiting_for
        rx, ry = body.position
        if math.hypot(rx - self._xy[0], ry - self._xy[1]) > clear_m:
            self._waiting_for = None
        return self._waiting_for is not None

    # --- stepping --------------------------------------------------------------------
    def step(self, dt_s: float) -> None:
        """Set the body's velocity so that it reaches its next path point after ``dt_s``."""
        dist = 0.0 if self._waiting_for is not None and self._still_waiting() else self.spec.speed_mps * dt_s
        x, y = self._advance_loop(dist) if self.spec.mode == "loop" else self._advance_line(dist)
        x0, y0 = self._xy
        self._vxy = ((x - x0) / dt_s, (y - y0) / dt_s)
        # Put the body exactly where the path says (no drift from float integration) and
        # give it the velocity that contacts with the robot should see.
        self.body.position = self._xy
        self.body.velocity = self._vxy
        self._xy = (x, y)

    def as_field_mover(self) -> Mover:
        """The mover as the planners see it: a disc at constant velocity."""
        p = self.body.position
        return Mover(position_xy=(float(p.x), float(p.y)), velocity_xy=self._vxy, radius_m=self._radius_m)
