"""Collision types of the simulated world and the monitor that records robot contacts.

Every shape in the pymunk space carries one of the collision types below. The monitor
registers pymunk 7 handlers (``space.on_collision``) for robot-vs-everything and keeps
the first contact as the episode's collision::

    monitor = ContactMonitor(space, clock_s=lambda: world.time_s)
    ...  # space.step(dt)
    if monitor.collision: print(monitor.collision.kind, monitor.collision.t_s)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import pymunk

STATIC_OBSTACLE = 1  # boxes merged from occupied grid cells
MAP_BORDER = 2  # the four segments around the map
MOVER = 3  # kinematic moving obstacles
ROBOT = 4

_KIND = {STATIC_OBSTACLE: "static", MAP_BORDER: "border", MOVER: "mover"}


@dataclass(frozen=True)
class Collision:
    """The first contact of the robot: when, with what kind of thing, and where."""

    t_s: float
    kind: str  # "static" | "border" | "mover"
    point_xy: tuple[float, float]
    mover_index: int = -1  # index into the world's movers when kind == "mover"


class ContactMonitor:
    """Records robot contacts; physics still resolves them (nothing passes through)."""

    def __init__(
        self,
        space: pymunk.Space,
        clock_s: Callable[[], float],
        mover_index: Callable[[pymunk.Body], int],
        on_mover_contact: Callable[[int, pymunk.Shape], None] | None = None,
    ):
        self._clock_s = clock_s
        self._mover_index = mover_index
        self._on_mover_contact = on_mover_contact  # (mover index, the robot's shape) on touching
        self.collision: Collision | None = None
        self.contact_count = 0  # number of contact begin events (all of them, not only the first)
        for other in (STATIC_OBSTACLE, MAP_BORDER):
            space.on_collision(ROBOT, other, begin=self._begin)
        space.on_collision(ROBOT, MOVER, begin=self._begin)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        self.contact_count += 1
        a, b = arbiter.shapes
        other = b if a.collision_type == ROBOT else a
        if other.collision_type == MOVER and self._on_mover_contact is not None:
            robot = a if other is b else b
            self._on_mover_contact(self._mover_index(other.body), robot)
        if self.collision is not None:
            return
        points = arbiter.contact_point_set.points
        if points:
            p = points[0].point_a
            point = (float(p.x), float(p.y))
        else:
            point = (float("nan"), float("nan"))
        index = self._mover_index(other.body) if other.collision_type == MOVER else -1
        self.collision = Collision(t_s=self._clock_s(), kind=_KIND[other.collision_type], point_xy=point, mover_index=index)
