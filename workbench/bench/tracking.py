"""`workbench bench tracking`: the three field scenarios of section 4.2 (Table 6, Fig. 6) and the ablations.

Every method runs ``--runs`` seeds of each scenario (same seeds for every method: same
disturbance draws). Outputs in ``--out``: ``tracking_trials.csv`` (every run),
``tracking_table6.md`` (Table 6: success, mean tracking error, max lateral error,
recovery time, runtime per scenario and method, plus the ablation table and the
dynamic-crossing ratios) and ``tracking_error_dynamic_crossing.png`` (Fig. 6: the mean
tracking error over time of each method in dynamic-crossing)::

    workbench bench tracking --runs 5 --methods ipc,rrtstar-pid --workers 2

Errors and recovery times are averaged over all runs (a failed run counts up to its
end), runtime over the successful runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from workbench.bench.args import add_backend_arguments, add_resume_argument
from workbench.bench.executors import backend_from_args
from workbench.bench.report import markdown_table, nanmean, percent, save_figure, write_csv
from workbench.bench.runner import partial_path, run_trials
from workbench.core.navigation.registry import METHODS, ablations_of
from workbench.errors import InputError

SCENARIOS = ("known-static", "unknown-intrusion", "dynamic-crossing")
DEFAULT_METHODS = ",".join(METHODS)
SERIES_DT_S = 0.1  # time step of the Fig. 6 error curves


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=20, help="runs (seeds) per scenario and method (default 20)")
    p.add_argument("--methods", default=DEFAULT_METHODS, help=f"comma-separated (default {DEFAULT_METHODS})")
    p.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated scenario names or files")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    add_backend_arguments(p)
    add_resume_argument(p)
    p.add_argument("--out", default="out/bench-tracking", help="output directory")
    p.add_argument("--config", help="config file")


def tracking_trial(spec: dict) -> dict:
    """One method on one scenario and seed: a result row plus its error series (picklable)."""
    from workbench.config import parse_toml
    from workbench.sim.episode import Episode
    from workbench.sim.scenario import load_scenario

    cfg = parse_toml(spec["config_toml"])
    row = {"scenario": spec["scenario"], "method": spec["method"], "seed": spec["seed"]}
    try:
        sc = load_scenario(spec["scenario"], seed=spec["seed"])
        result = Episode(sc, spec["method"], cfg, seed=spec["seed"], display=False).run_to_end()
    except Exception as exc:  # noqa: BLE001
        row.update(success=False, collided=False, reason=f"{type(exc).__name__}: {exc}")
        return row
    s = result.summary()
    s.pop("events")
    row.update({k: v for k, v in s.items() if k not in ("scenario", "method", "seed")})
    t, e = result.log["t"], result.log["error_m"]
    grid = np.arange(0.0, float(t[-1]) + 1e-9, SERIES_DT_S) if len(t) else np.zeros(0)
    row["_series"] = (grid.tolist(), np.interp(grid, t, np.nan_to_num(e, nan=0.0)).tolist() if len(t) else [])
    return row


def failed_tracking_row(spec: dict, error: str) -> dict:
    """The row of a run that raised (or lost its worker for good)."""
    return {"scenario": spec["scenario"], "method": spec["method"], "seed": spec["seed"], "success": False,
            "collided": False, "reason": error}


def _stats(rows: list[dict]) -> list:
    ok = [r for r in rows if r.get("success")]
    return [len(rows), percent(r.get("success") for r in rows), nanmean(r.get("mean_tracking_error_m") for r in rows),
            nanmean(r.get("max_lateral_error_m") for r in rows), nanmean(r.get("recovery_time_s") for r in rows),
            nanmean(r.get("runtime_s") for r in ok), sum(bool(r.get("collided")) for r in rows)]


HEADERS = ["scenario", "method", "runs", "success %", "mean tracking err m", "max lateral err m",
           "recovery s", "runtime s", "collisions"]


def summarize(rows: list[dict], scenarios: list[str], methods: list[str]) -> str:
    main = [m for m in methods if METHODS[m].ablation_of is None] or methods
    table = [[sc, m, *_stats([r for r in rows if r["scenario"] == sc and r["method"] == m])]
             for sc in scenarios for m in main]
    text = "## Table 6: methods in the three scenarios\n\n" + markdown_table(HEADERS, table)
    abl = [m for m in methods if m == "ipc" or m in ablations_of("ipc")]
    if len(abl) > 1:
        atable = [[sc, m, *_stats([r for r in rows if r["scenario"] == sc and r["method"] == m])]
                  for sc in scenarios for m in abl]
        text += "\n## Ablations: online gain adjustment off, risk term off\n\n" + markdown_table(HEADERS, atable)
    dyn = "dynamic-crossing"
    if dyn in scenarios and "ipc" in methods:
        ipc = _stats([r for r in rows if r["scenario"] == dyn and r["method"] == "ipc"])
        lines = ["\n## dynamic-crossing: ipc against the others (same runs)\n"]
        for m in methods:
            if m == "ipc":
                continue
            other = _stats([r for r in rows if r["scenario"] == dyn and r["method"] == m])
            ratio = ipc[2] / other[2] if other[2] and np.isfinite(other[2]) else float("nan")
            lines.append(f"- mean tracking error ipc / {m} = {ratio:.3f}; recovery time ipc {ipc[4]:.2f} s vs "
                         f"{other[4]:.2f} s; success ipc {ipc[1]:.1f} % vs {other[1]:.1f} %")
        text += "\n".join(lines) + "\n"
    return text


def error_plot(path, rows: list[dict], methods: list[str], scenario: str = "dynamic-crossing") -> None:
    """Fig. 6: mean tracking error over time of each method (runs averaged where they last)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    for m in methods:
        series = [r["_series"] for r in rows if r["scenario"] == scenario and r["method"] == m and r.get("_series")]
        if not series:
            continue
        n = max(len(s[0]) for s in series)
        acc = np.full((len(series), n), np.nan)
        for i, (_, e) in enumerate(series):
            acc[i, : len(e)] = e
        t = np.arange(n) * SERIES_DT_S
        with np.errstate(all="ignore"):
            ax.plot(t, np.nanmean(acc, axis=0), label=m)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tracking error (m)")
    ax.set_title(f"Tracking error over time in {scenario} (mean over runs)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    save_figure(fig, path)
    plt.close(fig)


def main(args) -> int:
    from workbench.bench.navigation import parse_methods
    from workbench.config import load_config, to_toml
    from workbench.fileio import check_writable, write_text_atomic

    methods = parse_methods(args.methods)
    scenarios = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    if not scenarios:
        raise InputError("--scenarios needs at least one scenario")
    from workbench.sim.scenario import load_scenario

    for s in scenarios:
        load_scenario(s)  # fail fast on a bad name, before any run
    if args.runs < 1:
        raise InputError(f"--runs must be >= 1, got {args.runs}")
    text = to_toml(load_config(args.config))
    specs = [{"scenario": sc, "method": m, "seed": args.seed + i, "config_toml": text}
             for sc in scenarios for i in range(args.runs) for m in methods]
    out = Path(args.out)
    trials_csv = out / "tracking_trials.csv"
    check_writable(trials_csv, "trials CSV")
    with backend_from_args(args) as backend:
        rows = run_trials(tracking_trial, specs, backend=backend, desc="tracking", failed_row=failed_tracking_row,
                          partial=partial_path(trials_csv), resume=args.resume)
    write_csv(trials_csv, [{k: v for k, v in r.items() if k != "_series"} for r in rows])
    partial_path(trials_csv).unlink()
    md = (f"# Closed-loop tracking in the field scenarios (section 4.2)\n\n{args.runs} runs per scenario and method, "
          f"seeds {args.seed}..{args.seed + args.runs - 1}.\n\n" + summarize(rows, scenarios, methods))
    write_text_atomic(out / "tracking_table6.md", md)
    if "dynamic-crossing" in scenarios:
        error_plot(out / "tracking_error_dynamic_crossing.png", rows, methods)
    print(md)
    print(f"wrote {out}/tracking_trials.csv, tracking_table6.md, tracking_error_dynamic_crossing.png", file=sys.stderr)
    return 0
