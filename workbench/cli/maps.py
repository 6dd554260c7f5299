"""`workbench maps random|info|convert|builtin`: make, inspect and convert map files.

    workbench maps random --density 0.25 --seed 3 --out maps/r25-3.yaml
    workbench maps info maps/warehouse.yaml --json
    workbench maps convert maps/office.yaml /tmp/office.map
    workbench maps builtin --out maps/
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from workbench.cli.common import add_config_arg, print_json
from workbench.errors import InputError

MAX_DENSITY = 0.6  # above this the rectangles leave no usable free space at 0.35 m inflation


def register(sub, help_text: str) -> None:
    p = sub.add_parser("maps", help=help_text)
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    r = actions.add_parser("random", help="a random rectangle map (the paper's section 4.1 maps)")
    r.add_argument("--density", type=float, required=True, metavar="D",
                   help=f"fraction of cells occupied before inflation, in (0, {MAX_DENSITY}] (0.25 = 25 %%)")
    r.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    r.add_argument("--out", required=True, metavar="PATH.yaml", help="output: .yaml (ROS, + .pgm) or .map (MovingAI)")
    r.add_argument("--size", type=float, nargs=2, default=(60.0, 60.0), metavar=("W", "H"),
                   help="map size in metres (default 60 60)")
    r.add_argument("--resolution", type=float, default=0.1, metavar="M", help="cell size in metres (default 0.1)")
    r.add_argument("--start", type=float, nargs=2, default=(2.0, 2.0), metavar=("X", "Y"),
                   help="kept clear for the robot (default 2 2)")
    r.add_argument("--goal", type=float, nargs=2, default=(55.0, 54.0), metavar=("X", "Y"),
                   help="kept clear for the robot (default 55 54)")
    r.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    add_config_arg(r)
    r.set_defaults(func=_random)

    i = actions.add_parser("info", help="size, resolution, occupied and free fractions of a map")
    i.add_argument("path", help="a .yaml (ROS map_server) or .map (MovingAI) file")
    i.add_argument("--resolution", type=float, default=0.1, metavar="M",
                   help="cell size for MovingAI files, which carry none (default 0.1)")
    i.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="with --goal: also report reachability")
    i.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="with --start: also report reachability")
    i.add_argument("--json", action="store_true", help="print a JSON object on stdout")
    add_config_arg(i)
    i.set_defaults(func=_info)

    c = actions.add_parser("convert", help="convert between ROS map_server (.yaml) and MovingAI (.map)")
    c.add_argument("src", metavar="IN")
    c.add_argument("dst", metavar="OUT")
    c.add_argument("--resolution", type=float, default=0.1, metavar="M",
                   help="cell size when reading a MovingAI file (default 0.1)")
    c.set_defaults(func=_convert)

    b = actions.add_parser("builtin", help="write the shipped maps (warehouse, office, random-15/25/35)")
    b.add_argument("--out", default="maps", metavar="DIR", help="output directory (default maps/)")
    b.add_argument("--only", metavar="NAME", action="append", help="write only this map (repeatable)")
    b.set_defaults(func=_builtin)


def _finite_positive(value: float, name: str) -> float:
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"{name} must be a positive number, got {value}")
    return value


def _random(args) -> int:
    from workbench.core.maps.mapgen import random_density_map
    from workbench.core.maps.mapio import save_map

    d = args.density
    if not math.isfinite(d) or not 0.0 < d <= MAX_DENSITY:
        raise InputError(f"--density must be a fraction in (0, {MAX_DENSITY}] (0.25 for 25 %), got {d}")
    _finite_positive(args.resolution, "--resolution")
    for v in args.size:
        _finite_positive(v, "--size")
    out = Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml", ".map"):
        raise InputError(f"--out must end in .yaml, .yml or .map, got {out}")
    grid = random_density_map(d, seed=args.seed, size_m=tuple(args.size), resolution_m=args.resolution,
                              start_xy=tuple(args.start), goal_xy=tuple(args.goal))
    written = save_map(grid, out, endpoints={"start": tuple(args.start), "goal": tuple(args.goal)})
    summary = _summary(grid, args.config)
    summary.update(files=[str(p) for p in written], seed=args.seed, density_target=d)
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {', '.join(str(p) for p in written)}: {_line(summary)}")
    return 0


def _summary(grid, config_path, unknown=None) -> dict:
    """The numbers `maps info` reports, from a grid and the config's inflation radius."""
    from workbench.config import load_config
    from workbench.core.maps.grid import inflate

    cfg = load_config(config_path)
    inflation = cfg.map.inflation_radius_m
    inflated = inflate(grid.occupied, inflation, grid.resolution_m)
    out = {
        "width_cells": grid.width,
        "height_cells": grid.height,
        "width_m": grid.size_m[0],
        "height_m": grid.size_m[1],
        "resolution_m": grid.resolution_m,
        "origin_xy": list(grid.origin_xy),
        "occupied_fraction": float(grid.occupied.mean()),
        "inflation_radius_m": inflation,
        "free_fraction_inflated": float((~inflated).mean()),
    }
    if unknown is not None:
        out["unknown_fraction"] = float(unknown.mean())
    return out


