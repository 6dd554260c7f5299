"""Scenario files: a map, start and goal, movers, scripted events and a time limit.

A scenario is a TOML file; the built-in ones live in ``maps/scenarios/`` and load by
name, any other file by path::

    sc = load_scenario("unknown-intrusion")
    sc = load_scenario("random-nav", density=0.25, seed=3)
    sc = load_scenario("my_runs/corridor.toml")

File layout (every section but ``movers`` / ``events`` is required)::

    name = "unknown-intrusion"
    time_limit_s = 60.0
    [map]                                  # one of three sources:
    size_m = [14.0, 10.0]                  #   inline: a hall with walls and rectangles
    resolution_m = 0.1
    border_m = 0.2
    rectangles = [[x0, y0, x1, y1], ...]
    # file = "../warehouse.yaml"           #   a map file, relative to this file
    # generator = "random_density"         #   the 60 x 60 m maps of section 4.1
    # density = 0.25                       #   (the map seed is the run's seed)
    [start]
    xy = [1.2, 5.0]
    heading_rad = 0.0
    [goal]
    xy = [12.8, 5.0]
    [[movers]]                             # constant velocity with bounce ...
    xy = [7.0, 0.8]
    velocity_xy = [0.0, 0.5]
    radius_m = 0.3
    # waypoints = [[..], [..]]             # ... or a waypoint loop at speed_mps
    [random_movers]                        # optional: count movers at seeded random places
    count = 3
    speed_range_mps = [0.2, 0.8]
    [[events]]                             # scripted, unknown at planning time
    kind = "add_rectangle"                 # or "spawn_mover" (with a [events.mover] table)
    rect = [6.6, 4.5, 7.4, 5.5]
    robot_within_m = 4.0                   # fire when the robot comes this close, or at t_s
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from workbench.core.maps.grid import OccupancyGrid
from workbench.errors import InputError
from workbench.fileio import read_toml

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "maps" / "scenarios"

# Movers keep this far from the start and the goal when placed at random, so that a run
# never begins or ends inside one.
_RANDOM_MOVER_KEEP_CLEAR_M = 4.0


@dataclass(frozen=True)
class MoverSpec:
    """A moving obstacle: a disc moving at constant velocity (bouncing) or looping waypoints."""

    position_xy: tuple[float, float]
    velocity_xy: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.3
    waypoints_xy: tuple[tuple[float, float], ...] = ()
    speed_mps: float = 0.0


@dataclass(frozen=True)
class ScriptedEvent:
    """A change of the world the planner does not know in advance.

    Fires at ``t_s`` or when the robot's centre comes within ``robot_within_m`` of the
    event's place (rectangle centre or mover position), whichever is given.
    """

    kind: str  # "add_rectangle" | "spawn_mover"
    t_s: float | None = None
    robot_within_m: float | None = None
    rect_xyxy: tuple[float, float, float, float] | None = None
    mover: MoverSpec | None = None

    @property
    def place_xy(self) -> tuple[float, float]:
        if self.rect_xyxy is not None:
            x0, y0, x1, y1 = self.rect_xyxy
            return (0.5 * (x0 + x1), 0.5 * (y0 + y1))
        return self.mover.position_xy


@dataclass(frozen=True, eq=False)
class Scenario:
    name: str
    grid: OccupancyGrid
    start_xy: tuple[float, float]
    start_heading_rad: float | None
    goal_xy: tuple[float, float]
    movers: tuple[MoverSpec, ...] = ()
    events: tuple[ScriptedEvent, ...] = ()
    time_limit_s: float = 120.0
    source: str = ""
    description: str = ""
    params: dict = field(default_factory=dict)  # e.g. density and seed of random-nav
    # Where start and goal came from, for the page to say (a scenario file, a map file's
    # start/goal keys, the farthest free pair, --start/--goal, a click in the page).
    start_from: str = "scenario file"
    goal_from: str = "scenario file"

    def with_start(self, xy, origin: str = "set in the page") -> Scenario:
        return replace(self, start_xy=(float(xy[0]), float(xy[1])), start_from=origin)

    def with_goal(self, xy, origin: str = "set in the page") -> Scenario:
        return replace(self, goal_xy=(float(xy[0]), float(xy[1])), goal_from=origin)

    def with_endpoints(self, start_xy=None, goal_xy=None, origin: str = "command line") -> Scenario:
        """Start and/or goal replaced and checked: InputError if one is off the map or
        the robot's body there would overlap an obstacle (``--start X Y --goal X Y``)."""
        sc = self
        for what, xy in (("start", start_xy), ("goal", goal_xy)):
            if xy is None:
                continue
            point = _point(xy, self.source or self.name, f"--{what}")
            _check_free(self.grid, point, f"--{what}", None)
            sc = sc.with_start(point, origin) if what == "start" else sc.with_goal(point, origin)
        return sc


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (files in maps/scenarios/)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(source: str | Path, density: float | None = None, seed: int = 0, config=None) -> Scenario:
    """A built-in scenario by name or a scenario file by path; a plain map file gets defaults.

    ``density`` overrides the map density of generated maps; ``seed`` draws generated
    maps and random movers (same seed, same scenario). ``config`` (default: the paper's)
    sizes the robot for which a plain map without start/goal keys gets its farthest
    free pair.
    """
    source = str(source)
    path = Path(source)
    if path.suffix.lower() in (".yaml", ".yml", ".map") and path.exists():
        return _from_plain_map(path, config)
    if path.suffix.lower() != ".toml":
        path = SCENARIO_DIR / f"{source}.toml"
        if not path.exists():
            raise InputError(f"unknown scenario '{source}' (valid: {', '.join(scenario_names())}, or a .toml file)")
    data = read_toml(path, "scenario file")
    return parse_scenario(data, base_dir=path.parent, label=str(path), density=density, seed=seed)


