"""`workbench serve`: the browser workbench on a local viser server.

    workbench serve                                  # built-in scenario, http://127.0.0.1:8080
    workbench serve --scenario random-nav --method ipc --port 0
    workbench serve --map maps/warehouse.yaml --config tuned/adaptive.toml --host 0.0.0.0
    workbench serve --scheduler tcp://10.0.0.5:8786      # "Run PSO" evaluates on that Dask cluster
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from workbench.cli.common import add_config_arg, add_endpoint_args, add_seed_arg
from workbench.config import load_config
from workbench.errors import InputError


def register(sub, help_text: str) -> None:
    from workbench.core.navigation.registry import method_names

    p = sub.add_parser("serve", help=help_text)
    src = p.add_mutually_exclusive_group()
    src.add_argument("--map", metavar="M.yaml", help="a ROS map (YAML + PGM/PNG) or MovingAI .map file")
    src.add_argument("--scenario", metavar="NAME|FILE", help="a built-in scenario name or a scenario file")
    add_config_arg(p)
    add_seed_arg(p)
    add_endpoint_args(p)
    p.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1; 0.0.0.0 for all)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; taken -> the next free one; 0 = any)")
    p.add_argument("--method", default="ipc", choices=method_names(), help="navigation method (default ipc)")
    p.add_argument("--speed", type=float, default=1.0, help="sim speed x0.25..x10 (default 1)")
    p.add_argument("--paused", action="store_true", help="stay paused (default: play once the first tab connects)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="\"Run PSO\" evaluates on this Dask cluster "
                   "(tcp://HOST:8786, or local:N worker processes started per run)")
    p.set_defaults(func=main)


def main(args) -> int:
    from workbench.bench.executors import check_scheduler
    from workbench.sim.commands import SetGoal, SetStart
    from workbench.ui.app import WorkbenchApp
    from workbench.ui.panels import PsoTuner
    from workbench.ui.session import DEFAULT_SCENARIO, SPEED_MAX, SPEED_MIN, Session, default_episode_factory

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port must be in 0..65535, got {args.port}")
    if not SPEED_MIN <= args.speed <= SPEED_MAX:  # NaN fails too
        raise InputError(f"--speed must be in {SPEED_MIN:g}..{SPEED_MAX:g}, got {args.speed:g}")
    if args.map is not None and not Path(args.map).is_file():
        raise InputError(f"map file not found: {args.map}")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    t0 = time.monotonic()
    config = load_config(args.config)
    source = args.map or args.scenario or DEFAULT_SCENARIO
    _check_source(source, config, args)
    session = Session(default_episode_factory, source=source, method=args.method, config=config, seed=args.seed,
                      speed=args.speed)
    for xy, command in ((args.start, SetStart), (args.goal, SetGoal)):
        if xy is not None:  # checked above; applied as the episode is built
            session.submit(command(tuple(xy), origin="command line"))
    # The server and the page come up first; the episode builds meanwhile in the sim thread.
    app = WorkbenchApp(session, host=args.host, port=args.port, tuner=PsoTuner(scheduler=args.scheduler),
                       play_on_connect=not args.paused).start()
    moved = args.port not in (0, app.port)
    note = f" (port {args.port} was busy)" if moved else ""
    print(f"workbench: {source} with {args.method} at {app.url}{note}", flush=True)
    if not session.wait_ready():
        app.stop()
        raise InputError(session.build_error or f"cannot load {source}")
    print(f"workbench: ready in {time.monotonic() - t0:.1f} s; Ctrl-C stops", file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    return 0


def _check_source(source: str, config, args) -> None:
    """Refuse an unknown scenario name, a broken file or a bad --start/--goal before any
    server starts."""
    from workbench.sim.scenario import load_scenario, scenario_names

    path = Path(source)
    if path.suffix.lower() in (".toml", ".yaml", ".yml", ".map"):
        if not path.is_file():
            raise InputError(f"scenario or map file not found: {source}")
    elif source not in scenario_names():
        raise InputError(f"unknown scenario '{source}' (valid: {', '.join(scenario_names())}, or a file)")
    scenario = load_scenario(source, seed=args.seed, config=config)  # parse errors name the file and field
    scenario.with_endpoints(args.start, args.goal)
