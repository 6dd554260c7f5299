"""`bench planning` rows as OMPL benchmark logs, the text ``ompl_benchmark_statistics.py``
turns into the SQLite database Planner Arena plots.

OMPL's parser reads exactly one experiment per file (it closes the file after the last
planner), so each density is its own experiment in its own file: ``FILE`` itself when the
sweep has one density, ``FILE``'s stem + ``-density<D>`` + its suffix for each of several::

    from workbench.bench.ompl_log import write_ompl_logs
    write_ompl_logs("out/planning.log", rows, seed=0, time_limit_s=2.0, setup="...")
    # -> [Path("out/planning-density15.log"), Path("out/planning-density25.log")]

    ompl_benchmark_statistics.py out/planning-density*.log -d planning.db

Every method is one planner named ``workbench_<method>``; every map is one run of it.
"""

from __future__ import annotations

import math
import numbers
import re
import socket
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path

import numpy as np

from workbench import __version__
from workbench.fileio import write_text_atomic

PLANNER_PREFIX = "workbench_"

# (name in the log, SQL type, row key). OMPL's own names where the meaning is the same
# ("time", "solved", "solution length", "solution clearance" = the smallest clearance along
# the path), so these runs share columns with OMPL-made logs loaded into the same database.
# The parser joins a name's words with "_" into a column name: no other punctuation.
RUN_PROPERTIES: tuple[tuple[str, str, str], ...] = (
    ("time", "REAL", "planning_time_s"),
    ("solved", "BOOLEAN", "success"),
    ("solution length", "REAL", "path_length_m"),
    ("solution clearance", "REAL", "min_clearance_m"),
    ("curvature change rate", "REAL", "curvature_change_rate"),
    ("length ratio to any angle", "REAL", "length_ratio"),
    ("reference length", "REAL", "reference_length_m"),
    ("map seed", "INTEGER", "map_seed"),
    ("solvable", "BOOLEAN", "solvable"),
)


def log_paths(path: str | Path, densities: Sequence[float]) -> dict[float, Path]:
    """The file each density's experiment goes to (see the module doc)."""
    path = Path(path)
    if len(densities) == 1:
        return {densities[0]: path}
    return {d: path.with_name(f"{path.stem}-density{d:g}{path.suffix}") for d in densities}


def write_ompl_logs(path: str | Path, rows: Sequence[dict], *, seed: int, time_limit_s: float, setup: str,
                    started: datetime | None = None) -> list[Path]:
    """One OMPL log per density of ``rows`` (each file written atomically); the paths written."""
    started = started or datetime.now()
    densities = list(dict.fromkeys(r["density_pct"] for r in rows))
    paths = log_paths(path, densities)
    for density, log_path in paths.items():
        mine = [r for r in rows if r["density_pct"] == density]
        write_text_atomic(log_path, ompl_log_text(mine, seed=seed, time_limit_s=time_limit_s, setup=setup, started=started))
    return list(paths.values())


def ompl_log_text(rows: Sequence[dict], *, seed: int, time_limit_s: float, setup: str, started: datetime) -> str:
    """The log of one experiment: ``rows`` all of one density, one row per (planner, map)."""
    density = rows[0]["density_pct"]
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    n_maps = len({r["map_seed"] for r in rows})
    lines = [
        # The parser keeps the first token as the library and the last as its version.
        f"workbench version {__version__}",
        # ... and only the last token of the experiment name and of the host name.
        f"Experiment workbench_planning_density_{density:g}%",
        "1 experiment properties",
        f"density_pct REAL = {density:g}",
        f"Running on {socket.gethostname()}",
        f"Starting at {started:%Y-%m-%d %H:%M:%S}",
        "<<<|", setup.rstrip("\n"), "|>>>",
        f"{seed} is the random seed",
        f"{time_limit_s:g} seconds per run",
        "0 MB per run",  # the planners have no memory limit
        f"{n_maps} runs per planner",  # every planner runs once on every map
        # OMPL's total is the experiment's wall time; here it is the planners' own time,
        # without map generation and the any-angle reference.
        f"{sum(_finite(r['planning_time_s']) for r in rows):.6g} seconds spent to collect the data",
        "0 enum types",
        f"{len(planners)} planners",
    ]
    for name in planners:
        lines += _planner_block(name, [r for r in rows if r["planner"] == name])
    return "\n".join(lines) + "\n"


def _planner_block(name: str, runs: Sequence[dict]) -> list[str]:
    stage_names = list(dict.fromkeys(k for r in runs for k in stage_times(r)))
    properties = [(label, sql_type) for label, sql_type, _ in RUN_PROPERTIES] + [(k, "REAL") for k in stage_names]
    lines = [PLANNER_PREFIX + name, "0 common properties", f"{len(properties)} properties for each run"]
    lines += [f"{label} {sql_type}" for label, sql_type in properties]
    lines.append(f"{len(runs)} runs")
    for r in runs:
        stages = stage_times(r)
        values = [r.get(key) for _, _, key in RUN_PROPERTIES] + [stages.get(k) for k in stage_names]
        # The parser splits on "; " and drops what follows the last one: every value ends with it.
        lines.append("".join(f"{_value(v)}; " for v in values))
    lines.append(".")  # no progress properties follow
    return lines


def stage_times(row: dict) -> dict[str, float]:
    """Per-stage planning times of a row, by log property name: every ``stage_time_*`` key
    and each entry of a ``stage_times_s`` dict (as ``stage_time_<stage>_s``)."""
    found = {k: v for k, v in row.items() if k.startswith("stage_time_")}
    found.update({f"stage_time_{stage}_s": v for stage, v in (row.get("stage_times_s") or {}).items()})
    # The names become SQL columns (ALTER TABLE runs ADD <name>): word characters only.
    return {re.sub(r"\W", "_", k): v for k, v in found.items()}


def _value(value) -> str:
    if value is None:
        return "nan"
    if isinstance(value, (bool, np.bool_)):  # numpy's bool is no subclass of bool
        return "1" if value else "0"
    if isinstance(value, numbers.Integral):  # numpy integers included
        return str(int(value))
    value = float(value)
    # The parser stores "nan" (and "inf", but not "-inf") as NULL: every non-finite is "nan".
    return repr(value) if math.isfinite(value) else "nan"


def _finite(value) -> float:
    return value if value is not None and math.isfinite(value) else 0.0
