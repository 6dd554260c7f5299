"""Controllers on the built-in references over seeds, each with its PSO-tuned and its default parameters.

    python -m workbench.bench.controller_compare [--references jump] [--seeds 10]
    python -m workbench.bench.controller_compare --family-seeds 0-19 --seeds 3 [--workers 2] [--tuned DIR]

With ``--family-seeds A-B`` it runs the held-out comparison of ``bench.family_compare``
instead (members A..B of the reference family, sim seeds 0..N-1, tuned parameters only).

Default disturbances, the simulated robot, ``tuned/<controller>.toml``; prints the mean
over seeds of the tracking metrics and the adaptive law's error ratios against the
others. A command, not a test: no thresholds here.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from workbench.bench.args import add_backend_arguments
from workbench.config import Config
from workbench.core.control.references import builtin_reference
from workbench.core.control.registry import controller_entry, controller_names, make_controller
from workbench.core.control.tuned_configs import with_tuned
from workbench.errors import WorkbenchError
from workbench.sim.metrics import tracking_metrics
from workbench.sim.tracking import run_tracking

COLUMNS = ("mean_tracking_error_m", "max_lateral_error_m", "rms_heading_error_rad", "control_smoothness")


def mean_metrics(controller: str, tuned_dir: Path | None, reference: str, seeds: int) -> dict[str, float]:
    """Mean metrics over sim seeds, with the controller's file from ``tuned_dir`` (None: the defaults)."""
    cfg = with_tuned(Config(), controller, path=tuned_dir / controller_entry(controller).tuned_file) if tuned_dir else Config()
    ref = builtin_reference(reference, cfg)
    runs = [tracking_metrics(run_tracking(ref, make_controller(controller, cfg), cfg, seed=s), ref) for s in range(seeds)]
    out = {k: float(np.mean([m[k] for m in runs])) for k in COLUMNS}
    out["collisions"] = sum(bool(m["collided"]) for m in runs)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--references", default="jump", help="comma-separated built-in references (default jump)")
    p.add_argument("--seeds", type=int, default=10, help="sim seeds 0..N-1 (default 10)")
    p.add_argument("--family-seeds", metavar="A-B", help="held-out members of the reference family instead of --references")
    p.add_argument("--tuned", metavar="DIR", help="directory of the tuned files (default: the repository's tuned/)")
    p.add_argument("--no-bound", action="store_true", help="with --family-seeds: skip the optimum per reference")
    add_backend_arguments(p)
    args = p.parse_args()
    try:
        tuned_dir = _tuned_dir(args)
        if args.family_seeds:
            return _family(args, tuned_dir)
    except WorkbenchError as exc:  # bad input: one line and exit code 2, as the CLI does
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    for reference in args.references.split(","):
        print(f"| {reference} | params | " + " | ".join(COLUMNS) + " | collisions |")
        print("|---|---|" + "---|" * (len(COLUMNS) + 1))
        tuned_error = {}
        for controller in controller_names():
            for tuned in (True, False):
                m = mean_metrics(controller, tuned_dir if tuned else None, reference, args.seeds)
                if tuned:
                    tuned_error[controller] = m["mean_tracking_error_m"]
                values = " | ".join(f"{m[k]:.4f}" for k in COLUMNS)
                print(f"| {controller} | {'tuned' if tuned else 'default'} | {values} | {m['collisions']} |", flush=True)
        ratios = ", ".join(f"adaptive/{c} = {tuned_error['adaptive'] / tuned_error[c]:.3f}" for c in controller_names() if c != "adaptive")
        print(f"\n{reference}, tuned parameters, seeds 0..{args.seeds - 1}: {ratios}\n")
    return 0


def _tuned_dir(args) -> Path:
    from workbench.core.control.tuned_configs import TUNED_DIR
    from workbench.errors import InputError

    tuned = Path(args.tuned) if args.tuned else TUNED_DIR
    if not tuned.is_dir():
        raise InputError(f"--tuned {tuned}: not a directory")
    return tuned


def _family(args, tuned: Path) -> int:
    from workbench.bench.executors import backend_from_args
    from workbench.bench.family_compare import compare_on_family, report
    from workbench.core.control.reference_family import parse_seed_range
    from workbench.errors import InputError

    seeds = parse_seed_range(args.family_seeds, "--family-seeds")
    if args.seeds < 1:
        raise InputError("--seeds must be at least 1")
    with backend_from_args(args) as backend:
        rows, bounds = compare_on_family(backend, list(seeds), args.seeds, tuned, with_bound=not args.no_bound)
    print(f"tuned files: {tuned}")
    print(report(rows, bounds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
