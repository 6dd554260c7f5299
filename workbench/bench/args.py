"""Argument parsing shared by the experiments and ``tune``."""

from __future__ import annotations

import argparse

from workbench.errors import InputError


def parse_densities(text: str) -> list[float]:
    """``"15,25"`` -> [15.0, 25.0]: obstacle densities in percent, each in (0, 60]."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--densities must be comma-separated percentages, got '{text}'") from None
    if not values or any(not (0 < v <= 60) for v in values):
        raise InputError(f"--densities must be percentages in (0, 60], got '{text}'")
    return values


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    """Where the work runs: ``--workers N`` local processes or ``--scheduler ADDRESS|local:N`` (one of them;
    neither runs in this process). ``workbench.bench.executors.backend_from_args`` turns them into a backend."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=1, help="parallel worker processes on this machine (default 1)")
    group.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster: tcp://HOST:8786, or local:N "
                       "for a cluster of N single-threaded worker processes started for this run")


def add_resume_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--resume", action="store_true", help="skip the trials already in the output's .partial.csv "
                   "(left by an interrupted run of the same sweep)")


def add_sweep_arguments(p: argparse.ArgumentParser, out_default: str) -> None:
    """The options every random-map sweep takes: densities, trials, seed, workers/scheduler, resume, out, config."""
    p.add_argument("--densities", default="15,20,25,30,35", help="obstacle densities in percent (default 15,20,25,30,35)")
    p.add_argument("--trials", type=int, default=30, help="maps per density (default 30)")
    p.add_argument("--seed", type=int, default=0, help="base seed of maps and runs (default 0)")
    add_backend_arguments(p)
    add_resume_argument(p)
    p.add_argument("--out", default=out_default, help=f"output directory (default {out_default})")
    p.add_argument("--config", help="config file")
