"""Tracing a round of passes over a set of pixels, in this process or on every core.

:func:`trace_pixels` is the unit of work, a pure function of (compiled scene, pixels, passes, seed):
it returns each pixel's sums over those passes, accumulated in pass order. Because a sample's random
numbers depend on (seed, pixel, pass, dimension) only (sequence.py) and each pixel's sums are added
up in pass order from zero, the result for a pixel does not depend on which other pixels share its
batch: any split of the image -- chunks, processes, Dask tiles (``vrtools.executor``) -- gives the
same image bit for bit.

:class:`ProcessRunner` runs a round on worker processes forked after the scene is compiled (they
share its arrays and its ray-tracing BVH, built before the fork, copy-on-write); the active pixels go to them
and the sums come back through shared memory, so only a few numbers per task cross a pipe.
"""

from __future__ import annotations

import mmap
import os
import signal
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..tasks import available_cores
from .film import pixel_slice
from .integrator import PassStats, Tracer, shared_tracer
from .sequence import Sampler, splitmix64, to_unit

CHUNK = 262144      # samples per Tracer.trace call
WAVE = 32768        # paths in flight in one call (see Tracer.trace)
AOV_CHANNELS = {"albedo": 3, "normal": 3, "depth": 1, "alpha": 1, "hit": 1, "background": 3}
"""Per-sample layers the tracer writes (Tracer.trace): the first opaque hit's diffuse colour, shading
normal and camera distance, 1 where the camera sees geometry or an opaque background (alpha), 1
where it sees geometry or a light (hit: the samples the depth is averaged over), and the radiance
of a transparent background (what the PNG's straight alpha leaves out)."""
WIDTH = 6 + sum(AOV_CHANNELS.values())     # columns of one pixel's sums: radiance, its square, the AOVs

_PHI2 = 1.324717957244746  # the plastic number: R2 sequence step (Roberts 2018)
R2 = np.array([1.0 / _PHI2, 1.0 / (_PHI2 * _PHI2)])
# lens positions (depth of field): a second Kronecker sequence whose steps (sqrt 13 - 3, cbrt 2 - 1)
# are rationally independent of R2's (other number fields), so (pixel, lens) is jointly
# equidistributed over passes; of the square- and cube-root pairs tried, this one gave the most even
# 2-D projections with the pixel dimensions (max cell / mean 1.75 over 64-1024 passes; random ~2.7)
LENS = np.array([np.sqrt(13.0) - 3.0, np.cbrt(2.0) - 1.0])
_CAMERA_DIMS = np.array([0x51, 0x52, 0x53, 0x54], np.uint64) << np.uint64(40)   # hash inputs of the 4 shifts


def new_aovs(n: int) -> dict[str, np.ndarray]:
    """Zeroed per-sample AOV arrays for ``n`` samples (or per-pixel sums for ``n`` pixels)."""
    return {k: np.zeros((n, c)) for k, c in AOV_CHANNELS.items()}


def camera_u(seed: int, pixels: np.ndarray, passes: np.ndarray) -> np.ndarray:
    """(n, 4) positions in the pixel (2) and on the lens (2) of pass ``passes[i]`` of pixel
    ``pixels[i]``: the R2 and LENS Kronecker sequences over passes, Cranley-Patterson rotated by a
    hash of (seed, pixel): every pass is uniformly distributed (unbiased), the passes of one pixel
    are evenly spread."""
    key = splitmix64(np.asarray(pixels, np.uint64) ^ splitmix64(np.array([seed & (2 ** 64 - 1)], np.uint64)))
    step = (np.asarray(passes, np.float64) + 1.0)[:, None]
    shift = np.stack([to_unit(splitmix64(key ^ d)) for d in _CAMERA_DIMS], axis=1)
    u = shift + step * np.concatenate([R2, LENS])
    return u - np.floor(u)


@dataclass
class Sums:
    """Per-pixel sums of one round (rows in the order of the pixels traced) and its statistics."""
    data: np.ndarray            # (a, WIDTH): radiance (3), squared radiance (3), AOV sums
    stats: PassStats = field(default_factory=PassStats)
    rays: int = 0


Report = Callable[[float], None]
"""``report(fraction)``: the share (0..1) of a round's samples traced so far, called as chunks or
pieces of it finish (the render's progress within a round)."""


