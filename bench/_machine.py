"""What this machine gives several busy processes, whatever vrtools does: the control rows of
bench/render.py --scaling and bench/scale.py, and a way to run a measurement on one core."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from contextlib import contextmanager
from typing import Iterator

SPIN = 15_000_000


def spin(n: int = SPIN) -> float:
    """Seconds for a fixed amount of pure-Python arithmetic (no memory traffic)."""
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i & 7
    return time.perf_counter() - t


def control(jobs: int, n: int = SPIN) -> float:
    """Wall time of ``jobs`` forked processes each running :func:`spin` at once (``jobs`` 1: in this
    process). On a machine whose cores are all its own, ``jobs * control(1) / control(jobs)`` is
    ``jobs``; on a shared VM it says how far 2 busy processes can go."""
    if jobs == 1:
        return spin(n)
    with mp.get_context("fork").Pool(jobs) as pool:
        t = time.perf_counter()
        pool.map(spin, [n] * jobs)
        return time.perf_counter() - t


@contextmanager
def one_core() -> Iterator[None]:
    """Run the body with this thread (and the threads it starts) on one core: what "1 core" means
    for a process that would otherwise use threads (vrtools.tasks.available_cores then says 1)."""
    if not hasattr(os, "sched_setaffinity"):
        yield
        return
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(before)})
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)
