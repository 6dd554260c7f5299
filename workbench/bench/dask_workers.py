"""What every Dask worker that runs trials is given: a heap set up as in a plain process.

Imported only where a Dask backend is built, so that the rest of ``bench`` does not
pay for importing ``distributed``.
"""

from __future__ import annotations

import ctypes
import ctypes.util

from distributed.diagnostics.plugin import WorkerPlugin

# glibc's mallopt parameters, and the values that keep a trial's numpy arrays on the heap.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD_BYTES = 32 << 20  # glibc's own upper bound for this parameter
_TRIM_THRESHOLD_BYTES = 128 << 20


def keep_arrays_on_the_heap() -> bool:
    """Undo, in this process, the malloc setting that Dask's nanny gives every worker.

    The nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``. Setting that turns
    off glibc's adaptive mmap threshold, so every array over 128 KiB is a fresh mmap
    and its pages fault in again on each allocation: a planning trial took 2.1x as long
    (sys time 0.5 s -> 5.0 s) with it. Large fixed thresholds put such arrays back on
    the heap, as a plain process has them. False where libc has no ``mallopt``.
    """
    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD_BYTES))


class HeapSetup(WorkerPlugin):
    """A Dask worker plugin that runs :func:`keep_arrays_on_the_heap` on every worker,
    those that join later and those a nanny restarts included."""

    def setup(self, worker) -> None:
        keep_arrays_on_the_heap()
