"""The trial runner: one small interface between experiments and where they execute.

An experiment is a list of trial specs (plain picklable dicts: seeds, names, numbers,
the config as a dict or TOML text; never a simulator or a UI handle) and a module-level
trial function ``trial_fn(spec)`` that returns the trial's result (a row, or a list of
rows). ``run_trials`` maps the function over the specs on a backend
(``workbench.bench.executors``: serial, process pool or Dask) with one progress bar and
one fault policy for all of them, and returns the results in spec order::

    rows = run_trials(plan_trial, specs, backend=backend, desc="planning",
                      partial=Path("out/planning_trials.partial.csv"), resume=True)

Faults: a trial that raises (or whose worker is lost for good) becomes
``failed_row(spec, error)``; the sweep goes on. With ``partial``, each finished trial is
appended to that file as it arrives, so Ctrl-C (which cancels what has not run) or a
crash loses nothing that finished, and ``resume=True`` skips the trials already there.
A trial is known by a hash of its spec, so a changed config or seed never reuses an old
result.
"""

from __future__ import annotations

import csv
import hashlib
import json
import sys
from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from workbench.bench.executors import Backend, ExecutorBackend, TrialFailed, open_backend

PARTIAL_HEADER = ["trial_key", "result_json"]


def failure_row(spec: dict, error: str) -> dict:
    """The default row of a failed trial."""
    return {"success": False, "error": error}


def run_trials(
    trial_fn: Callable[[dict], Any],
    specs: Iterable[dict],
    workers: int = 1,
    desc: str = "trials",
    executor: Executor | None = None,
    *,
    backend: Backend | None = None,
    failed_row: Callable[[dict, str], Any] = failure_row,
    partial: Path | None = None,
    resume: bool = False,
) -> list:
    """Results of ``trial_fn`` over ``specs``, in spec order; see the module doc.

    The backend is ``backend``, else ``executor`` wrapped, else a pool of ``workers``.
    """
    specs = list(specs)
    keys = [trial_key(s) for s in specs]
    done = read_partial(partial) if (partial is not None and resume) else {}
    results: list = [done.get(k) for k in keys]
    todo = [i for i, k in enumerate(keys) if k not in done]
    if partial is not None:
        start_partial(partial, keep=resume and partial.exists())
    own = backend is None
    if own:
        backend = ExecutorBackend(executor) if executor is not None else open_backend(workers)
    bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc=desc, file=sys.stderr, unit="trial",
               dynamic_ncols=True)
    try:
        with closing(backend.outcomes(trial_fn, [specs[i] for i in todo])) as finished:
            for j, outcome in finished:
                i = todo[j]
                if isinstance(outcome, TrialFailed):
                    outcome = failed_row(specs[i], outcome.error)
                results[i] = outcome
                if partial is not None:
                    append_partial(partial, keys[i], outcome)
                bar.update()
    except KeyboardInterrupt:
        saved = sum(r is not None for r in results)
        where = f"; {saved} of {len(specs)} trials are in {partial} (rerun with --resume)" if partial else ""
        print(f"\ninterrupted{where}", file=sys.stderr)
        raise
    finally:
        bar.close()
        if own:
            backend.close()
    return results


def trial_key(spec: dict) -> str:
    """A stable hash of a spec's content (the same spec, the same key, on any machine)."""
    text = json.dumps(spec, sort_keys=True, default=_plain)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def partial_path(csv_path: Path) -> Path:
    """``out/x.csv`` -> ``out/x.partial.csv``."""
    return csv_path.with_name(csv_path.stem + ".partial.csv")


def start_partial(path: Path, keep: bool) -> None:
    """Create ``path`` with its header, unless ``keep`` (resuming into it)."""
    if keep:
        return
    if path.exists():
        print(f"starting over: {path} is replaced (--resume would have continued it)", file=sys.stderr)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        csv.writer(f).writerow(PARTIAL_HEADER)


def append_partial(path: Path, key: str, result: Any) -> None:
    """One finished trial as one CSV line, flushed at once (a killed run keeps it)."""
    with path.open("a", newline="") as f:
        csv.writer(f).writerow([key, json.dumps(result, default=_plain)])


def read_partial(path: Path) -> dict[str, Any]:
    """trial key -> result of every complete line of ``path`` (a line cut by a kill is skipped)."""
    if not path.exists():
        return {}
    done = {}
    with path.open(newline="") as f:
        for line in csv.reader(f):
            if len(line) != 2 or line == PARTIAL_HEADER:
                continue
            try:
                done[line[0]] = json.loads(line[1])
            except json.JSONDecodeError:
                continue
    return done


def _plain(obj):
    """JSON for what ``json`` does not know: numpy scalars and arrays, bytes (as hex)."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, bytes):
        return obj.hex()
    raise TypeError(f"cannot store a {type(obj).__name__} in a trial result")
