"""`workbench bench planning`: the experiment of section 4.1 (Table 4, Fig. 5).

Each trial is one random map (density d, seed s) on which every requested planner and
the any-angle reference run, so all planners see exactly the same maps, limits and
validity check. Metrics come from the one planning pipeline (`core.planning.solve`).
Outputs in ``--out``: ``planning_trials.csv`` (every planner on every map),
``planning_summary.md`` (a table per density, the ratio and stage tables),
``planning_success.png`` (Fig. 5) and ``planning_stages.png`` (where each planner's time goes).
"""

from __future__ import annotations

import argparse
import base64
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from workbench.bench.args import add_sweep_arguments, parse_densities
from workbench.bench.executors import backend_from_args
from workbench.bench.ompl_log import log_paths, write_ompl_logs
from workbench.bench.report import line_plot, markdown_table, nanmean, nanmedian, percent, stacked_bar_plot, write_csv
from workbench.bench.runner import partial_path, run_trials
from workbench.config import Config, load_config, to_toml
from workbench.core.maps.mapgen import PAPER_GOAL_XY, PAPER_RESOLUTION_M, PAPER_SIZE_M, PAPER_START_XY
from workbench.errors import InputError
from workbench.fileio import check_writable

DEFAULT_PLANNERS = "ipc,rrtstar,hybrid-astar,dwa"
REFERENCE_PLANNER = "theta-star"  # any-angle shortest-length reference


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sweep_arguments(p, "out/bench-planning")
    p.add_argument("--planners", default=DEFAULT_PLANNERS, help=f"comma-separated (default {DEFAULT_PLANNERS})")
    p.add_argument("--map-size", default="60,60", metavar="W,H", help="random maps' size in metres (default 60,60, the "
                   "paper's; start and goal then sit 2 m from two corners, as the paper's (2, 2) -> (55, 54))")
    p.add_argument("--resolution", type=float, default=0.1, help="random maps' cell size in metres (default 0.1)")
    p.add_argument("--maps", metavar="FILE,...", help="plan on these map files instead of random maps (their YAML "
                   "start/goal keys, else the farthest free pair); --densities and --trials are then not used")
    p.add_argument("--ompl-log", metavar="FILE", help="also write OMPL benchmark logs for ompl_benchmark_statistics.py / "
                   "Planner Arena: FILE for one density, FILE's stem + -density<D> for each of several")


def available_planners() -> list[str]:
    from workbench.core.planning.planners import planner_names

    return list(planner_names())


def reference_length_m(problem, config) -> float:
    """Length of the any-angle shortest path on the inflated grid (raw, not smoothed:
    a reference for length, not a trajectory the robot must follow)."""
    from workbench.core.geometry import path_length_m
    from workbench.core.planning.planners import get_planner

    ref = get_planner(REFERENCE_PLANNER)(problem, config, np.random.default_rng(0))
    return path_length_m(ref.path_xy) if ref.success else float("nan")


def plan_trial(spec: dict) -> list[dict]:
    """Run every planner of ``spec`` on one random map; one row per planner."""
    from workbench.config import config_from_dict
    from workbench.core.maps.fields import static_fields
    from workbench.core.maps.mapgen import random_density_map
    from workbench.core.planning.metrics import widest_clearance_m
    from workbench.core.planning.pipeline import solve
    from workbench.core.planning.planners.base import PlanProblem
    from workbench.core.planning.reachability import reachable

    config = config_from_dict(spec["config"])
    density, map_seed = spec["density"], spec["map_seed"]
    if "grid" in spec:
        grid = unpack_grid(spec["grid"])
    else:
        # The paper's map unless the spec names another size or resolution.
        grid = random_density_map(density / 100.0, seed=map_seed, size_m=tuple(spec.get("size_m", PAPER_SIZE_M)),
                                  resolution_m=spec.get("resolution_m", PAPER_RESOLUTION_M), start_xy=tuple(spec["start"]),
                                  goal_xy=tuple(spec["goal"]))
    t0 = time.perf_counter()
    fields = static_fields(grid, config)
    fields_time_s = time.perf_counter() - t0
    start, goal = tuple(spec["start"]), tuple(spec["goal"])
    solvable = bool(reachable(fields, start, goal))
    problem = PlanProblem(fields=fields, start_xy=start, goal_xy=goal)
    ref_length = reference_length_m(problem, config) if solvable else float("nan")
    widest = widest_clearance_m(fields, start, goal) if solvable else float("nan")
    rows = []
    for k, name in enumerate(spec["planners"]):
        rng = np.random.default_rng([spec["seed"], map_seed, k])
        result = solve(problem, name, config, rng)
        length = result.stats.get("path_length_m", float("nan")) if result.success else float("nan")
        rows.append(
            {
                "planner": name,
                "map": spec.get("map", ""),
                "density_pct": density,
                "map_seed": map_seed,
                "solvable": solvable,
                "success": bool(result.success),
                "fields_time_s": fields_time_s,
                "planning_time_s": result.planning_time_s,
                "planner_time_s": result.stats.get("planner_time_s", float("nan")),
                "path_length_m": length,
                "reference_length_m": ref_length,
                "length_ratio": length / ref_length if np.isfinite(ref_length) else float("nan"),
                "min_clearance_m": result.stats.get("min_clearance_m", float("nan")) if result.success else float("nan"),
                "widest_clearance_m": widest,
                "curvature_change_rate": result.stats.get("curvature_change_rate", float("nan")) if result.success else float("nan"),
                "smoothing": result.stats.get("smoothing", ""),
                "reroutes": result.stats.get("reroutes", 0),
                "reason": result.reason,
                **{f"stage_time_{stage}_s": t for stage, t in result.stats.get("stage_times_s", {}).items()},
            }
        )
    return rows