# --- parsing --------------------------------------------------------------------------


def _need(data: dict, key: str, label: str, where: str = ""):
    if not isinstance(data, dict) or key not in data:
        raise InputError(f"scenario {label}: missing field '{where}{key}'")
    return data[key]


def _point(value, label: str, where: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"scenario {label}: {where} must be [x, y] in metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"scenario {label}: {where} must be finite, got {value!r}")
    return (x, y)


def _number(value, label: str, where: str, lo: float = -math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < lo:
        raise InputError(f"scenario {label}: {where} must be a number >= {lo:g}, got {value!r}")
    return float(value)


def _rect(value, label: str, where: str) -> tuple[float, float, float, float]:
    try:
        x0, y0, x1, y1 = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"scenario {label}: {where} must be [x0, y0, x1, y1], got {value!r}") from None
    if not (x1 > x0 and y1 > y0):
        raise InputError(f"scenario {label}: {where} must have x1 > x0 and y1 > y0, got {value!r}")
    return (x0, y0, x1, y1)


def rect_cells(grid: OccupancyGrid, rect_xyxy) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the cells whose centres lie inside a world rectangle."""
    x0, y0, x1, y1 = rect_xyxy
    ox, oy = grid.origin_xy
    res = grid.resolution_m
    c0 = max(int(math.ceil((x0 - ox) / res - 0.5)), 0)
    c1 = min(int(math.floor((x1 - ox) / res - 0.5)), grid.width - 1)
    r0 = max(int(math.ceil((y0 - oy) / res - 0.5)), 0)
    r1 = min(int(math.floor((y1 - oy) / res - 0.5)), grid.height - 1)
    if c1 < c0 or r1 < r0:
        return np.zeros(0, int), np.zeros(0, int)
    rr, cc = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    return rr.ravel(), cc.ravel()


def _hall_grid(m: dict, label: str) -> OccupancyGrid:
    w, h = _point(_need(m, "size_m", label, "map."), label, "map.size_m")
    res = _number(m.get("resolution_m", 0.1), label, "map.resolution_m", 1e-3)
    border = _number(m.get("border_m", 0.2), label, "map.border_m", 0.0)
    shape = (int(round(h / res)), int(round(w / res)))
    if min(shape) < 2:
        raise InputError(f"scenario {label}: map.size_m {w} x {h} m has too few cells at {res} m")
    occ = np.zeros(shape, bool)
    b = int(round(border / res))
    if b > 0:
        occ[:b, :] = occ[-b:, :] = True
        occ[:, :b] = occ[:, -b:] = True
    grid = OccupancyGrid(occ, res)
    for i, r in enumerate(m.get("rectangles", [])):
        rows, cols = rect_cells(grid, _rect(r, label, f"map.rectangles[{i}]"))
        occ[rows, cols] = True
    return OccupancyGrid(occ, res)


def _map_grid(m: dict, base_dir: Path, label: str, density: float | None, seed: int) -> tuple[OccupancyGrid, dict]:
    if not isinstance(m, dict):
        raise InputError(f"scenario {label}: [map] must be a table")
    if "file" in m:
        from workbench.core.maps.mapio import load_map

        return load_map(base_dir / str(m["file"])), {}
    if "generator" in m:
        gen = m["generator"]
        if gen != "random_density":
            raise InputError(f"scenario {label}: unknown map.generator '{gen}' (valid: random_density)")
        from workbench.core.maps import mapgen

        d = density if density is not None else _number(_need(m, "density", label, "map."), label, "map.density", 0.0)
        size = _point(m.get("size_m", mapgen.PAPER_SIZE_M), label, "map.size_m")
        grid = mapgen.random_density_map(d, seed=seed, size_m=size, resolution_m=float(m.get("resolution_m", 0.1)),
                                         start_xy=None, goal_xy=None)
        return grid, {"density": d, "map_seed": seed}
    if "size_m" in m:
        return _hall_grid(m, label), {}
    raise InputError(f"scenario {label}: [map] needs one of 'file', 'generator' or 'size_m'")


def _mover(d: dict, label: str, where: str) -> MoverSpec:
    pos = _point(_need(d, "xy", label, f"{where}."), label, f"{where}.xy")
    radius = _number(d.get("radius_m", 0.3), label, f"{where}.radius_m", 0.01)
    if "waypoints" in d:
        wps = tuple(_point(p, label, f"{where}.waypoints[{i}]") for i, p in enumerate(d["waypoints"]))
        if len(wps) < 1:
            raise InputError(f"scenario {label}: {where}.waypoints needs at least one point")
        speed = _number(_need(d, "speed_mps", label, f"{where}."), label, f"{where}.speed_mps", 0.0)
        return MoverSpec(pos, (0.0, 0.0), radius, wps, speed)
    vel = _point(_need(d, "velocity_xy", label, f"{where}."), label, f"{where}.velocity_xy")
    return MoverSpec(pos, vel, radius)


def _event(d: dict, label: str, where: str) -> ScriptedEvent:
    kind = _need(d, "kind", label, f"{where}.")
    t_s = _number(d["t_s"], label, f"{where}.t_s", 0.0) if "t_s" in d else None
    within = _number(d["robot_within_m"], label, f"{where}.robot_within_m", 0.0) if "robot_within_m" in d else None
    if t_s is None and within is None:
        raise InputError(f"scenario {label}: missing field '{where}.t_s' (or '{where}.robot_within_m')")
    if kind == "add_rectangle":
        return ScriptedEvent(kind, t_s, within, rect_xyxy=_rect(_need(d, "rect", label, f"{where}."), label, f"{where}.rect"))
    if kind == "spawn_mover":
        return ScriptedEvent(kind, t_s, within, mover=_mover(_need(d, "mover", label, f"{where}."), label, f"{where}.mover"))
    raise InputError(f"scenario {label}: {where}.kind '{kind}' is unknown (valid: add_rectangle, spawn_mover)")


def _random_movers(spec: dict, grid: OccupancyGrid, start, goal, rng: np.random.Generator, label: str) -> list[MoverSpec]:
    """Movers at seeded random free places, random headings, speeds uniform in the range."""
    count = int(_number(spec.get("count", 3), label, "random_movers.count", 0))
    lo, hi = _point(spec.get("speed_range_mps", (0.2, 0.8)), label, "random_movers.speed_range_mps")
    radius = _number(spec.get("radius_m", 0.3), label, "random_movers.radius_m", 0.01)
    # A mover needs its disc plus a cell of free space around its centre.
    from scipy import ndimage

    clearance = ndimage.distance_transform_edt(~grid.occupied) * grid.resolution_m
    ys, xs = np.nonzero(clearance > radius + 2 * grid.resolution_m)
    centres = grid.cell_to_world(np.column_stack([xs, ys]))
    far = (np.hypot(*(centres - start).T) > _RANDOM_MOVER_KEEP_CLEAR_M) & (np.hypot(*(centres - goal).T) > _RANDOM_MOVER_KEEP_CLEAR_M)
    centres = centres[far]
    if len(centres) < count:
        raise InputError(f"scenario {label}: no free space for {count} random movers")
    picks = rng.choice(len(centres), size=count, replace=False)
    heading = rng.uniform(-math.pi, math.pi, size=count)
    speed = rng.uniform(lo, hi, size=count)
    return [
        MoverSpec((float(centres[i, 0]), float(centres[i, 1])),
                  (float(s * math.cos(a)), float(s * math.sin(a))), radius)
        for i, a, s in zip(picks, heading, speed)
    ]


def parse_scenario(data: dict, base_dir: Path = SCENARIO_DIR, label: str = "scenario",
                   density: float | None = None, seed: int = 0) -> Scenario:
    """A validated Scenario from the parsed TOML tables (see the module docstring)."""
    name = str(data.get("name", Path(label).stem))
    grid, params = _map_grid(_need(data, "map", label), base_dir, label, density, seed)
    start = _need(data, "start", label)
    start_xy = _point(_need(start, "xy", label, "start."), label, "start.xy")
    heading = start.get("heading_rad")
    heading = None if heading is None else _number(heading, label, "start.heading_rad")
    goal_xy = _point(_need(_need(data, "goal", label), "xy", label, "goal."), label, "goal.xy")
    time_limit = _number(data.get("time_limit_s", 120.0), label, "time_limit_s", 0.1)
    movers = [_mover(m, label, f"movers[{i}]") for i, m in enumerate(data.get("movers", []))]
    events = [_event(e, label, f"events[{i}]") for i, e in enumerate(data.get("events", []))]

    if "generator" in data["map"]:
        # Generated maps keep the start and the goal clear as the paper's generator does.
        grid = _clear_disks(grid, [start_xy, goal_xy])
    if "random_movers" in data:
        rng = np.random.default_rng([int(seed), 7919])  # a stream of its own: the map draws from seed
        movers += _random_movers(data["random_movers"], grid, np.asarray(start_xy), np.asarray(goal_xy), rng, label)

    _check_free(grid, start_xy, "start", label)
    _check_free(grid, goal_xy, "goal", label)
    for i, m in enumerate(movers):
        _check_mover(grid, m, f"movers[{i}]", label)
    for i, e in enumerate(events):
        if e.mover is not None:
            _check_mover(grid, e.mover, f"events[{i}].mover", label)
    return Scenario(name=name, grid=grid, start_xy=start_xy, start_heading_rad=heading, goal_xy=goal_xy,
                    movers=tuple(movers), events=tuple(events), time_limit_s=time_limit, source=label,
                    description=str(data.get("description", "")), params={**params, "seed": seed})


def _clear_disks(grid: OccupancyGrid, points) -> OccupancyGrid:
    from workbench.core.maps import mapgen

    mask = mapgen.disk_mask(grid.shape, grid.resolution_m, points, mapgen.DEFAULT_CLEAR_RADIUS_M, grid.origin_xy)
    return OccupancyGrid(grid.occupied & ~mask, grid.resolution_m, grid.origin_xy)


def _from_plain_map(path: Path, config=None) -> Scenario:
    """A plain map file as a scenario: the start and goal of its YAML's ``start``/``goal``
    keys, and for a missing one the end of the farthest free pair (where the robot, and
    the monitor's margin around it, can turn on the spot)."""
    from workbench.config import Config
    from workbench.core.footprint import robot_radius_m
    from workbench.core.maps.fields import static_fields
    from workbench.core.maps.mapio import load_map, read_ros_endpoints
    from workbench.core.planning.endpoints import farthest_free_pair
    from workbench.core.safety import wall_margin_m

    grid = load_map(path)
    given = read_ros_endpoints(path)
    found = {}
    if len(given) < 2:
        cfg = config or Config()
        try:
            pair = farthest_free_pair(static_fields(grid, cfg), robot_radius_m(cfg) + wall_margin_m(cfg))
        except InputError as exc:
            raise InputError(f"map {path}: {exc}") from None
        found = dict(zip(("start", "goal"), pair))
    ends = {**found, **given}
    origin = {k: "map file" if k in given else "farthest free pair" for k in ends}
    for what in ("start", "goal"):
        if what in given:
            _check_free(grid, ends[what], what, str(path))
    return Scenario(name=path.stem, grid=grid, start_xy=ends["start"], start_heading_rad=None, goal_xy=ends["goal"],
                    source=str(path), start_from=origin["start"], goal_from=origin["goal"])


# --- validation -----------------------------------------------------------------------


def _check_free(grid: OccupancyGrid, xy, what: str, label: str | None) -> None:
    where = f"scenario {label}: " if label else ""
    if not bool(grid.in_bounds(np.asarray(xy))):
        xmin, ymin, xmax, ymax = grid.bounds_m
        raise InputError(f"{where}{what} ({xy[0]:g}, {xy[1]:g}) is off the map [{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}] m")
    # The robot's body must fit: no occupied cell within its half-width of the centre.
    if _disc_hits(grid, xy, 0.29):
        raise InputError(f"{where}{what} ({xy[0]:g}, {xy[1]:g}) is inside an obstacle")


def _check_mover(grid: OccupancyGrid, m: MoverSpec, what: str, label: str) -> None:
    if not bool(grid.in_bounds(np.asarray(m.position_xy))) or _disc_hits(grid, m.position_xy, m.radius_m):
        raise InputError(f"scenario {label}: {what} at {m.position_xy} is inside a wall or an obstacle")


def _disc_hits(grid: OccupancyGrid, xy, radius_m: float) -> bool:
    """True if any occupied cell centre lies within ``radius_m`` of ``xy``."""
    res = grid.resolution_m
    k = int(math.ceil(radius_m / res)) + 1
    c = grid.world_to_cell(np.asarray(xy, float))
    r0, r1 = max(c[1] - k, 0), min(c[1] + k + 1, grid.height)
    c0, c1 = max(c[0] - k, 0), min(c[0] + k + 1, grid.width)
    if r0 >= r1 or c0 >= c1:
        return True
    rr, cc = np.mgrid[r0:r1, c0:c1]
    centres = grid.cell_to_world(np.stack([cc, rr], axis=-1))
    near = np.hypot(centres[..., 0] - xy[0], centres[..., 1] - xy[1]) <= radius_m
    return bool((grid.occupied[r0:r1, c0:c1] & near).any())
