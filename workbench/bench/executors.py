"""Where trials execute: in this process, in a local process pool, or on a Dask cluster.

Every backend does one thing, ``outcomes(fn, args)``: run ``fn`` on each argument and
yield ``(index, outcome)`` as each finishes, where an outcome is ``fn``'s return value
or a :class:`TrialFailed` (the trial raised, or its worker was lost for good). Leaving
the loop early, Ctrl-C included, cancels whatever has not run. Progress, failure rows
and resumable output are built once on top of this (``workbench.bench.runner``)::

    with open_backend(scheduler="local:2") as backend:
        for i, outcome in backend.outcomes(square, [1, 2, 3]):
            ...

``--scheduler local:N`` starts a LocalCluster of N single-threaded worker processes for
the run (trials hold the GIL, so threads would only queue behind each other);
``--scheduler tcp://HOST:PORT`` uses a running cluster; ``--workers N`` a process pool.
"""

from __future__ import annotations

import argparse
import functools
import re
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures import as_completed as futures_as_completed
from dataclasses import dataclass
from typing import Any

from workbench.errors import InputError

# A worker that dies mid-task is rescheduled by the scheduler; ``retries`` covers the
# rest of what can fail around a task (a task that raises is caught inside it instead).
TASK_RETRIES = 2
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(tcp|tls|ws|wss)://[^\s/:]+:\d{1,5}$")
_LOCAL = re.compile(r"^local:(\d+)$")


@dataclass(frozen=True)
class TrialFailed:
    """The outcome of a trial that raised: ``error`` is ``"Type: message"``."""

    error: str


def run_guarded(fn: Callable[[Any], Any], arg: Any) -> Any:
    """``fn(arg)``, or a TrialFailed naming the exception: runs on the worker, so a trial
    that raises is one failed outcome and never a retry or a crashed sweep."""
    try:
        return fn(arg)
    except Exception as exc:  # noqa: BLE001  # any error of one trial is that trial's result
        return TrialFailed(f"{type(exc).__name__}: {exc}")


class Backend:
    """Runs functions over arguments; see the module doc. A context manager."""

    name = "serial"

    def outcomes(self, fn: Callable[[Any], Any], args: Iterable[Any]) -> Iterator[tuple[int, Any]]:
        for i, arg in enumerate(args):
            yield i, run_guarded(fn, arg)

    def close(self) -> None:
        pass

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ExecutorBackend(Backend):
    """Any ``concurrent.futures.Executor``; ``owned`` ones are shut down on close."""

    def __init__(self, executor: Executor, owned: bool = False, name: str = "executor"):
        self.executor, self.owned, self.name = executor, owned, name

    def outcomes(self, fn, args):
        index = {self.executor.submit(run_guarded, fn, arg): i for i, arg in enumerate(args)}
        try:
            for future in futures_as_completed(index):
                yield index[future], _outcome(future)
        finally:
            for future in index:
                future.cancel()

    def close(self) -> None:
        if self.owned:
            self.executor.shutdown(cancel_futures=True)


class DaskBackend(Backend):
    """A ``distributed.Client``; a LocalCluster it started is closed with it."""

    def __init__(self, client, cluster=None):
        self.client, self.cluster = client, cluster
        self.name = f"dask {client.scheduler.address}"
        from workbench.bench.dask_workers import HeapSetup

        client.register_plugin(HeapSetup(), name="workbench-heap")

    def outcomes(self, fn, args):
        from distributed import as_completed

        args = list(args)
        if not args:
            return
        futures = self.client.map(functools.partial(run_guarded, fn), args, pure=False, retries=TASK_RETRIES)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures):
                yield index[future.key], _outcome(future)
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _outcome(future) -> Any:
    """The future's value; losing the task for good (a pool broken by a dead worker,
    a task that killed too many Dask workers) is that trial's failure, not the sweep's."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001  # whatever the backend raises for a lost task
        return TrialFailed(f"{type(exc).__name__}: {exc}")


def check_scheduler(text: str) -> str:
    """``text`` if it is ``local:N`` (N >= 1) or ``tcp://HOST:PORT``; InputError otherwise.

    >>> check_scheduler("tcp://10.0.0.5:8786")
    'tcp://10.0.0.5:8786'
    """
    local = _LOCAL.match(text)
    if (local and int(local.group(1)) >= 1) or _ADDRESS.match(text):
        return text
    raise InputError(f"--scheduler must be tcp://HOST:PORT or local:N (N >= 1), got '{text}'")


def connect(scheduler: str) -> DaskBackend:
    """A DaskBackend on ``scheduler`` (see :func:`check_scheduler`); InputError if unreachable."""
    check_scheduler(scheduler)
    from distributed import Client, LocalCluster

    local = _LOCAL.match(scheduler)
    if local:
        cluster = LocalCluster(n_workers=int(local.group(1)), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return DaskBackend(Client(cluster), cluster)
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    return DaskBackend(client)


def open_backend(workers: int = 1, scheduler: str | None = None) -> Backend:
    """The backend for ``--scheduler`` if given, else a pool of ``workers`` processes, else serial."""
    if scheduler:
        return connect(scheduler)
    if workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    if workers == 1:
        return Backend()
    return ExecutorBackend(ProcessPoolExecutor(max_workers=workers), owned=True, name=f"{workers} processes")


def backend_from_args(args: argparse.Namespace) -> Backend:
    """The backend the parsed ``--workers``/``--scheduler`` ask for (``workbench.bench.args``); use it in a ``with``."""
    return open_backend(getattr(args, "workers", 1), getattr(args, "scheduler", None))
