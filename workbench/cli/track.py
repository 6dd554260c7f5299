"""`workbench track`: run the simulated robot along a reference with one controller.

    workbench track --reference jump --controller adaptive --seed 3 --json
    workbench track --reference my_ref.csv --controller mpc --config tuned.toml
"""

from __future__ import annotations

import sys

from workbench.cli.common import add_config_arg, add_seed_arg, print_json
from workbench.core.control.registry import controller_names

PRINTED_METRICS = (
    "mean_tracking_error_m",
    "max_lateral_error_m",
    "rms_heading_error_rad",
    "control_smoothness",
    "settle_time_s",
    "collided",
)


def register(sub, help_text: str) -> None:
    p = sub.add_parser("track", help=help_text)
    p.add_argument("--reference", required=True, metavar="straight|curve|s-curve|jump|FILE.csv",
                   help="a built-in reference or a CSV with columns t,x,y,psi,v,kappa")
    p.add_argument("--controller", default="adaptive", choices=controller_names(), help="default: adaptive")
    add_config_arg(p)
    add_seed_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=main)


def main(args) -> int:
    from workbench.config import load_config
    from workbench.core.control.reference_names import reference_by_name
    from workbench.core.control.registry import make_controller
    from workbench.errors import InputError
    from workbench.sim.metrics import tracking_metrics
    from workbench.sim.tracking import run_tracking

    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    cfg = load_config(args.config)
    reference = reference_by_name(args.reference, cfg)
    controller = make_controller(args.controller, cfg)
    run = run_tracking(reference, controller, cfg, seed=args.seed)
    metrics = tracking_metrics(run, reference)
    out = {"reference": args.reference, "controller": args.controller, "seed": args.seed, **metrics}
    if args.json:
        print_json(out)
    else:
        for key, value in out.items():
            if isinstance(value, float):
                value = f"{value:.4f}"
            print(f"{key:24s} {value}", file=sys.stdout)
    return 0
