"""Fuzz the CLI end to end: N broken inputs, each `python -m workbench ...` in its own
process under a memory cap (`prlimit --as`) and a timeout, and a tally of what came back.

    python scripts/cli_fuzz.py --cases 160 --seed 0          # from the checkout's root
    python scripts/cli_fuzz.py --cases 40 --keep out/fuzz    # keep the inputs and outputs

Every case must end in exit code 0, 1 or 2 with no traceback on stderr, within the
timeout and the cap; the script prints the tally (cases, exit codes, errors by kind,
tracebacks, timeouts, peak memory) and exits 1 if any case broke that contract.
Inputs are the CLI's file readers' (scenario, config, map YAML with PGM/PNG, MovingAI,
reference CSV) broken the ways the hypothesis tests break them (tests/test_fuzz_readers.py),
plus devices, pipes, huge headers, deep nesting and output paths that cannot be written.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "helpers"))
from fuzz_inputs import png_claiming, toml_text  # noqa: E402  # the same broken inputs as the reader tests

TRICKY = [0, -1, 2**63, 1e300, -1e300, "inf", "nan", 1e-300, "fine", "", True, [], [0], [1e300, 1e300],
          ["inf", 0, 1, 1], {}, {"a": 1}, "x" * 200, 0.5, 3]

HALL = {"name": "f", "time_limit_s": 8.0,
        "map": {"size_m": [6.0, 4.0], "resolution_m": 0.1, "rectangles": [[2.5, 0.2, 3.0, 1.5]]},
        "start": {"xy": [1.0, 2.0], "heading_rad": 0.0}, "goal": {"xy": [5.0, 2.0]},
        "movers": [{"xy": [4.0, 3.2], "velocity_xy": [0.0, 0.3]}]}
SCENARIO_LEAVES = [("name",), ("time_limit_s",), ("map", "size_m"), ("map", "resolution_m"), ("map", "border_m"),
                   ("map", "rectangles"), ("map", "file"), ("map", "generator"), ("start", "xy"),
                   ("start", "heading_rad"), ("goal", "xy"), ("movers",), ("random_movers",), ("events",),
                   ("time_limt_s",), ("start", "headng_rad")]
CONFIG_LEAVES = [("risk", "lambda1"), ("global_planner", "max_nodes"), ("global_planner", "time_budget_s"),
                 ("robot", "length_m"), ("sim", "seed"), ("disturbance", "adhesion_regions"), ("risk", "lamda1"),
                 ("nosuch", "x"), ("tracker", "k_y")]
MAP_YAML = {"image": "m.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}


def with_leaves(tables: dict, rng: np.random.Generator, leaves, n: int) -> dict:
    out = json.loads(json.dumps(tables))
    for _ in range(n):
        path = leaves[rng.integers(len(leaves))]
        node = out
        for key in path[:-1]:
            if not isinstance(node.get(key), dict):
                node[key] = {}
            node = node[key]
        node[path[-1]] = TRICKY[rng.integers(len(TRICKY))]
    return out


def mutate(data: bytes, rng: np.random.Generator, edits: int) -> bytes:
    out = bytearray(data)
    for _ in range(edits):
        if not out:
            break
        i = int(rng.integers(len(out)))
        kind = rng.integers(3)
        if kind == 0:
            out[i] ^= int(rng.integers(1, 256))
        elif kind == 1:
            del out[i:]
        else:
            out[i:i] = bytes([int(rng.integers(256))]) * int(rng.integers(1, 8))
    return bytes(out)


def make_case(k: int, rng: np.random.Generator, d: Path) -> list[str]:
    """Write case ``k``'s files into ``d``; return its CLI arguments."""
    kind = ["scenario", "config", "map", "pgm", "png", "movingai", "reference", "special"][k % 8]
    if kind == "scenario":
        p = d / "s.toml"
        p.write_bytes(mutate(toml_text(with_leaves(HALL, rng, SCENARIO_LEAVES, int(rng.integers(1, 3)))).encode(),
                             rng, int(rng.integers(0, 2))))
        return ["run", "--scenario", str(p), "--method", ["ipc", "dwa-fixed", "rrtstar-pid"][k % 3], "--json"]
    if kind == "config":
        p = d / "c.toml"
        p.write_bytes(mutate(toml_text(with_leaves({}, rng, CONFIG_LEAVES, int(rng.integers(1, 4)))).encode(),
                             rng, int(rng.integers(0, 3))))
        return ["config", "check", str(p)]
    if kind in ("map", "pgm", "png"):
        w, h = (8, 6) if kind != "pgm" else [(8, 6), (10**5, 10**5), (2**31, 3), (-1, 4)][k % 4]
        image = "m.png" if kind == "png" else "m.pgm"
        if kind == "png":
            (d / image).write_bytes(mutate(png_claiming(*[(4, 4), (12_000, 12_000), (2**20, 2**20)][k % 3]), rng,
                                           int(rng.integers(0, 3))))
        else:
            body = np.full(max(w, 1) * max(h, 1) if w * h < 10**6 else 100, 254, np.uint8).tobytes()
            (d / image).write_bytes(mutate(f"P5\n{w} {h}\n255\n".encode() + body, rng, int(rng.integers(0, 3))))
        doc = dict(MAP_YAML, image=image)
        if kind == "map":
            key = sorted(doc)[int(rng.integers(len(doc)))]
            doc[key] = TRICKY[int(rng.integers(len(TRICKY)))]
        p = d / "m.yaml"
        p.write_text(json.dumps(doc))
        if k % 2:
            return ["maps", "info", str(p)]
        return ["plan", "--map", str(p), "--start", "0.2", "0.2", "--goal", "0.6", "0.4", "--json"]
    if kind == "movingai":
        hw = [(6, 8), (10**6, 10**6), (3, 2**31), ("x", 4)][k % 4]
        rows = ["".join(rng.choice(list("@..T.GSx"), 8)) for _ in range(6)]
        p = d / "m.map"
        p.write_bytes(mutate(f"type octile\nheight {hw[0]}\nwidth {hw[1]}\nmap\n{chr(10).join(rows)}\n".encode(),
                             rng, int(rng.integers(0, 2))))
        return ["maps", "info", str(p)] + (["--resolution", str([0.1, 1e-9, 1e6][k % 3])] if k % 2 else [])
    if kind == "reference":
        n = int(rng.integers(2, 40))
        t = np.arange(n) * 0.1
        cols = np.column_stack([t, t * 0.4, np.zeros(n), np.zeros(n), np.full(n, 0.4), np.zeros(n)]).astype(object)
        for _ in range(int(rng.integers(0, 3))):
            cols[rng.integers(n), rng.integers(6)] = [1e300, "nan", "inf", "a", "", -1][int(rng.integers(6))]
        text = "t,x,y,psi,v,kappa\n" + "\n".join(",".join(str(v) for v in row) for row in cols) + "\n"
        p = d / "r.csv"
        p.write_bytes(mutate(text.encode(), rng, int(rng.integers(0, 2))))
        return ["track", "--reference", str(p), "--controller", ["adaptive", "pid", "fixed"][k % 3], "--json"]
    return special(k // 8, d)


def special(i: int, d: Path) -> list[str]:
    """Inputs no mutation reaches: devices, pipes, huge declared sizes, deep nesting, bad outputs."""
    fifo = d / "pipe.toml"
    os.mkfifo(fifo)
    (d / "deep.toml").write_text("a = " + "[" * 5000 + "]" * 5000)
    (d / "empty.toml").write_text("")
    (d / "zero.yaml").write_text(json.dumps(dict(MAP_YAML, image="/dev/zero")))
    (d / "far.toml").write_text(toml_text({**HALL, "time_limit_s": 1e300}))
    cases = [
        ["config", "check", "/dev/zero"], ["run", "--scenario", str(fifo)], ["config", "check", str(fifo)],
        ["track", "--reference", "/dev/zero"], ["maps", "info", str(d / "zero.yaml")],
        ["config", "check", str(d / "deep.toml")], ["run", "--scenario", str(d / "deep.toml")],
        ["run", "--scenario", str(d / "far.toml")], ["run", "--scenario", "known-static", "--record", str(d)],
        ["maps", "random", "--density", "0.2", "--seed", "1", "--size", "20000", "20000", "--out", str(d / "r.yaml")],
        ["maps", "random", "--density", "0.2", "--seed", "1", "--resolution", "1e-9", "--out", str(d / "r.yaml")],
        ["plan", "--map", "/dev/zero", "--start", "1", "1", "--goal", "2", "2"],
        ["serve", "--recordings", "/dev/zero"], ["config", "check", str(d / "empty.toml")],
        ["run", "--scenario", "known-static", "--record", "/proc/version/x.mcap"],
        ["track", "--reference", str(d)],
    ]
    return cases[i % len(cases)]


def run_case(args: list[str], cap_bytes: int, timeout_s: float, cwd: Path) -> dict:
    cmd = ["prlimit", f"--as={cap_bytes}", sys.executable, "-m", "workbench", *args]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    timer = threading.Timer(timeout_s, proc.kill)
    timer.start()
    out: dict = {}

    def drain():
        out["stdout"], out["stderr"] = proc.stdout.read(), proc.stderr.read()

    reader = threading.Thread(target=drain)
    reader.start()
    _, status, usage = os.wait4(proc.pid, 0)  # the rusage of this one child: its peak RSS
    timer.cancel()
    reader.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    stderr = out["stderr"].decode(errors="replace")
    lines = [ln for ln in stderr.splitlines() if ln.startswith("error: ")]
    return {"args": args, "rc": proc.returncode, "wall_s": time.monotonic() - t0, "peak_mb": usage.ru_maxrss / 1024,
            "traceback": "Traceback (most recent call last)" in stderr, "timeout": time.monotonic() - t0 >= timeout_s,
            "error": lines[-1] if lines else "", "stderr_tail": stderr[-400:]}


def error_kind(message: str) -> str:
    """A coarse class of a one-line error, for the tally (file paths left out of the match)."""
    message = re.sub(r"\S*/\S*", "", message)
    rules = [("limit", r"over the limit|at most|more than .* points"), ("not a regular file", r"not a regular file"),
             ("unknown key", r"unknown key"), ("wrong type or range", r"must be|out of range|beyond"),
             ("not valid TOML/YAML", r"not valid (TOML|YAML)|not a text"), ("missing field", r"missing"),
             ("corrupt image/map", r"PGM|image|MovingAI|terrain|header|truncated|size mismatch|map"),
             ("cannot write", r"cannot write|is a directory"), ("reference rows", r"row|column|reference"),
             ("placement", r"inside|off the map|overlaps")]
    for name, pattern in rules:
        if re.search(pattern, message):
            return name
    return "other"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=160)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cap-gb", type=float, default=4.0)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--keep", metavar="DIR", help="keep every case's files and a cases.json here")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    base = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="cli-fuzz-"))
    base.mkdir(parents=True, exist_ok=True)
    results = []
    for k in range(args.cases):
        d = base / f"case{k:03d}"
        d.mkdir(exist_ok=True)
        argv = make_case(k, rng, d)
        r = run_case(argv, int(args.cap_gb * 2**30), args.timeout, ROOT)
        results.append(r)
        bad = r["traceback"] or r["timeout"] or r["rc"] not in (0, 1, 2)
        print(f"{k:4d} rc={r['rc']:<3d} {r['wall_s']:5.1f}s {r['peak_mb']:6.0f}MB {'BROKEN ' if bad else ''}"
              f"{' '.join(argv)[:90]}  {r['error'][:100]}", file=sys.stderr, flush=True)
    if args.keep:
        (base / "cases.json").write_text(json.dumps(results, indent=1))
    broken = [r for r in results if r["traceback"] or r["timeout"] or r["rc"] not in (0, 1, 2)]
    codes = collections.Counter(r["rc"] for r in results)
    kinds = collections.Counter(error_kind(r["error"]) for r in results if r["rc"] == 2)
    peak = max(results, key=lambda r: r["peak_mb"])
    print(f"inputs tried        {len(results)}")
    print("exit codes          " + ", ".join(f"{c}: {n}" for c, n in sorted(codes.items())))
    print("errors by kind      " + ", ".join(f"{k}: {n}" for k, n in kinds.most_common()))
    print(f"tracebacks          {sum(r['traceback'] for r in results)}")
    print(f"timeouts            {sum(r['timeout'] for r in results)} (limit {args.timeout:g} s)")
    print(f"peak memory         {peak['peak_mb']:.0f} MB ({' '.join(peak['args'])[:80]}); cap {args.cap_gb:g} GB")
    print(f"longest case        {max(r['wall_s'] for r in results):.1f} s")
    for r in broken:
        print(f"BROKEN rc={r['rc']} {' '.join(r['args'])}: {r['stderr_tail']!r}")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
