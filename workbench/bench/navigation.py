"""`workbench bench navigation`: closed-loop success against obstacle density with movers (Fig. 5).

Each trial is one random-nav scenario (60 m x 60 m, density d, 3 movers at 0.2-0.8 m/s,
start (2, 2), goal (55, 54)) drawn from its seed; every method runs the same episode
(same map, movers, disturbances and seed). A map is *solvable* when start and goal
are connected in the inflated grid. Outputs in ``--out``: ``navigation_trials.csv``
(every run), ``navigation_summary.md`` (success over all and over solvable maps,
collisions, runtime, tracking error per method and density) and
``navigation_success.png`` (success on solvable maps against density)::

    workbench bench navigation --densities 25,35 --trials 10 --methods ipc,rrtstar-pid --workers 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from workbench.bench.args import add_sweep_arguments, parse_densities
from workbench.bench.executors import backend_from_args
from workbench.bench.report import line_plot, markdown_table, nanmean, percent, write_csv
from workbench.bench.runner import partial_path, run_trials
from workbench.errors import InputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    from workbench.core.navigation.registry import compared_method_names

    default = ",".join(compared_method_names())
    add_sweep_arguments(p, "out/bench-navigation")
    p.add_argument("--methods", default=default, help=f"comma-separated (default {default})")


def parse_methods(text: str) -> list[str]:
    from workbench.core.navigation.registry import method_spec

    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise InputError("--methods needs at least one method")
    for n in names:
        method_spec(n)
    return names


def navigation_trial(spec: dict) -> dict:
    """One method on one random-nav map: a result row (module level: picklable for the pool)."""
    from workbench.config import parse_toml
    from workbench.core.maps.fields import static_fields
    from workbench.core.planning.reachability import reachable
    from workbench.sim.episode import Episode
    from workbench.sim.scenario import load_scenario

    cfg = parse_toml(spec["config_toml"])
    row = {"method": spec["method"], "density_pct": spec["density_pct"], "seed": spec["seed"]}
    try:
        sc = load_scenario("random-nav", density=spec["density_pct"] / 100.0, seed=spec["seed"])
        row["solvable"] = bool(reachable(static_fields(sc.grid, cfg), sc.start_xy, sc.goal_xy))
        result = Episode(sc, spec["method"], cfg, seed=spec["seed"], display=False).run_to_end()
    except Exception as exc:  # noqa: BLE001  # a trial that cannot even start is a failure with a reason, not a crash
        row.update(success=False, collided=False, reason=f"{type(exc).__name__}: {exc}")
        return row
    s = result.summary()
    s.pop("events")
    row.update({k: v for k, v in s.items() if k not in ("scenario", "method", "seed")})
    return row


def failed_navigation_row(spec: dict, error: str) -> dict:
    """The row of a trial that raised (or lost its worker for good)."""
    return {"method": spec["method"], "density_pct": spec["density_pct"], "seed": spec["seed"], "success": False,
            "collided": False, "reason": error}


def summarize(rows: list[dict], methods: list[str], densities: list[float]) -> tuple[str, dict]:
    headers = ["method", "density %", "trials", "solvable", "success % (all)", "success % (solvable)",
               "collisions", "runtime s", "mean track err m", "min clearance m"]
    table, curves = [], {}
    for m in methods:
        xs, ys = [], []
        for d in densities:
            sel = [r for r in rows if r["method"] == m and r["density_pct"] == d]
            solv = [r for r in sel if r.get("solvable")]
            ok = [r for r in sel if r.get("success")]
            table.append([m, d, len(sel), len(solv), percent(r.get("success") for r in sel),
                          percent(r.get("success") for r in solv), sum(bool(r.get("collided")) for r in sel),
                          nanmean(r.get("runtime_s") for r in ok), nanmean(r.get("mean_tracking_error_m") for r in ok),
                          nanmean(r.get("min_clearance_m") for r in ok)])
            xs.append(d)
            ys.append(percent(r.get("success") for r in solv))
        curves[m] = (xs, ys)
    return markdown_table(headers, table), curves


def main(args) -> int:
    from workbench.config import load_config, to_toml
    from workbench.fileio import check_writable, write_text_atomic

    densities = parse_densities(args.densities)
    methods = parse_methods(args.methods)
    if args.trials < 1:
        raise InputError(f"--trials must be >= 1, got {args.trials}")
    cfg = load_config(args.config)
    text = to_toml(cfg)
    specs = [{"method": m, "density_pct": d, "seed": args.seed + i, "config_toml": text}
             for d in densities for i in range(args.trials) for m in methods]
    out = Path(args.out)
    trials_csv = out / "navigation_trials.csv"
    check_writable(trials_csv, "trials CSV")
    with backend_from_args(args) as backend:
        rows = run_trials(navigation_trial, specs, backend=backend, desc="navigation", failed_row=failed_navigation_row,
                          partial=partial_path(trials_csv), resume=args.resume)
    write_csv(trials_csv, rows)
    partial_path(trials_csv).unlink()
    table, curves = summarize(rows, methods, densities)
    md = ("# Closed-loop navigation on random maps with 3 movers (section 4.1, Fig. 5)\n\n"
          f"{args.trials} maps per density, seeds {args.seed}..{args.seed + args.trials - 1}.\n\n" + table)
    write_text_atomic(out / "navigation_summary.md", md)
    line_plot(out / "navigation_success.png", curves, "obstacle density (%)", "success on solvable maps (%)",
              "Closed-loop success against density (3 movers)")
    print(md)
    print(f"wrote {out}/navigation_trials.csv, navigation_summary.md, navigation_success.png", file=sys.stderr)
    return 0
