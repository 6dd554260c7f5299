"""Snapshot of what the CLI prints for a fixed set of runs, to prove a refactor changes nothing.

    python scripts/behaviour_snapshot.py capture scripts/snapshots/before.json
    python scripts/behaviour_snapshot.py compare scripts/snapshots/before.json

``capture`` runs ``workbench run`` for every method on the three halls and random-nav at
25 % (seeds 0-2), ``workbench plan`` for every planner of the project on the shipped maps
and ``workbench track`` for every controller on the four built-in references, each as
its own process of the checkout the script lies in with the default config (counts bound
every plan's work, so no answer depends on the machine's load), and stores their JSON.
``compare`` runs the same again and lists every field that differs. Wall-clock figures (``wall_time_s``, ``planning_time_s``, the
seconds inside event texts) are left out: they differ between any two runs.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

METHODS = ("ipc", "rrtstar-pid", "hybrid-astar-mpc", "dwa-fixed", "ipc-no-adapt", "ipc-no-risk")
HALLS = ("known-static", "unknown-intrusion", "dynamic-crossing")
PLANNERS = ("ipc", "rrtstar", "hybrid-astar", "dwa", "astar", "theta-star")
MAPS = {"warehouse": ((4.0, 14.5), (30.0, 9.1)), "office": ((2.5, 4.5), (16.75, 15.0)),
        "random-15": ((2, 2), (55, 54)), "random-25": ((2, 2), (55, 54)), "random-35": ((2, 2), (55, 54))}
CONTROLLERS = ("adaptive", "fixed", "pid", "mpc")
REFERENCES = ("straight", "curve", "s-curve", "jump")
WALL_CLOCK_KEYS = {"wall_time_s", "planning_time_s", "planner_time_s", "first_solution_s", "first_solution_time_s",
                   "real_time_factor", "stage_times_s"}
ROOT = Path(__file__).resolve().parents[1]
_SECONDS = re.compile(r"\d+(\.\d+)? s\)")


def cases() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for method in METHODS:
        for seed in range(3):
            for hall in HALLS:
                out[f"run {hall} {method} {seed}"] = ["run", "--scenario", hall, "--method", method, "--seed", str(seed)]
            out[f"run random-nav-25 {method} {seed}"] = ["run", "--scenario", "random-nav", "--density", "0.25",
                                                         "--method", method, "--seed", str(seed)]
    for planner in PLANNERS:
        for name, (start, goal) in MAPS.items():
            out[f"plan {name} {planner}"] = ["plan", "--map", f"maps/{name}.yaml", "--planner", planner,
                                             "--start", *map(str, start), "--goal", *map(str, goal)]
    for controller in CONTROLLERS:
        for ref in REFERENCES:
            out[f"track {ref} {controller}"] = ["track", "--reference", ref, "--controller", controller]
    return out


def normalized(obj):
    if isinstance(obj, dict):
        return {k: normalized(v) for k, v in obj.items() if k not in WALL_CLOCK_KEYS}
    if isinstance(obj, list):
        return [normalized(v) for v in obj]
    if isinstance(obj, str):
        return _SECONDS.sub("# s)", obj)
    return obj


def run_case(args: list[str]) -> dict:
    proc = subprocess.run([sys.executable, "-m", "workbench", *args, "--json"], capture_output=True, text=True, cwd=ROOT)
    if proc.returncode not in (0, 1):
        return {"exit_code": proc.returncode, "stderr": proc.stderr.strip().splitlines()[-1:]}
    return {"exit_code": proc.returncode, "json": normalized(json.loads(proc.stdout))}


def run_all(selected: dict[str, list[str]]) -> dict[str, dict]:
    with ThreadPoolExecutor(2) as pool:
        return dict(zip(selected, pool.map(run_case, selected.values())))


def diff(a, b, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += diff(a.get(k, "<missing>"), b.get(k, "<missing>"), f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {str(a)[:120]} != {str(b)[:120]}"]


def main(argv: list[str]) -> int:
    mode, path = argv[0], Path(argv[1])
    pattern = re.compile(argv[2]) if len(argv) > 2 else None
    selected = {k: v for k, v in cases().items() if pattern is None or pattern.search(k)}
    results = run_all(selected)
    if mode == "capture":
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
        print(f"{len(results)} cases written to {path}")
        return 0
    before = json.loads(path.read_text())
    bad = 0
    for key, now in results.items():
        d = diff(before.get(key), now)
        if d:
            bad += 1
            print(f"DIFFERS {key}:\n  " + "\n  ".join(d[:8]))
    print(f"{len(results) - bad} of {len(results)} cases identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