def _line(s: dict) -> str:
    text = (
        f"{s['width_cells']} x {s['height_cells']} cells ({s['width_m']:g} m x {s['height_m']:g} m) at "
        f"{s['resolution_m']:g} m, origin ({s['origin_xy'][0]:g}, {s['origin_xy'][1]:g}); "
        f"occupied {100 * s['occupied_fraction']:.2f} %"
    )
    if "unknown_fraction" in s:
        text += f" (of which unknown {100 * s['unknown_fraction']:.2f} %)"
    return text + f"; free after {s['inflation_radius_m']:g} m inflation {100 * s['free_fraction_inflated']:.2f} %"


def _info(args) -> int:
    from workbench.core.maps.mapio import ROS_EXTENSIONS, load_map, load_ros_map_layers

    path = Path(args.path)
    _finite_positive(args.resolution, "--resolution")
    unknown = None
    if path.suffix.lower() in ROS_EXTENSIONS:
        grid, unknown = load_ros_map_layers(path)
    else:
        grid = load_map(path, resolution_m=args.resolution)
    summary = {"path": str(path), **_summary(grid, args.config, unknown)}
    if (args.start is None) != (args.goal is None):
        raise InputError("--start and --goal go together")
    if args.start is not None:
        from workbench.config import load_config
        from workbench.core.maps.fields import static_fields
        from workbench.core.planning.reachability import check_endpoints, reachable

        fields = static_fields(grid, load_config(args.config))
        check_endpoints(fields, args.start, args.goal)  # InputError naming start or goal
        summary["reachable"] = reachable(fields, args.start, args.goal)
    if args.json:
        print_json(summary)
    else:
        line = f"{path}: {_line(summary)}"
        if "reachable" in summary:
            line += "; goal " + ("reachable" if summary["reachable"] else "NOT reachable") + " from start"
        print(line)
    return 0


def _convert(args) -> int:
    from workbench.core.maps.mapio import load_map, save_map

    _finite_positive(args.resolution, "--resolution")
    src, dst = Path(args.src), Path(args.dst)
    if src.resolve() == dst.resolve():
        raise InputError(f"input and output are the same file: {src}")
    grid = load_map(src, resolution_m=args.resolution)
    written = save_map(grid, dst)
    print(f"wrote {', '.join(str(p) for p in written)} ({grid.width} x {grid.height} cells)", file=sys.stderr)
    return 0


def _builtin(args) -> int:
    from workbench.core.maps.mapgen import BUILTIN_MAPS, builtin_map
    from workbench.core.maps.mapio import save_ros_map

    names = args.only or list(BUILTIN_MAPS)
    for name in names:
        if name not in BUILTIN_MAPS:
            raise InputError(f"unknown built-in map '{name}' (known: {', '.join(BUILTIN_MAPS)})")
    out = Path(args.out)
    for name in names:
        m = BUILTIN_MAPS[name]
        written = save_ros_map(builtin_map(name), out / f"{name}.yaml", endpoints={"start": m.start_xy, "goal": m.goal_xy})
        print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    return 0