def trace_pixels(tracer: Tracer, pixels: np.ndarray, first: int, k: int, width: int, seed: int,
                 pixel_filter: Any = None, out: np.ndarray | None = None, low_discrepancy: bool = True,
                 report: Report | None = None) -> Sums:
    """Passes ``first`` .. ``first + k - 1`` of the (global, increasing) ``pixels`` of an image
    ``width`` wide: each pixel's sums over those passes, added in pass order from zero (into
    ``out``, shape (a, WIDTH), when given). Samples are traced in chunks of at most CHUNK, pass by
    pass (several passes per chunk when there are few pixels); ``report`` hears after each one."""
    a = pixels.size
    data = np.zeros((a, WIDTH)) if out is None else out
    data[:] = 0.0
    stats = PassStats()
    rays0 = tracer.accel.rays
    total = a * k
    starts = list(range(0, total, CHUNK)) or [0]
    for lo in starts:
        hi = min(total, lo + CHUNK)
        if hi <= lo:
            break
        flat = np.arange(lo, hi)
        j, pos = flat // a, flat % a
        pix = pixels[pos]
        passes = first + j
        cam = camera_u(seed, pix, passes)
        weight = None
        if pixel_filter is not None:
            cam[:, :2], weight = pixel_filter.sample(cam[:, :2])
        aov = new_aovs(flat.size)
        sampler = Sampler(seed, pix, passes, low_discrepancy)
        vals = tracer.trace(pix % width, pix // width, sampler, stats, aov, cam, wave=WAVE)
        if weight is not None:
            vals *= weight[:, None]
        cols = np.concatenate([vals, vals * vals, *aov.values()], axis=1)
        cuts = np.flatnonzero(np.diff(j)) + 1            # where one pass ends inside the chunk
        for s, e in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [flat.size]])):
            at = pixel_slice(pos[s:e])                   # consecutive positions: a slice
            data[at] += cols[s:e]
        if report is not None:
            report(hi / total)
    return Sums(data, stats, tracer.accel.rays - rays0)


# ---------------------------------------------------------------------------------------------- runners

class LocalRunner:
    """Rounds traced in this process, on one core."""

    jobs = 1

    def __init__(self, cs: Any, max_depth: int, seed: int, low_discrepancy: bool = True) -> None:
        self.tracer = shared_tracer(cs, max_depth)
        self.cs, self.seed, self.ld = cs, seed, low_discrepancy
        self.rays = 0

    def run(self, pixels: np.ndarray, first: int, k: int,
            report: Report | None = None) -> tuple[np.ndarray, PassStats]:
        """Passes ``first`` .. ``first + k - 1`` of ``pixels`` (global ids, increasing): their sums,
        rows in the order of ``pixels``, and the statistics; ``report`` hears as chunks finish."""
        s = trace_pixels(self.tracer, pixels, first, k, self.cs.width, self.seed, self.cs.pixel_filter,
                         low_discrepancy=self.ld, report=report)
        self.rays += s.rays
        return s.data, s.stats

    def close(self) -> None:
        pass


_FORKED: dict[str, Any] = {}     # what forked workers inherit: the scene, the shared buffers, the settings


def _shared(shape: tuple[int, ...], dtype: Any) -> np.ndarray:
    """A zeroed array in anonymous shared memory (MAP_SHARED): forked children see the same pages."""
    n = int(np.prod(shape)) * np.dtype(dtype).itemsize
    buf = mmap.mmap(-1, max(n, 1))
    return np.frombuffer(buf, dtype=dtype, count=int(np.prod(shape))).reshape(shape)


_BLAS_SETTERS = ("openblas_set_num_threads", "scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads_64_",
                 "openblas_set_num_threads64_", "MKL_Set_Num_Threads")


def limit_blas_threads(n: int = 1) -> bool:
    """Tell the BLAS NumPy loaded to use ``n`` threads (True when it could). Worker processes need
    it: each worker's small matrix products would otherwise start a BLAS thread per core, and
    workers x cores busy-waiting threads on a machine with as many cores as workers halve the
    speed (measured: 2 workers on 2 cores ran 1.7x slower than 1 without it, 1.94x faster with it)."""
    import ctypes
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            libs = {line.split()[-1] for line in fh if "blas" in line.lower() and line.rstrip().endswith(".so")
                    or ("blas" in line.lower() and ".so." in line)}
    except OSError:
        return False
    for path in sorted(libs):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _BLAS_SETTERS:
            fn = getattr(lib, name, None)
            if fn is not None:
                fn(ctypes.c_int(n))
                return True
    return False


def _worker_init() -> None:
    limit_blas_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent handles Ctrl-C and ends the workers
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)



