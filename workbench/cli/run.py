"""`workbench run`: one closed-loop episode (planner + supervisor + controller) on a scenario.

    workbench run --scenario unknown-intrusion --method ipc --seed 3 --json
    workbench run --scenario random-nav --density 0.25 --seed 7 --record run.mcap
    workbench run --scenario my_scenarios/corridor.toml --method rrtstar-pid
    workbench run --scenario random-nav --method ipc,ipc-no-adapt,rrtstar-pid --seed 4 --json

Several comma-separated methods run side by side on the same scenario, map, movers and
seed, in lockstep (``workbench.sim.compare``); each prints exactly what its own run
prints (with ``--json`` a list of one object per method, in the order given).

Always ends: at the goal, at a collision, or at the scenario's time limit (at most
an hour of sim time; then ``success`` is false and ``reason`` says why). Exit code 0 when
the robot reached its goal, 1 when it did not (the output is printed either way), 2 on
bad input, found before the run starts (the ``--record`` path included).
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
    p.add_argument("--method", default="ipc", metavar="M[,M...]",
                   help=f"{', '.join(method_names())}, or several comma-separated (compared side by side); "
                        "default: ipc")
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
    from workbench.sim.compare import LockstepEpisodes, check_methods
    from workbench.sim.scenario import load_scenario

    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    methods = check_methods(args.method.split(","))
    records = _record_paths(args.record, methods)
    if records:
        from workbench.fileio import check_writable

        for path in records:
            check_writable(path, "recording")  # before the run, not after it
    cfg = load_config(args.config)
    scenario = load_scenario(args.scenario, density=args.density, seed=args.seed, config=cfg)
    scenario = scenario.with_endpoints(args.start, args.goal)
    results = LockstepEpisodes(scenario, methods, cfg, seed=args.seed, display=False).run_to_end()
    if records:
        from workbench.sim.record import write_recording

        for path, result in zip(records, results):
            write_recording(path, result, scenario, cfg)
    rows = []
    for result in results:
        out = result.summary()
        out["real_time_factor"] = out["runtime_s"] / out["wall_time_s"] if out["wall_time_s"] > 0 else None
        rows.append(out)
    if args.json:
        print_json(rows[0] if len(rows) == 1 else rows)
    else:
        for out in rows:
            if len(rows) > 1:
                print(f"== {out['method']}")
            _print_row(out)
    return 0 if all(r.success for r in results) else 1


def _record_paths(record: str | None, methods: tuple[str, ...]) -> list[str]:
    """Where each method's recording goes: OUT itself for one method, OUT's stem +
    ``-<method>`` for several (run.mcap -> run-ipc.mcap, run-rrtstar-pid.mcap)."""
    if not record:
        return []
    if len(methods) == 1:
        return [record]
    from pathlib import Path

    p = Path(record)
    return [str(p.with_name(f"{p.stem}-{m}{p.suffix}")) for m in methods]


def _print_row(out: dict) -> None:
    for key in PRINTED + ("recoveries", "triggers", "replans", "wall_time_s", "real_time_factor"):
        value = out.get(key)
        if isinstance(value, float):
            value = f"{value:.4f}"
        print(f"{key:24s} {value}")
    print("events")
    for e in out["events"]:
        print(f"  {e['t_s']:8.3f} {e['kind']:13s} {e['text']}")
