"""The `workbench` command: argument parsing only; the work happens in the layers below.

Each sub-command lives in its own module here with a ``register(subparsers, help_text)``
function that adds its parser and sets ``func`` to a handler taking the parsed arguments
and returning an exit code. Only the chosen command's module is imported (the others
get a bare parser for the listing), so a command does not pay for the imports of all
the others: ``workbench plan`` never loads viser.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from workbench.errors import WorkbenchError

# command -> (module under workbench.cli, one-line help), in the order --help lists them.
COMMANDS: dict[str, tuple[str, str]] = {
    "serve": ("serve", "open the browser workbench (viser) on a scenario or map"),
    "plan": ("plan", "plan a path on a map and print its metrics"),
    "track": ("track", "track a reference trajectory in simulation and print the metrics"),
    "tune": ("tune", "tune controller gains by PSO (eq. 4-5) and write them as a config TOML"),
    "run": ("run", "run one closed-loop episode on a scenario and print its metrics"),
    "bench": ("bench", "run a benchmark experiment"),
    "maps": ("maps", "make random maps, inspect and convert map files"),
    "config": ("config_cmd", "print the default config or check a config file"),
}


def _chosen_command(argv: list[str]) -> str | None:
    """The first argument that names a command (global options come before it)."""
    return next((a for a in argv if a in COMMANDS), None)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser, with the full sub-parser of the command in ``argv`` (all if None)."""
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Integrated path planning and adaptive trajectory tracking (IPC-APTC) workbench.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    chosen = _chosen_command(argv) if argv is not None else None
    for name, (module_name, help_text) in COMMANDS.items():
        if argv is None or name == chosen:
            importlib.import_module(f"workbench.cli.{module_name}").register(sub, help_text)
        else:
            sub.add_parser(name, help=help_text)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(argv).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except WorkbenchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
