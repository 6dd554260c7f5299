"""Map generators: the paper's random rectangle maps and the built-in warehouse and office.

The random maps of the experiment in section 4.1 (60 m x 60 m, 0.1 m cells)::

    grid = random_density_map(0.25, seed=3)          # 25 % of cells occupied
    grid.occupied.mean()                             # ~0.25 (within a fraction of a percent)

Density is the fraction of cells occupied *before* inflation. Obstacles are
axis-aligned rectangles with sides uniform in 0.5-3 m, overlaps allowed, placed in the
order the generator draws them until the occupied fraction reaches the target; disks
around the start and goal are kept clear so the robot can stand there.

The built-in maps (``warehouse_map()``, ``office_map()``) are drawn from fixed layouts
so that ``workbench maps builtin --out maps/`` reproduces the shipped files exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.core.maps.grid import OccupancyGrid
from workbench.errors import InputError
from workbench.limits import check_raster

# Table 5 footprint and Table 3 inflation; the clear disk around start and goal must hold
# the footprint in any orientation (half its diagonal) plus the inflation, plus a cell.
ROBOT_HALF_DIAGONAL_M = math.hypot(0.82 / 2, 0.58 / 2)
INFLATION_RADIUS_M = 0.35
DEFAULT_CLEAR_RADIUS_M = round(ROBOT_HALF_DIAGONAL_M + INFLATION_RADIUS_M + 0.1, 2)  # 0.95 m

# The paper's random maps.
PAPER_SIZE_M = (60.0, 60.0)
PAPER_RESOLUTION_M = 0.1
PAPER_START_XY = (2.0, 2.0)
PAPER_GOAL_XY = (55.0, 54.0)
RECT_SIDE_RANGE_M = (0.5, 3.0)


@dataclass(frozen=True)
class Rectangles:
    """Axis-aligned rectangles in cell indices, half-open: rows [r0, r1), cols [c0, c1).

    Already clipped to the map; ``side_m`` keeps the drawn (unclipped) sides (N, 2) as
    (width, height) in metres.
    """

    r0: np.ndarray
    r1: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    side_m: np.ndarray

    def __len__(self) -> int:
        return len(self.r0)

    def head(self, k: int) -> Rectangles:
        return Rectangles(self.r0[:k], self.r1[:k], self.c0[:k], self.c1[:k], self.side_m[:k])


def draw_rectangles(
    rng: np.random.Generator,
    n: int,
    shape: tuple[int, int],
    resolution_m: float,
    side_range_m: tuple[float, float] = RECT_SIDE_RANGE_M,
) -> Rectangles:
    """``n`` rectangles with centres uniform over the map and sides uniform in ``side_range_m``.

    Centres (not corners) are uniform so that the border gets the same expected cover as
    the interior would if the map continued; rectangles sticking out are clipped.
    """
    h, w = shape
    lo, hi = side_range_m
    side_m = rng.uniform(lo, hi, size=(n, 2))
    centre_m = rng.uniform(0.0, 1.0, size=(n, 2)) * (w * resolution_m, h * resolution_m)
    side_cells = np.maximum(np.rint(side_m / resolution_m).astype(np.int64), 1)
    first = np.floor(centre_m / resolution_m - side_cells / 2.0 + 0.5).astype(np.int64)
    c0 = np.clip(first[:, 0], 0, w)
    c1 = np.clip(first[:, 0] + side_cells[:, 0], 0, w)
    r0 = np.clip(first[:, 1], 0, h)
    r1 = np.clip(first[:, 1] + side_cells[:, 1], 0, h)
    return Rectangles(r0, r1, c0, c1, side_m)


def rasterize(rects: Rectangles, shape: tuple[int, int]) -> np.ndarray:
    """Cells covered by any rectangle, via a 2-D cumulative sum of corner differences.

    Each rectangle adds +1 at (r0, c0) and (r1, c1) and -1 at (r0, c1) and (r1, c0);
    the 2-D prefix sum of that array is the number of rectangles covering each cell.
    Cost O(N + H*W) whatever the sizes.
    """
    h, w = shape
    diff = np.zeros((h + 1, w + 1), dtype=np.int32)
    np.add.at(diff, (rects.r0, rects.c0), 1)
    np.add.at(diff, (rects.r1, rects.c1), 1)
    np.add.at(diff, (rects.r0, rects.c1), -1)
    np.add.at(diff, (rects.r1, rects.c0), -1)
    count = diff.cumsum(axis=0).cumsum(axis=1)[:h, :w]
    return count > 0


def disk_mask(shape: tuple[int, int], resolution_m: float, centres_xy, radius_m: float,
              origin_xy=(0.0, 0.0)) -> np.ndarray:
    """Cells whose centres lie within ``radius_m`` of any of the world points ``centres_xy``."""
    h, w = shape
    ys = origin_xy[1] + (np.arange(h) + 0.5) * resolution_m
    xs = origin_xy[0] + (np.arange(w) + 0.5) * resolution_m
    mask = np.zeros(shape, dtype=bool)
    for cx, cy in centres_xy:  # a handful of points, each a vectorized disk
        mask |= (xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2 <= radius_m**2
    return mask


def _check_point(name: str, xy, size_m: tuple[float, float]) -> tuple[float, float]:
    x, y = float(xy[0]), float(xy[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{name} must be finite, got ({x}, {y})")
    if not (0.0 <= x < size_m[0] and 0.0 <= y < size_m[1]):
        raise InputError(f"{name} ({x}, {y}) is off the {size_m[0]:g} x {size_m[1]:g} m map")
    return x, y


def random_density_map(
    density: float,
    seed: int | np.random.Generator = 0,
    size_m: tuple[float, float] = PAPER_SIZE_M,
    resolution_m: float = PAPER_RESOLUTION_M,
    start_xy: tuple[float, float] | None = PAPER_START_XY,
    goal_xy: tuple[float, float] | None = PAPER_GOAL_XY,
    clear_radius_m: float = DEFAULT_CLEAR_RADIUS_M,
    side_range_m: tuple[float, float] = RECT_SIDE_RANGE_M,
) -> OccupancyGrid:
    """A random rectangle map whose occupied fraction (before inflation) is ``density``.

        grid = random_density_map(0.35, seed=7, size_m=(20, 20), goal_xy=(18, 18))

    Rectangles are drawn in batches and rasterized with a corner-difference cumsum; a
    bisection over "the first k rectangles" then picks the smallest k whose cover
    (minus the clear disks at start and goal) reaches the target, and that last
    rectangle is cut to as few rows as reach it, so the result overshoots by at most one
    row of one rectangle (<= 30 cells).
    ``start_xy`` / ``goal_xy`` may be None to keep no disk clear there.
    Same seed, same map.
    """
    density = float(density)
    if not math.isfinite(density) or not 0.0 < density < 1.0:
        raise InputError(f"density must be a fraction in (0, 1), got {density}")
    if not math.isfinite(resolution_m) or resolution_m <= 0:
        raise InputError(f"resolution must be positive, got {resolution_m}")
    size_m = (float(size_m[0]), float(size_m[1]))
    if not all(math.isfinite(s) and s > 0 for s in size_m):
        raise InputError(f"map size must be positive, got {size_m}")
    check_raster(size_m[0] / resolution_m, size_m[1] / resolution_m, resolution_m, "random map")  # before allocating
    lo, hi = side_range_m
    if not (0 < lo <= hi):
        raise InputError(f"rectangle side range must satisfy 0 < low <= high, got {side_range_m}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    shape = (int(round(size_m[1] / resolution_m)), int(round(size_m[0] / resolution_m)))
    if min(shape) < 1:
        raise InputError(f"map of {size_m} m at {resolution_m} m has no cells")

    points = [_check_point(n, p, size_m) for n, p in (("start", start_xy), ("goal", goal_xy)) if p is not None]
    keep_clear = disk_mask(shape, resolution_m, points, clear_radius_m) if points else np.zeros(shape, bool)
    target_cells = int(math.ceil(density * shape[0] * shape[1]))
    if target_cells > int((~keep_clear).sum()):
        raise InputError(f"density {density} cannot be reached with start and goal kept clear")

    # Expected cover of N random rectangles is 1 - exp(-N a / A); draw a bit more than
    # that estimate and top up if clipping at the border left the cover short.
    mean_area_cells = ((lo + hi) / 2 / resolution_m) ** 2
    estimate = -math.log(1.0 - density) * shape[0] * shape[1] / mean_area_cells
    batch = max(int(estimate * 1.25) + 8, 8)
    rects = draw_rectangles(rng, batch, shape, resolution_m, side_range_m)

    def cover(k: int) -> np.ndarray:
        return rasterize(rects.head(k), shape) & ~keep_clear

    for _ in range(64):
        if cover(len(rects)).sum() >= target_cells:
            break
        more = draw_rectangles(rng, batch, shape, resolution_m, side_range_m)
        rects = Rectangles(*(np.concatenate([getattr(rects, f), getattr(more, f)])
                             for f in ("r0", "r1", "c0", "c1", "side_m")))
    else:  # pragma: no cover - only reachable with absurd arguments
        raise InputError(f"could not reach density {density}")

    # Smallest k with cover(k) >= target: cover is monotone in k.
    lo_k, hi_k = 0, len(rects)
    while lo_k < hi_k:
        mid = (lo_k + hi_k) // 2
        if cover(mid).sum() >= target_cells:
            hi_k = mid
        else:
            lo_k = mid + 1
    return OccupancyGrid(_trim_last(rects, hi_k, cover, target_cells), resolution_m, (0.0, 0.0))


def _trim_last(rects: Rectangles, k: int, cover, target_cells: int) -> np.ndarray:
    """Cover of the first k rectangles with the k-th cut to as few rows as reach the target.

    One whole rectangle can be up to 2 % of a small test map; cutting it by rows keeps it a
    rectangle and lands within one row (<= 30 cells) of the target.
    """
    if k == 0:
        return cover(0)
    before = cover(k - 1)
    need = target_cells - int(before.sum())
    r0, r1, c0, c1 = (int(getattr(rects, f)[k - 1]) for f in ("r0", "r1", "c0", "c1"))
    full = cover(k)
    added_per_row = (full[r0:r1, c0:c1] & ~before[r0:r1, c0:c1]).sum(axis=1)
    rows = int(np.searchsorted(np.cumsum(added_per_row), need)) + 1  # first prefix reaching need
    out = before.copy()
    out[r0 : r0 + rows, c0:c1] |= full[r0 : r0 + rows, c0:c1]
    return out


# --- built-in maps -----------------------------------------------------------------


class _Canvas:
    """A boolean grid painted with axis-aligned boxes given in metres.

    A cell is painted when its centre lies inside the box, so a box 1.0 m wide covers
    exactly 10 cells at 0.1 m and a gap 1.0 m wide leaves exactly 10 free cells.
    """

    def __init__(self, size_m: tuple[float, float], resolution_m: float):
        self.res = resolution_m
        self.occ = np.zeros((int(round(size_m[1] / resolution_m)), int(round(size_m[0] / resolution_m))), bool)
        self._xs = (np.arange(self.occ.shape[1]) + 0.5) * resolution_m
        self._ys = (np.arange(self.occ.shape[0]) + 0.5) * resolution_m

    def box(self, x0: float, y0: float, x1: float, y1: float, value: bool = True) -> None:
        cols = (self._xs > min(x0, x1)) & (self._xs < max(x0, x1))
        rows = (self._ys > min(y0, y1)) & (self._ys < max(y0, y1))
        self.occ[np.ix_(rows, cols)] = value

    def clear(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.box(x0, y0, x1, y1, value=False)

    def walls(self, thickness_m: float) -> None:
        """A wall of ``thickness_m`` along the whole border."""
        h, w = self.occ.shape[0] * self.res, self.occ.shape[1] * self.res
        t = thickness_m
        self.box(0, 0, w, t)
        self.box(0, h - t, w, h)
        self.box(0, 0, t, h)
        self.box(w - t, 0, w, h)

    def grid(self) -> OccupancyGrid:
        return OccupancyGrid(self.occ, self.res, (0.0, 0.0))


# The narrow passage of the warehouse: free gap between the east rack column and the east
# wall. Under 1.4 m (the risk field's narrow-passage width) but more than twice the 0.35 m
# inflation plus a cell, so the inflated robot still fits.
WAREHOUSE_NARROW_GAP_M = 1.1


def warehouse_map(resolution_m: float = PAPER_RESOLUTION_M) -> OccupancyGrid:
    """A 40 m x 30 m warehouse: loading dock, a partition with two openings, rack rows.

        grid = warehouse_map()          # 400 x 300 cells at 0.1 m

    Layout (x east, y north, metres):
    - outer walls 0.3 m; dock area x < 8 with pallets;
    - partition wall at x = 8.0-8.3 with a 3 m gate (y 13-16) and a 1.2 m door (y 25-26.2);
    - racks 0.9 m deep in two columns (x 10-21 and 24-38.6), seven rows, aisles 2.2 m;
      the cross-aisle x 21-24 has pillars; the east rack column stops 1.1 m short of the
      east wall (x 38.6-39.7), the narrow passage; the east aisle at y 8.0-10.2 is
      closed at its west end, so reaching it needs the narrow passage;
    - a packing table block in the south-west of the storage hall.
    """
    c = _Canvas((40.0, 30.0), resolution_m)
    c.walls(0.3)
    # Partition between dock and storage, with a wide gate and a narrow door.
    c.box(8.0, 0.3, 8.3, 29.7)
    c.clear(8.0, 13.0, 8.3, 16.0)
    c.clear(8.0, 25.0, 8.3, 26.2)
    # Pallets waiting in the dock (1.2 m x 1.0 m each).
    for x, y in [(2.0, 8.0), (4.5, 8.0), (2.0, 20.0), (4.5, 21.5), (2.5, 26.0)]:
        c.box(x, y, x + 1.2, y + 1.0)
    # Rack rows: 0.9 m deep, aisles 2.2 m, first row at y = 4.
    rack_y = [4.0 + k * 3.1 for k in range(7)]
    for y in rack_y:
        c.box(10.0, y, 21.0, y + 0.9)
        c.box(24.0, y, 40.0 - 0.3 - WAREHOUSE_NARROW_GAP_M, y + 0.9)
    # One east aisle (y 8.0-10.2) is closed at its west end, so it can only be entered
    # from the east, through the narrow passage.
    c.box(24.0, rack_y[1] + 0.9, 24.3, rack_y[2])
    # Pillars in the cross-aisle (0.4 m square), between rack rows.
    for y in rack_y[:-1]:
        c.box(22.3, y + 1.35, 22.7, y + 1.75)
    # Packing tables near the gate.
    c.box(10.0, 1.2, 14.0, 2.4)
    c.box(16.0, 1.2, 19.0, 2.4)
    return c.grid()


def office_map(resolution_m: float = PAPER_RESOLUTION_M) -> OccupancyGrid:
    """A 30 m x 20 m office: a 2 m east-west corridor, rooms on both sides, 1 m doors.

        grid = office_map()             # 300 x 200 cells at 0.1 m

    Layout: outer walls 0.3 m, inner walls 0.2 m; the corridor runs at y 9-11; five rooms
    north and five south of it (x 0.3-24, each 4.74 m wide), an open-plan area at the east
    end (x > 24) with desks. Every room has a 1 m door to the corridor; two neighbouring
    rooms are also joined by an inner door. Rooms hold desks and tables.
    """
    c = _Canvas((30.0, 20.0), resolution_m)
    c.walls(0.3)
    wall = 0.2
    # Corridor walls (north and south), open-plan boundary at x = 24.
    c.box(0.3, 8.8, 24.0, 9.0)
    c.box(0.3, 11.0, 24.0, 11.2)
    c.box(24.0 - wall, 0.3, 24.0, 8.8)
    c.box(24.0 - wall, 11.2, 24.0, 19.7)
    # Room dividers.
    room_x = np.linspace(0.3, 24.0 - wall, 6)
    for x in room_x[1:-1]:
        c.box(x - wall / 2, 0.3, x + wall / 2, 8.8)
        c.box(x - wall / 2, 11.2, x + wall / 2, 19.7)
    # Doors: 1 m, at different places along each room's corridor wall.
    offsets = [1.0, 2.8, 1.6, 3.0, 0.8]
    for k in range(5):
        x0 = room_x[k] + offsets[k]
        c.clear(x0, 8.8, x0 + 1.0, 9.0)  # south room door
        x1 = room_x[k] + offsets[(k + 2) % 5]
        c.clear(x1, 11.0, x1 + 1.0, 11.2)  # north room door
    # Inner doors: between the first two south rooms, and into the open-plan area.
    c.clear(room_x[1] - wall, 4.0, room_x[1] + wall, 5.0)
    c.clear(24.0 - wall - 0.01, 3.0, 24.0 + 0.01, 4.2)
    c.clear(24.0 - wall - 0.01, 15.5, 24.0 + 0.01, 16.7)
    # Furniture: a desk (1.6 x 0.8 m) in each room against the outer wall, a meeting table.
    for k in range(5):
        x = room_x[k] + 1.5
        c.box(x, 0.3, x + 1.6, 1.1)  # south rooms
        c.box(x + 0.6, 18.9, x + 2.2, 19.7)  # north rooms
    c.box(room_x[2] + 1.2, 14.0, room_x[2] + 3.6, 15.6)  # meeting table, north room 3
    # Open-plan desks (east of x = 24), in two islands, and a kitchen counter.
    c.box(25.5, 5.0, 28.5, 6.6)
    c.box(25.5, 13.4, 28.5, 15.0)
    c.box(29.1, 8.0, 29.7, 12.0)
    return c.grid()


@dataclass(frozen=True)
class BuiltinMap:
    """A shipped map: how to make it and a start/goal pair that exercises it."""

    name: str
    make: object  # () -> OccupancyGrid
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    description: str


# Seeds of the shipped random maps, fixed once and chosen so that start and goal are
# connected (the benchmark draws its own seeds and reports solvable and unsolvable maps).
BUILTIN_RANDOM_SEEDS = {15: 15, 25: 29, 35: 35}


def _random_builtin(percent: int) -> BuiltinMap:
    return BuiltinMap(
        name=f"random-{percent}",
        make=lambda: random_density_map(percent / 100.0, seed=BUILTIN_RANDOM_SEEDS[percent]),
        start_xy=PAPER_START_XY,
        goal_xy=PAPER_GOAL_XY,
        description=(
            f"60 m x 60 m, {percent} % of cells occupied by 0.5-3 m rectangles "
            f"(seed {BUILTIN_RANDOM_SEEDS[percent]}), the paper's section 4.1 setting"
        ),
    )


BUILTIN_MAPS: dict[str, BuiltinMap] = {
    m.name: m
    for m in [
        BuiltinMap(
            "warehouse",
            warehouse_map,
            (4.0, 14.5),
            (30.0, 9.1),
            "40 m x 30 m: dock, partition with a 3 m gate and a 1.2 m door, 14 rack rows; "
            "the goal aisle is closed to the west, so the path runs through the 1.1 m passage "
            "along the east wall",
        ),
        BuiltinMap(
            "office",
            office_map,
            (2.5, 4.5),
            (16.75, 15.0),
            "30 m x 20 m: corridor, ten rooms with 1 m doors, open-plan area; "
            "from the south-west room across the corridor into a north room",
        ),
        _random_builtin(15),
        _random_builtin(25),
        _random_builtin(35),
    ]
}


def builtin_map(name: str) -> OccupancyGrid:
    """The grid of a shipped map by name (``warehouse``, ``office``, ``random-25``, ...)."""
    if name not in BUILTIN_MAPS:
        raise InputError(f"unknown built-in map '{name}' (known: {', '.join(BUILTIN_MAPS)})")
    return BUILTIN_MAPS[name].make()
