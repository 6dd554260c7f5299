"""The `workbench` command: argument parsing only; the work happens in the layers below.

Each sub-command lives in its own module here with a ``register(subparsers)`` function
that adds its parser and sets ``func`` to a handler taking the parsed arguments and
returning an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from workbench.errors import WorkbenchError

# Sub-command modules, in the order `workbench --help` lists them.
COMMAND_MODULES = ["serve", "plan", "track", "tune", "run", "bench", "maps", "config_cmd"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Integrated path planning and adaptive trajectory tracking (IPC-APTC) workbench.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"workbench.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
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
