"""A Dask worker's heap behaves as a plain process's: its nanny's malloc setting undone."""

import subprocess
import sys

import pytest

FAULTS_PER_ALLOCATION = """
import resource, sys
import numpy as np
if sys.argv[1] == "fixed":
    from workbench.bench.dask_workers import keep_arrays_on_the_heap
    assert keep_arrays_on_the_heap()
np.ones(1 << 19).sum()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(100):
    np.ones(1 << 19).sum()  # 4 MiB: under the nanny's setting, a fresh mmap each time
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 100)
"""


def _page_faults_per_allocation(mode: str) -> float:
    env = {"MALLOC_TRIM_THRESHOLD_": "65536", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", FAULTS_PER_ALLOCATION, mode], env=env,
                         capture_output=True, text=True, check=True)
    return float(out.stdout)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_an_array_allocated_on_a_dask_worker_reuses_the_heap_instead_of_faulting_in_fresh_pages():
    assert _page_faults_per_allocation("nanny") > 500  # 1024 pages of 4 KiB per array
    assert _page_faults_per_allocation("fixed") < 50


def test_every_dask_backend_registers_the_heap_setup_on_its_workers():
    from workbench.bench.executors import open_backend

    with open_backend(scheduler="local:1") as backend:
        plugins = backend.client.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.worker_plugins))
    assert "workbench-heap" in plugins
