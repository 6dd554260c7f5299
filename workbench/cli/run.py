"""`workbench run`: one closed-loop episode (planner + supervisor + controller) on a scenario.

    workbench run --scenario unknown-intrusion --method ipc --seed 3 --json
    workbench run --scenario random-nav --density 0.25 --seed 7 --record run.mcap
    workbench run --scenario my_scenarios/corridor.toml --method rrtstar-pid

Always ends: at the goal, at a collision, or at the scenario's time limit (then
``success`` is false and ``reason`` says why).
"""

from __future__ import annotations

from workbench.cli.common import add_config_arg, add_endpoint_args, add_seed_arg, print_json

PRINTED = ("success", "collided", "mean_tracking_error_m", "max_lateral_error_m", "recovery_time_s",
           "runtime_s", "min_clearance_m", "reason")


def register(sub, help_text: str) -> None:
    from workbench.core.navigation.registry import method_names
    from workbench.sim.scenario import scenario_names

    p = sub.add_parser("run", help=help_text)
    p.add_argument("--scenario", required=True, metavar="NAME|FILE",
                   help=f"{', '.join(scenario_names())}, or a scenario .toml")
    p.add_argument("--method", default="ipc", choices=method_names(), help="default: ipc")
    add_seed_arg(p)
    add_config_arg(p)
    add_endpoint_args(p)
    p.add_argument("--density", type=float, default=None, help="map density of generated maps (random-nav), e.g. 0.25")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--record", metavar="OUT.mcap", help="write the whole run to an MCAP file (Foxglove reads it)")
    p.set_defaults(func=main)


def main(args) -> int:
    from workbench.config import load_config
    from workbench.errors import InputError
    from workbench.sim.episode import Episode
    from workbench.sim.scenario import load_scenario

    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    cfg = load_config(args.config)
    scenario = load_scenario(args.scenario, density=args.density, seed=args.seed, config=cfg)
    scenario = scenario.with_endpoints(args.start, args.goal)
    episode = Episode(scenario, args.method, cfg, seed=args.seed, display=False)
    result = episode.run_to_end()
    if args.record:
        from workbench.sim.record import write_recording

        write_recording(args.record, result, scenario, cfg)
    out = result.summary()
    out["real_time_factor"] = out["runtime_s"] / out["wall_time_s"] if out["wall_time_s"] > 0 else None
    if args.json:
        print_json(out)
    else:
        for key in PRINTED + ("recoveries", "triggers", "replans", "wall_time_s", "real_time_factor"):
            value = out.get(key)
            if isinstance(value, float):
                value = f"{value:.4f}"
            print(f"{key:24s} {value}")
        print("events")
        for e in out["events"]:
            print(f"  {e['t_s']:8.3f} {e['kind']:13s} {e['text']}")
    return 0 if result.success else 1
