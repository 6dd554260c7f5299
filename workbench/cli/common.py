"""Argument helpers shared by the sub-commands."""

from __future__ import annotations

import json
import sys

import numpy as np


def add_config_arg(p) -> None:
    p.add_argument("--config", metavar="C.toml", help="config file (defaults for anything it leaves out)")


def add_seed_arg(p, default: int = 0) -> None:
    p.add_argument("--seed", type=int, default=default, help=f"random seed (default {default})")


def add_endpoint_args(p) -> None:
    """``--start X Y`` / ``--goal X Y``: override the scenario's or map's own start and goal."""
    p.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="start in world metres (default: the scenario's or map's)")
    p.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="goal in world metres (default: the scenario's or map's)")


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def print_json(obj) -> None:
    """Print one JSON object on stdout (NaN and inf become null)."""
    sys.stdout.write(json.dumps(_plain(obj)) + "\n")
