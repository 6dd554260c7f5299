"""PSO tuning (eq. 4-5) for the "Run PSO" button, in a separate worker process.

A process, not a thread: the tuning runs hundreds of simulated tracking runs, and in a
thread they would compete with the sim thread and the frame pump for the GIL. The
worker composes the control engineer's pieces (``workbench.bench.tuning``'s parameter
box, cost J and position -> config, ``workbench.core.control.pso.pso_minimize``) and
reports each iteration back through a queue::

    cfg, best_j = tune_in_worker(cfg, "adaptive", progress=lambda f, j: print(f, j))
"""

from __future__ import annotations

import multiprocessing as mp
import queue as queue_mod
import threading

import numpy as np

from workbench.config import Config
from workbench.errors import InputError, WorkbenchError


def controller_for_method(method: str) -> str:
    """The tracking controller a navigation method runs (what the PSO tunes)."""
    from workbench.core.navigation.registry import method_spec

    return method_spec(method).controller


def tune_in_worker(cfg: Config, controller: str, progress, cancel: threading.Event | None = None, seed: int = 0):
    """Run the PSO in a child process; ``progress(fraction, best_j)`` per iteration.

    Returns ``(tuned_config, best_j)``. ``cancel.set()`` stops the worker.
    """
    from workbench.core.control.registry import tunable_controller_names

    if controller not in tunable_controller_names():
        raise InputError(f"the PSO cannot tune the '{controller}' controller "
                         f"(tunable: {', '.join(tunable_controller_names())})")
    ctx = mp.get_context("spawn")  # a clean interpreter: no copy of the server's threads
    messages = ctx.Queue()
    worker = ctx.Process(target=_worker, args=(cfg, controller, seed, messages), daemon=True, name="workbench-pso")
    worker.start()
    try:
        while True:
            if cancel is not None and cancel.is_set():
                raise WorkbenchError("PSO tuning stopped")
            try:
                kind, *payload = messages.get(timeout=0.2)
            except queue_mod.Empty:
                if not worker.is_alive():
                    raise WorkbenchError(f"the PSO worker ended unexpectedly (exit code {worker.exitcode})") from None
                continue
            if kind == "progress":
                progress(*payload)
            elif kind == "done":
                return payload[0], payload[1]
            elif kind == "error":
                raise WorkbenchError(payload[0])
    finally:
        if worker.is_alive():
            worker.terminate()
        worker.join(timeout=5.0)


def _worker(cfg: Config, controller: str, seed: int, messages) -> None:
    try:
        from workbench.bench.tuning import apply_position, config_cost, parameter_box
        from workbench.core.control.pso import pso_minimize

        lo, hi, current = parameter_box(cfg, controller)
        iterations = cfg.pso.iterations

        def evaluate(positions: np.ndarray) -> np.ndarray:
            return np.array([config_cost(apply_position(cfg, controller, p), controller) for p in positions])

        def on_iteration(it: int, best: float) -> None:
            messages.put(("progress", it / iterations, float(best)))

        result = pso_minimize(
            evaluate, lo, hi, particles=cfg.pso.particles, iterations=iterations, inertia=cfg.pso.inertia,
            c1=cfg.pso.c1, c2=cfg.pso.c2, rng=np.random.default_rng(seed), initial=current[None, :],
            on_iteration=on_iteration,
        )
        messages.put(("done", apply_position(cfg, controller, result.best_position), float(result.best_cost)))
    except Exception as exc:  # noqa: BLE001  # reported in the page by the parent
        messages.put(("error", f"{type(exc).__name__}: {exc}"))
