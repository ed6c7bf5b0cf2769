"""What this machine gives several busy processes, whatever vrtools does: the control rows of
bench/render.py --scaling and bench/scale.py (pure-Python arithmetic, and renders on independent
processes sharing nothing), and a way to run a measurement on one core."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from contextlib import contextmanager
from typing import Any, Iterator

import numpy as np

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


_ALONE: dict[str, Any] = {}     # what a forked process of independent() renders with


def _alone_start(cs: Any, barrier: Any) -> None:
    """Pool initializer of :func:`independent`: a tracer of the process's own (not the compiled
    scene's shared one, which a forked process would inherit: a BVH of its own), warmed."""
    from vrtools.render.integrator import Tracer
    from vrtools.render.parallel import limit_blas_threads
    limit_blas_threads(1)
    tracer = Tracer(cs, max_depth=64, threaded=True)
    tracer.warm()
    _ALONE.update(cs=cs, tracer=tracer, pixels=np.arange(cs.width * cs.height), barrier=barrier)
    _trace((0, 1), _ALONE["pixels"][:4096])


def _trace(passes: tuple[int, int], pixels: np.ndarray) -> None:
    from vrtools.render.parallel import trace_pixels
    cs = _ALONE["cs"]
    trace_pixels(_ALONE["tracer"], pixels, passes[0], passes[1], cs.width, 1, cs.pixel_filter)


def _alone_render(passes: tuple[int, int]) -> float:
    """Seconds for passes ``first .. first + k - 1`` of the whole image, started together with the
    other processes' (the barrier), so that each process takes exactly one share."""
    _ALONE["barrier"].wait()
    t = time.perf_counter()
    _trace(passes, _ALONE["pixels"])
    return time.perf_counter() - t


def independent(cs: Any, spp: int, jobs: int) -> float:
    """Wall time of ``jobs`` independent renders at once, each in a process of its own with its own
    tracer and BVH, sharing nothing, together tracing the ``spp`` passes of the image (``jobs`` 1:
    this process alone). Against 1 process it is the speed-up the machine gives this workload's
    NumPy and embree code with no coordination at all, the ceiling of any split over processes."""
    ctx = mp.get_context("fork")
    if jobs == 1:
        _alone_start(cs, ctx.Barrier(1))
        return _alone_render((0, spp))
    barrier = ctx.Barrier(jobs)
    shares = [(i * spp // jobs, (i + 1) * spp // jobs - i * spp // jobs) for i in range(jobs)]
    with ctx.Pool(jobs, initializer=_alone_start, initargs=(cs, barrier)) as pool:
        return max(pool.map(_alone_render, shares, chunksize=1))
