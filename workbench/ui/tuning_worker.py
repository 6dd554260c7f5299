"""PSO tuning (eq. 4-5) for the "Run PSO" button, in a separate worker process.

A process, not a thread: the tuning runs hundreds of simulated tracking runs, and in a
thread they would compete with the sim thread and the frame pump for the GIL. The
worker runs ``workbench.bench.tuning.tune_controller`` (in the worker itself, or with
the evaluations on a Dask cluster: ``workbench serve --scheduler ...``) and reports
each finished evaluation and each iteration's best back through a queue::

    cfg, best_j = tune_in_worker(cfg, "adaptive", progress=lambda done, total, j: print(done, total, j))
    cfg, best_j = tune_in_worker(cfg, "adaptive", print, scheduler="tcp://10.0.0.5:8786")

Stopping it (``cancel.set()``) raises :class:`TuningCancelled` with the best so far.
"""

from __future__ import annotations

import multiprocessing as mp
import queue as queue_mod
import threading

from workbench.config import Config
from workbench.errors import InputError, WorkbenchError


def controller_for_method(method: str) -> str:
    """The tracking controller a navigation method runs (what the PSO tunes)."""
    from workbench.core.navigation.registry import method_spec

    return method_spec(method).controller


class TuningCancelled(Exception):
    """The tuning was stopped after ``done`` of ``total`` evaluations. ``config`` holds the
    swarm's best so far (None if the first iteration had not finished), ``best_j`` its J."""

    def __init__(self, config: Config | None, best_j: float, done: int, total: int):
        super().__init__(f"PSO tuning stopped after {done} of {total} evaluations")
        self.config, self.best_j, self.done, self.total = config, best_j, done, total


def tune_in_worker(cfg: Config, controller: str, progress, cancel: threading.Event | None = None, seed: int = 0,
                   scheduler: str | None = None):
    """Run the PSO in a child process; ``progress(done, total, best_j)`` per finished evaluation.

    With ``scheduler`` (``tcp://HOST:PORT`` or ``local:N``) the child sends the
    evaluations to that Dask cluster and only updates the swarm itself. Returns
    ``(tuned_config, best_j)``. ``cancel.set()`` stops the worker and raises
    :class:`TuningCancelled` with the best so far.
    """
    from workbench.bench.executors import check_scheduler
    from workbench.core.control.registry import tunable_controller_names

    if controller not in tunable_controller_names():
        raise InputError(f"the PSO cannot tune the '{controller}' controller "
                         f"(tunable: {', '.join(tunable_controller_names())})")
    if scheduler is not None:
        check_scheduler(scheduler)
    ctx = mp.get_context("spawn")  # a clean interpreter: no copy of the server's threads
    messages = ctx.Queue()
    # A daemonic process may not start children, and a LocalCluster's workers are children.
    worker = ctx.Process(target=_worker, args=(cfg, controller, seed, scheduler, messages), daemon=scheduler is None,
                         name="workbench-pso")
    worker.start()
    best: tuple[Config | None, float] = (None, float("nan"))
    counts = (0, 0)
    try:
        while True:
            stopping = cancel is not None and cancel.is_set()
            try:
                # Once stopping, only what is queued already counts (an iteration's best may be in it).
                kind, *payload = messages.get_nowait() if stopping else messages.get(timeout=0.2)
            except queue_mod.Empty:
                if stopping:
                    raise TuningCancelled(best[0], best[1], *counts) from None
                if not worker.is_alive():
                    raise WorkbenchError(f"the PSO worker ended unexpectedly (exit code {worker.exitcode})") from None
                continue
            if kind == "progress":
                counts = (payload[0], payload[1])
                progress(*payload)
            elif kind == "best":
                best = (payload[0], payload[1])
            elif kind == "done":
                return payload[0], payload[1]
            elif kind == "error":
                raise WorkbenchError(payload[0])
    finally:
        if worker.is_alive():
            worker.terminate()
        worker.join(timeout=5.0)


def _worker(cfg: Config, controller: str, seed: int, scheduler: str | None, messages) -> None:
    try:
        from workbench.bench.executors import open_backend
        from workbench.bench.tuning import tune_controller

        def on_progress(done: int, total: int, best: float) -> None:
            messages.put(("progress", done, total, float(best)))

        def on_best(config: Config, best: float) -> None:
            messages.put(("best", config, float(best)))

        with open_backend(scheduler=scheduler) as backend:
            result = tune_controller(controller, cfg, backend=backend, seed=seed, progress=False,
                                     on_progress=on_progress, on_best=on_best)
        messages.put(("done", result.config, float(result.best_cost)))
    except WorkbenchError as exc:  # reported in the page by the parent
        messages.put(("error", str(exc)))
    except Exception as exc:  # noqa: BLE001  # reported in the page by the parent
        messages.put(("error", f"{type(exc).__name__}: {exc}"))
