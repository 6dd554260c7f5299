"""What the cluster path costs per task: empty trials through the same backend as a sweep.

    python -m workbench.bench.dask_overhead --scheduler tcp://127.0.0.1:8786 [--tasks 1000] [--repeats 3]
    python -m workbench.bench.dask_overhead --scheduler local:2

Prints the median over ``--repeats`` of the time per task when ``--tasks`` empty trials
are submitted at once (the cost a sweep pays per trial: submission, scheduling, result
transfer) and of a single task's round trip (the latency a PSO iteration's barrier adds).
Compare with a trial's own time: a planning trial takes about 0.2-0.5 s here. A command,
not a test: no thresholds here.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from workbench.bench.executors import open_backend
from workbench.errors import InputError

ROUND_TRIPS = 50


def empty_trial(spec):
    return spec


def seconds_per_task(backend, tasks: int) -> float:
    t0 = time.perf_counter()
    for _ in backend.outcomes(empty_trial, range(tasks)):
        pass
    return (time.perf_counter() - t0) / tasks


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scheduler", required=True, metavar="ADDRESS", help="tcp://HOST:PORT or local:N")
    p.add_argument("--tasks", type=int, default=1000, help="empty trials submitted at once (default 1000)")
    p.add_argument("--repeats", type=int, default=3, help="runs of the pipelined measurement (default 3)")
    args = p.parse_args(argv)
    try:
        if args.tasks < 1 or args.repeats < 1:
            raise InputError("--tasks and --repeats must be at least 1")
        with open_backend(scheduler=args.scheduler) as backend:
            seconds_per_task(backend, min(args.tasks, 50))  # warm: workers import and connect
            pipelined = statistics.median(seconds_per_task(backend, args.tasks) for _ in range(args.repeats))
            single = statistics.median(seconds_per_task(backend, 1) for _ in range(ROUND_TRIPS))
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{backend.name}: {pipelined * 1e3:.2f} ms per task with {args.tasks} submitted at once "
          f"(median of {args.repeats}); one task's round trip {single * 1e3:.1f} ms (median of {ROUND_TRIPS})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
