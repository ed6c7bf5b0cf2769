"""glibc's allocator tuned for NumPy-heavy work, once per process (:func:`tune_malloc`)."""

from __future__ import annotations

import os
import sys

_TUNED = False


def tune_malloc() -> None:
    """Keep freed heap memory for reuse (glibc only, once per process). A render bounce or a mesh
    conversion allocates and frees hundreds of 0.25-64 MB NumPy temporaries, and glibc's default
    thresholds (or Dask's worker setting, ``MALLOC_TRIM_THRESHOLD_=65536``) hand them back to the
    kernel, so every new one page-faults again. With allocations below 64 MB served from the heap
    and up to 256 MB of free heap kept, renders run ~10% faster (the Cornell box, 256x256) and a
    20k-triangle conversion in a Dask worker ~20% faster (0.117 -> 0.096 s a task).

    This changes the whole process's allocator, so the library never calls it on its own: the
    commands do (``vrtool render``, ``convert``, ``demo``), and so do the worker processes of
    :mod:`vrtools.executor` before their first task (a host application may too). Set
    ``VRTOOLS_MALLOC_DEFAULT=1`` (in the workers' environment too) to leave malloc alone."""
    global _TUNED
    if _TUNED or not sys.platform.startswith("linux") or os.environ.get("VRTOOLS_MALLOC_DEFAULT"):
        return
    _TUNED = True
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 256 << 20)   # M_TRIM_THRESHOLD
        libc.mallopt(-3, 64 << 20)    # M_MMAP_THRESHOLD
    except (OSError, AttributeError):   # not glibc
        pass