def pack_grid(grid) -> dict:
    """A map as a trial carries it: its bits, shape, resolution and origin (no shared file system)."""
    return {"bits": base64.b64encode(np.packbits(grid.occupied).tobytes()).decode("ascii"), "shape": list(grid.shape),
            "resolution_m": grid.resolution_m, "origin_xy": list(grid.origin_xy)}


def unpack_grid(packed: dict):
    from workbench.core.maps.grid import OccupancyGrid

    h, w = packed["shape"]
    bits = np.unpackbits(np.frombuffer(base64.b64decode(packed["bits"]), dtype=np.uint8), count=h * w)
    return OccupancyGrid(bits.reshape(h, w).astype(bool), packed["resolution_m"], tuple(packed["origin_xy"]))


def random_map_endpoints(size_m: tuple[float, float]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The paper's start and goal on its 60 x 60 m map; on another size, 2 m in from the
    same two corners (1 m on maps under 20 m)."""
    if tuple(size_m) == PAPER_SIZE_M:
        return PAPER_START_XY, PAPER_GOAL_XY
    inset = 2.0 if min(size_m) >= 20.0 else 1.0
    return (inset, inset), (size_m[0] - inset, size_m[1] - inset)


def map_file_specs(names: str, config, base: dict) -> list[dict]:
    """One trial per map file: the map packed into the spec, its start and goal."""
    from workbench.sim.scenario import load_scenario

    specs = []
    for k, name in enumerate(n.strip() for n in names.split(",") if n.strip()):
        if not Path(name).is_file():
            raise InputError(f"--maps: {name} is not a file")
        scenario = load_scenario(name, config=config)
        specs.append(dict(base, map=Path(name).name, grid=pack_grid(scenario.grid), map_seed=k,
                          density=round(100.0 * float(scenario.grid.occupied.mean()), 1),
                          start=tuple(scenario.start_xy), goal=tuple(scenario.goal_xy)))
    return specs


def failed_plan_rows(spec: dict, error: str) -> list[dict]:
    """The rows of a map whose trial raised: every planner failed, with the error as the reason."""
    nan = float("nan")
    return [{"planner": name, "map": spec.get("map", ""), "density_pct": spec["density"], "map_seed": spec["map_seed"],
             "solvable": False, "success": False, "planning_time_s": nan, "path_length_m": nan, "length_ratio": nan,
             "min_clearance_m": nan, "curvature_change_rate": nan, "reason": error} for name in spec["planners"]]


def summarize(rows: list[dict], planners: list[str], densities: list[float]) -> str:
    """Markdown: one table per density, one line per planner (the paper's 4.1 metrics)."""
    headers = ["planner", "success % (all)", "success % (solvable)", "median time s", "mean time s",
               "mean length m", "length / any-angle", "mean min clearance m", "min clearance / widest, mean",
               "mean curvature change rate"]
    out = []
    for d in densities:
        table = []
        for name in planners:
            mine = [r for r in rows if r["planner"] == name and r["density_pct"] == d]
            solvable = [r for r in mine if r["solvable"]]
            ok = [r for r in mine if r["success"]]
            table.append([
                name,
                percent(r["success"] for r in mine),
                percent(r["success"] for r in solvable),
                nanmedian(r["planning_time_s"] for r in mine),
                nanmean(r["planning_time_s"] for r in mine),
                nanmean(r["path_length_m"] for r in ok),
                nanmedian(r["length_ratio"] for r in ok),
                nanmean(r["min_clearance_m"] for r in ok),
                nanmean(r["min_clearance_m"] / r.get("widest_clearance_m", float("nan")) for r in ok),
                nanmean(r["curvature_change_rate"] for r in ok),
            ])
        n_maps = len({r["map_seed"] for r in rows if r["density_pct"] == d})
        n_solvable = len({r["map_seed"] for r in rows if r["density_pct"] == d and r["solvable"]})
        files = sorted({r.get("map", "") for r in rows if r["density_pct"] == d} - {""})
        title = f"{', '.join(files)} (density {d:g}%)" if files else f"density {d:g}% ({n_maps} maps, {n_solvable} solvable)"
        out.append(f"### {title}\n\n" + markdown_table(headers, table))
    out.append(ratio_table(rows, planners, densities))
    out.append(stage_table(rows, planners, densities))
    return "\n".join(out)


_STAGE_PREFIX, _STAGE_SUFFIX = "stage_time_", "_s"


def _successes(rows: list[dict], planner: str, density: float) -> list[dict]:
    return [r for r in rows if r["planner"] == planner and r["density_pct"] == density and r["success"]]


def stage_medians(rows: list[dict], planner: str, density: float) -> dict[str, float]:
    """Median seconds of each pipeline stage over ``planner``'s successful plans at
    ``density``, in the order the stages ran; a stage a plan did not need (a reroute)
    counts 0 for it."""
    ok = _successes(rows, planner, density)
    keys = dict.fromkeys(k for r in ok for k in r if k.startswith(_STAGE_PREFIX) and k.endswith(_STAGE_SUFFIX))
    return {k[len(_STAGE_PREFIX):-len(_STAGE_SUFFIX)]: nanmedian(r.get(k, 0.0) for r in ok) for k in keys}


def stage_table(rows: list[dict], planners: list[str], densities: list[float]) -> str:
    """Markdown: per density and planner, the median time of each stage (ms), so that a
    regression shows in the stage it is in. Medians of the stages do not add up to the
    median of the whole."""
    medians = {(d, name): stage_medians(rows, name, d) for d in densities for name in planners}
    stages = list(dict.fromkeys(stage for m in medians.values() for stage in m))
    if not stages:
        return ""
    headers = ["density %", "planner", "plans", *(f"{stage} ms" for stage in stages), "whole pipeline ms"]
    table = []
    for (d, name), m in medians.items():
        ok = _successes(rows, name, d)
        table.append([d, name, len(ok), *(1e3 * m[stage] if stage in m else "" for stage in stages),
                      1e3 * nanmedian(r["planning_time_s"] for r in ok)])
    return ("### Median time per stage, successful plans (ms)\n\n" + markdown_table(headers, table))


def plot_stages(path: Path, rows: list[dict], planners: list[str], densities: list[float]) -> None:
    """``stage_medians`` as one stacked bar per density and planner."""
    bars = {f"{d:g}%\n{name}": stage_medians(rows, name, d) for d in densities for name in planners}
    stacked_bar_plot(path, {label: {stage: 1e3 * t for stage, t in m.items()} for label, m in bars.items()},
                     "median time per stage (ms)", "Where the planning time goes (successful plans)")


def ratio_table(rows: list[dict], planners: list[str], densities: list[float]) -> str:
    """ipc against each other planner, on the maps both solved: time and length ratios.

    Two time ratios: both whole pipelines, and ipc's whole pipeline against the other's
    planner alone (for OMPL's planners, the time to their first solution, before the
    shared smoothing repairs their path), the comparison that asks most of ipc."""
    if "ipc" not in planners:
        return ""
    headers = ["density %", "vs", "maps both solved", "median time ratio (ipc / other)",
               "median time ratio (ipc whole / other's planner alone)", "median length ratio (ipc / other)"]
    table = []
    for d in densities:
        ipc = {r["map_seed"]: r for r in rows if r["planner"] == "ipc" and r["density_pct"] == d and r["success"]}
        for name in planners:
            if name == "ipc":
                continue
            other = {r["map_seed"]: r for r in rows if r["planner"] == name and r["density_pct"] == d and r["success"]}
            both = sorted(set(ipc) & set(other))
            table.append([
                d, name, len(both),
                nanmedian(ipc[s]["planning_time_s"] / other[s]["planning_time_s"] for s in both),
                nanmedian(ipc[s]["planning_time_s"] / other[s]["planner_time_s"] for s in both),
                nanmedian(ipc[s]["path_length_m"] / other[s]["path_length_m"] for s in both),
            ])
    return "### ipc against the others (same maps)\n\n" + markdown_table(headers, table)


def _map_size(text: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--map-size must be W,H in metres, got '{text}'") from None
    if not all(np.isfinite(v) and 2.0 <= v <= 500.0 for v in (w, h)):
        raise InputError(f"--map-size sides must be in 2..500 m, got '{text}'")
    return (w, h)


def main(args) -> int:
    config: Config = load_config(args.config)
    size_m = _map_size(args.map_size)
    if not (np.isfinite(args.resolution) and 0.01 <= args.resolution <= 1.0):
        raise InputError(f"--resolution must be in 0.01..1 m, got {args.resolution:g}")
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    known = available_planners()
    unknown = [p for p in planners if p not in known]
    if unknown:
        raise InputError(f"unknown planner(s) {', '.join(unknown)}; valid: {', '.join(known)}")
    if args.trials < 1:
        raise InputError("--trials must be at least 1")
    if any(p.startswith("ompl-") for p in planners):
        from workbench.core.planning.planners.ompl_peers import ompl_modules

        ompl_modules()  # before the sweep: every trial would fail on it
    from workbench.config import config_to_dict

    base = {"seed": args.seed, "planners": planners, "config": config_to_dict(config)}
    if args.maps:
        specs = map_file_specs(args.maps, config, base)
        densities = list(dict.fromkeys(s["density"] for s in specs))
    else:
        densities = parse_densities(args.densities)
        start, goal = random_map_endpoints(size_m)
        specs = [dict(base, density=d, map_seed=args.seed * 100_003 + int(round(d * 1000)) + t, size_m=size_m,
                      resolution_m=args.resolution, start=start, goal=goal)
                 for d in densities for t in range(args.trials)]
    if args.ompl_log:  # checked now: a bad path must not cost the sweep
        for path in log_paths(args.ompl_log, densities).values():
            check_writable(path, "OMPL log")
    started = datetime.now()
    out = Path(args.out)
    trials_csv = out / "planning_trials.csv"
    check_writable(trials_csv, "trials CSV")
    with backend_from_args(args) as backend:
        nested = run_trials(plan_trial, specs, backend=backend, desc="bench planning", failed_row=failed_plan_rows,
                            partial=partial_path(trials_csv), resume=args.resume)
    rows = [row for group in nested for row in group]
    write_csv(trials_csv, rows)
    partial_path(trials_csv).unlink()
    summary = summarize(rows, planners, densities)
    (out / "planning_summary.md").parent.mkdir(parents=True, exist_ok=True)
    from workbench.fileio import write_text_atomic

    write_text_atomic(out / "planning_summary.md", "# Planning benchmark (section 4.1)\n\n" + summary)
    series = {
        name: (densities, [percent(r["success"] for r in rows
                                   if r["planner"] == name and r["density_pct"] == d and r["solvable"]) for d in densities])
        for name in planners
    }
    line_plot(out / "planning_success.png", series, "obstacle density (%)", "success rate on solvable maps (%)",
              "Planning success against density (Fig. 5)")
    plot_stages(out / "planning_stages.png", rows, planners, densities)
    sys.stdout.write(summary)
    print(f"wrote {out}/planning_trials.csv, planning_summary.md, planning_success.png, planning_stages.png", file=sys.stderr)
    if args.ompl_log:
        maps = (f"the maps {args.maps}" if args.maps else
                f"{args.trials} random {size_m[0]:g} x {size_m[1]:g} m maps at {args.resolution:g} m per density, "
                f"start {specs[0]['start']}, goal {specs[0]['goal']}")
        setup = (f"workbench bench planning: {maps}, planners {', '.join(planners)}; every planner on the same maps.\n"
                 f"config:\n{to_toml(config)}")
        written = write_ompl_logs(args.ompl_log, rows, seed=args.seed, time_limit_s=config.global_planner.safety_time_limit_s,
                                  setup=setup, started=started)
        print(f"wrote OMPL log(s) {', '.join(map(str, written))}", file=sys.stderr)
    return 0