def _worker_task(task: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    from .safety import quiet_numpy
    lo, hi, first, k = task
    st = _FORKED
    with quiet_numpy():
        s = trace_pixels(st["tracer"], st["pixels"][lo:hi], first, k, st["cs"].width, st["seed"],
                         st["cs"].pixel_filter, out=st["sums"][lo:hi], low_discrepancy=st["ld"])
    return s.stats.paths, s.stats.nonfinite, s.rays, hi - lo


PIECE_WAVES = 4
"""A worker's piece of a round is at least this many waves of samples (smaller pieces leave the
tracer's vector operations short), and a round is cut into at most PIECES_PER_JOB pieces a worker."""
PIECES_PER_JOB = 8


def round_pieces(a: int, k: int, jobs: int) -> np.ndarray:
    """Where a round of ``k`` passes over ``a`` pixels is cut for ``jobs`` workers (piece i is pixels
    edges[i]..edges[i + 1]): a piece is at least a wave of samples, and once there are enough for a
    piece a worker, the count is a multiple of ``jobs`` -- up to PIECES_PER_JOB a worker while the
    pieces stay PIECE_WAVES waves long -- so that equal pieces share out evenly, and a worker slowed
    by a busy machine takes fewer of them instead of holding up the round's end (5 equal pieces on 2
    workers would leave one doing 3)."""
    samples = a * k
    most = max(1, min(samples // WAVE, a))
    if most < jobs:
        return np.linspace(0, a, most + 1).astype(np.int64)
    per_job = max(1, min(PIECES_PER_JOB, samples // (PIECE_WAVES * WAVE * jobs), most // jobs))
    return np.linspace(0, a, jobs * per_job + 1).astype(np.int64)


class ProcessRunner:
    """Rounds traced by ``jobs`` forked worker processes. Each round's active pixels are cut into
    contiguous pieces (:func:`round_pieces`) that the workers take as they become free; a piece's
    sums are the same whoever traces it, so the image does not depend on ``jobs``."""

    def __init__(self, cs: Any, max_depth: int, seed: int, jobs: int, n_pixels: int,
                 low_discrepancy: bool = True) -> None:
        import multiprocessing as mp
        self.jobs = jobs
        self.rays = 0
        self.pixels = _shared((n_pixels,), np.int64)
        self.sums = _shared((n_pixels, WIDTH), np.float64)
        tracer = shared_tracer(cs, max_depth)   # its BVH built here, shared copy-on-write by the workers
        _FORKED.clear()
        _FORKED.update(cs=cs, tracer=tracer, seed=seed, ld=low_discrepancy, pixels=self.pixels, sums=self.sums)
        self.pool = mp.get_context("fork").Pool(jobs, initializer=_worker_init)

    def run(self, pixels: np.ndarray, first: int, k: int,
            report: Report | None = None) -> tuple[np.ndarray, PassStats]:
        """As :meth:`LocalRunner.run`; ``report`` hears as pieces finish."""
        a = pixels.size
        self.pixels[:a] = pixels
        edges = round_pieces(a, k, self.jobs)
        tasks = [(int(lo), int(hi), first, k) for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo]
        stats = PassStats()
        done = 0
        for paths, nonfinite, rays, traced in self.pool.imap_unordered(_worker_task, tasks):
            stats.paths += paths
            stats.nonfinite += nonfinite
            self.rays += rays
            done += traced
            if report is not None:
                report(done / a)
        return self.sums[:a], stats

    def close(self) -> None:
        self.pool.terminate()
        self.pool.join()
        _FORKED.clear()


def default_jobs() -> int:
    """The cores this process may run on (:func:`vrtools.tasks.available_cores`)."""
    return available_cores()


MIN_PARALLEL_SAMPLES = 1 << 18
"""Renders of fewer samples run in this process: forking workers and building their BVHs costs
about 0.05-0.3 s, a render of 262k samples about 0.3-1 s on one core."""


def make_runner(cs: Any, *, jobs: int, max_depth: int, seed: int, n_pixels: int, expected_samples: float,
                low_discrepancy: bool = True) -> LocalRunner | ProcessRunner:
    """The runner for a render: worker processes when ``jobs`` > 1 and the render is big enough to
    pay for starting them (MIN_PARALLEL_SAMPLES), else this process."""
    if jobs > 1 and expected_samples >= MIN_PARALLEL_SAMPLES and hasattr(os, "fork"):
        return ProcessRunner(cs, max_depth, seed, jobs, n_pixels, low_discrepancy)
    return LocalRunner(cs, max_depth, seed, low_discrepancy)


__all__ = ["AOV_CHANNELS", "CHUNK", "LENS", "LocalRunner", "MIN_PARALLEL_SAMPLES", "PIECES_PER_JOB", "PIECE_WAVES",
           "ProcessRunner", "R2", "Report", "Sums", "WAVE", "WIDTH", "camera_u", "default_jobs", "make_runner", "new_aovs",
           "round_pieces", "trace_pixels"]
