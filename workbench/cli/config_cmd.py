"""`workbench config defaults|check`."""

from __future__ import annotations

import sys

from workbench.config import Config, load_config, to_toml


def register(sub, help_text: str) -> None:
    p = sub.add_parser("config", help=help_text)
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    d = actions.add_parser("defaults", help="print the whole default config as TOML")
    d.set_defaults(func=lambda args: _print(Config()))
    c = actions.add_parser("check", help="validate a config file and print it with defaults filled in")
    c.add_argument("path")
    c.set_defaults(func=lambda args: _print(load_config(args.path)))


def _print(cfg: Config) -> int:
    sys.stdout.write(to_toml(cfg))
    return 0
