"""A real Dask cluster on 127.0.0.1 for tests: a scheduler and workers as separate processes.

    with LoopbackCluster(workers=2) as cluster:
        main([..., "--scheduler", cluster.address])
        cluster.kill_worker(0)

Workers run without a nanny, one thread each, so killing one (SIGKILL) loses it for good
and its running task must be rescheduled on another. They import ``workbench`` from the
checkout under test (PYTHONPATH), not from wherever the package happens to be installed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import workbench

REPO_ROOT = Path(workbench.__file__).resolve().parent.parent
START_TIMEOUT_S = 60.0


class LoopbackCluster:
    def __init__(self, workers: int = 2):
        self.n_workers = workers
        self.address = ""
        self.workers: list[subprocess.Popen] = []
        self.scheduler: subprocess.Popen | None = None

    def __enter__(self) -> LoopbackCluster:
        self._dir = tempfile.TemporaryDirectory()
        info = Path(self._dir.name) / "scheduler.json"
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=REPO_ROOT)
        self.scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                           "--port", "0", "--no-dashboard", "--scheduler-file", str(info)], **quiet)
        deadline = time.monotonic() + START_TIMEOUT_S
        while not info.exists() or not info.read_text().strip():
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                self.__exit__()
                raise RuntimeError("the Dask scheduler did not start")
            time.sleep(0.1)
        self.address = json.loads(info.read_text())["address"]
        self.workers = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", self.address,
                                          "--no-nanny", "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
                                         **quiet) for _ in range(self.n_workers)]
        self.wait_for_workers(self.n_workers)
        return self

    def wait_for_workers(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=START_TIMEOUT_S) as client:
            client.wait_for_workers(n, timeout=START_TIMEOUT_S)

    def kill_worker(self, i: int) -> None:
        self.workers[i].kill()
        self.workers[i].wait()

    def __exit__(self, *exc) -> None:
        for p in [*self.workers, self.scheduler]:
            if p is not None and p.poll() is None:
                p.terminate()
        for p in [*self.workers, self.scheduler]:
            if p is not None:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
        self._dir.cleanup()
