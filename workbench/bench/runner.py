"""The trial runner: one small interface between experiments and where they execute.

An experiment is a list of trial specs (plain picklable dicts) and a module-level trial
function ``trial_fn(spec) -> dict`` that returns one result row. ``run_trials`` maps the
function over the specs with an executor and a progress bar; the rows come back in spec
order whatever the executor. A distributed executor can replace the process pool by
passing ``executor=`` anything with the ``concurrent.futures.Executor.map`` contract:

    rows = run_trials(plan_trial, specs, workers=2, desc="planning")
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ProcessPoolExecutor

from tqdm import tqdm


def run_trials(
    trial_fn: Callable[[dict], dict],
    specs: Iterable[dict],
    workers: int = 1,
    desc: str = "trials",
    executor: Executor | None = None,
) -> list[dict]:
    """Rows of ``trial_fn`` over ``specs``, in order, with a progress bar on stderr."""
    specs = list(specs)
    bar = tqdm(total=len(specs), desc=desc, file=sys.stderr, unit="trial", dynamic_ncols=True)
    try:
        if executor is None and workers <= 1:
            rows = []
            for spec in specs:
                rows.append(trial_fn(spec))
                bar.update()
            return rows
        own = executor is None
        pool = executor or ProcessPoolExecutor(max_workers=workers)
        try:
            rows = []
            for row in pool.map(trial_fn, specs, chunksize=1):
                rows.append(row)
                bar.update()
            return rows
        finally:
            if own:
                pool.shutdown(cancel_futures=True)
    finally:
        bar.close()
