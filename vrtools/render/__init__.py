"""vrtools.render: a NumPy + embreex reference path tracer for validating .vrscene scenes.

``render_scene(scene, ...)`` (or ``render_file(path, ...)``) returns a :class:`RenderResult`: the
linear image, its variance, the spp map, the AOVs and a :class:`RenderSummary` (statistics, what
stopped the render, the warnings as :class:`~vrtools.diagnostics.Diagnostic` s with the codes of
:mod:`vrtools.render.codes`). Nothing here prints: ``write_outputs(result, paths)`` writes the
images, and progress goes to a callback (``vrtool render`` passes :func:`vrtools.progress.terminal_bar`).

The render loop works in rounds of one or more passes (several per round when the image or the set
of active pixels is small), cut into chunks traced on a 2-thread pool; each chunk has its own seeded
generator, so the image depends on the seed only, not on the thread count or timing.
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..diagnostics import Diagnostic
from ..parse import Scene
from .compile import CompiledScene, compile_scene
from .film import Film, pixel_slice
from .integrator import PassStats, Tracer
from .output import color_map, write_image, write_outputs

RenderProgress = Callable[[str, float, str], None]
"""``progress(stage, fraction, detail)``: "compiling" at 0 (render_scene), then after every round of
passes "sampling" (fraction 0..1, non-decreasing, below 1), and once at the end "done" at 1.0: the
call of a :class:`vrtools.progress.ProgressBar`."""

DEFAULT_SPP = 64
MIN_ADAPTIVE_SPP = 16


@dataclass
class RenderSummary:
    width: int
    height: int
    spp: int                    # passes done (max samples in any pixel)
    mean_spp: float             # with a noise threshold, pixels may stop early
    time_s: float               # wall time of the render loop (compile excluded)
    compile_s: float
    rays: int                   # camera + bounce + shadow rays traced
    mrays_per_s: float
    nonfinite: int              # NaN/Inf samples guarded (set to 0)
    stopped_by: str             # "spp", "time" or "noise"
    warnings: list[Diagnostic] = field(default_factory=list)   # codes: vrtools.render.codes
    outputs: list[str] = field(default_factory=list)           # files written (write_outputs)
    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def line(self) -> str:
        spp = f"{self.spp} spp" if self.mean_spp >= self.spp - 1e-9 else f"{self.mean_spp:.1f}/{self.spp} spp"
        out = f" -> {', '.join(self.outputs)}" if self.outputs else ""
        return (f"render: {self.width}x{self.height}, {spp}, {self.time_s:.2f} s, {self.mrays_per_s:.2f} Mrays/s, "
                f"{self.nonfinite} NaN/Inf, {len(self.warnings)} warning{'s' if len(self.warnings) != 1 else ''}"
                f" (stopped by {self.stopped_by}){out}")

    __str__ = line


@dataclass
class RenderResult:
    image: np.ndarray           # (H, W, 3) float64 linear radiance
    variance: np.ndarray        # (H, W, 3) variance of each pixel's mean
    spp: np.ndarray             # (H, W) samples per pixel
    summary: RenderSummary
    compiled: CompiledScene
    aovs: dict[str, np.ndarray] = field(default_factory=dict)   # albedo, normal (H, W, 3), depth (H, W, 1)

    @property
    def warnings(self) -> list[Diagnostic]:
        """What the renderer approximated, ignored or could not read (``summary.warnings``)."""
        return self.summary.warnings


_PHI2 = 1.324717957244746  # the plastic number: R2 sequence step (Roberts 2018)
_R2 = np.array([1.0 / _PHI2, 1.0 / (_PHI2 * _PHI2)])
# lens positions (depth of field): a second Kronecker sequence whose steps (sqrt 13 - 3, cbrt 2 - 1)
# are rationally independent of R2's (other number fields), so (pixel, lens) is jointly
# equidistributed over passes; of the square- and cube-root pairs tried, this one gave the most even
# 2-D projections with the pixel dimensions (max cell / mean 1.75 over 64-1024 passes; random ~2.7)
_LENS = np.array([np.sqrt(13.0) - 3.0, np.cbrt(2.0) - 1.0])


# Render rounds: ROUND_CHUNKS chunks of up to CHUNK samples each, traced with at most WAVE paths
# in flight (measured on the 256x256 Cornell box: waves of 32k paths beat 64k ones by 1.3-1.6x, the
# bigger (N, 3) temporaries fall out of the L2 cache; regenerating paths in a wave saves the ~15%
# that each wave's few-path tail of bounces costs). The chunking does not depend on THREADS, so
# neither does the image.
CHUNK = 262144      # samples per Tracer.trace call
WAVE = 32768        # paths in flight in one call
ROUND_CHUNKS = 2    # a round is cut into a multiple of this many chunks (one per thread)
MIN_SPLIT = 4096    # a round of fewer rays is one chunk
THREADS = max(1, min(ROUND_CHUNKS, os.cpu_count() or 1))   # concurrent chunks (NumPy, embree release the GIL)


_MALLOC_TUNED = False


def tune_malloc() -> None:
    """Keep freed heap memory for reuse (glibc only, once per process): each bounce allocates and
    frees hundreds of 0.25-1 MB NumPy temporaries, and glibc's default thresholds hand them back to
    the kernel (mmap/trim), so every new one page-faults again. With allocations below 64 MB
    served from the heap and up to 256 MB of free heap kept, renders run ~10% faster (measured on
    the Cornell box, 256x256). This changes the whole process's allocator, so the library never
    calls it on its own: ``vrtool render``, ``vrtool demo`` and bench/render.py do (a host
    application may too). Set VRTOOLS_MALLOC_DEFAULT=1 to leave malloc alone."""
    global _MALLOC_TUNED
    if _MALLOC_TUNED or not sys.platform.startswith("linux") or os.environ.get("VRTOOLS_MALLOC_DEFAULT"):
        return
    _MALLOC_TUNED = True
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 256 << 20)   # M_TRIM_THRESHOLD
        libc.mallopt(-3, 64 << 20)    # M_MMAP_THRESHOLD
    except (OSError, AttributeError):   # not glibc
        pass


def _round_passes(n_active: int, left: int, adaptive: bool, done: int, timed: bool = False) -> int:
    """Passes traced together in one round: enough to give every thread a full chunk when the
    image (or the set of active pixels) is small, never more than the passes left. With a noise
    threshold a round does not run past the first noise check (MIN_ADAPTIVE_SPP passes); after it,
    and in time-limited renders from the start, a round adds at most a quarter of the passes done,
    so a converged pixel or the time limit is overshot by about 25% at most."""
    k = max(1, (CHUNK * ROUND_CHUNKS) // max(n_active, 1))
    if adaptive and done < MIN_ADAPTIVE_SPP:
        k = min(k, MIN_ADAPTIVE_SPP - done)
    elif adaptive or timed:
        k = min(k, max(1, done // 4))
    return max(1, min(k, left))


Piece = tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], PassStats]   # pixels, radiance, AOVs, stats


def _trace_round(tracer: Tracer, active: np.ndarray, first: int, k: int, w: int, shift: np.ndarray,
                 lens_shift: np.ndarray, seed: int,
                 pool: ThreadPoolExecutor | None) -> list[Piece]:
    """Trace passes first .. first + k - 1 over the active pixels as chunks of at most CHUNK samples
    (several passes per chunk when few pixels are active), on the thread pool. Chunk c of the
    round draws its numbers from the generator seeded [seed, first, c], so the image depends only
    on the seed, not on thread timing. Returns, in order, (pixels, radiance, AOVs, stats) pieces
    in which every pixel appears once (a chunk is cut where one pass ends)."""
    a = active.size
    total = a * k
    n_chunks = max(1, -(-total // CHUNK))
    if total >= MIN_SPLIT:
        n_chunks = -(-n_chunks // ROUND_CHUNKS) * ROUND_CHUNKS
    edges = np.linspace(0, total, n_chunks + 1).astype(np.int64)

    def run(c: int) -> list[Piece]:
        flat = np.arange(edges[c], edges[c + 1])
        j, pix = flat // a, active[flat % a]
        rng = np.random.default_rng([seed, first, c])
        st = PassStats()
        aov = {"albedo": np.zeros((flat.size, 3)), "normal": np.zeros((flat.size, 3)),
               "depth": np.zeros((flat.size, 1))}
        step = (first + j + 1)[:, None]
        cam_u = np.concatenate([np.mod(shift[pix] + step * _R2, 1.0),
                                np.mod(lens_shift[pix] + step * _LENS, 1.0)], axis=1)
        vals = tracer.trace(pix % w, pix // w, rng, st, aov, cam_u, wave=WAVE)
        cuts = np.flatnonzero(np.diff(j)) + 1            # where one pass ends inside the chunk
        pieces = []
        for lo, hi in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [flat.size]])):
            pieces.append((pix[lo:hi], vals[lo:hi], {key: v[lo:hi] for key, v in aov.items()},
                           st if lo == 0 else PassStats()))
        return pieces

    if pool is not None and n_chunks > 1:
        parts = list(pool.map(run, range(n_chunks)))
    else:
        parts = [run(c) for c in range(n_chunks)]
    return [piece for part in parts for piece in part]


def render_compiled(cs: CompiledScene, *, spp: int | None = None, time_limit: float | None = None,
                    noise_threshold: float | None = None, region: tuple[int, int, int, int] | None = None,
                    seed: int = 0, progress: RenderProgress | None = None,
                    max_depth: int = 64) -> RenderResult:
    """Render a compiled scene: ``spp`` passes (DEFAULT_SPP when no limit is given), or until
    ``time_limit`` seconds or every pixel's noise is below ``noise_threshold``; ``region`` (x0, y0,
    x1, y1) limits the pixels traced. The image depends on ``seed`` only."""
    t_start = time.perf_counter()
    if spp is None and time_limit is None and noise_threshold is None:
        spp = DEFAULT_SPP
    max_passes = spp if spp is not None else 1 << 30
    if max_passes < 1:
        raise ValueError("spp must be >= 1")
    w, h = cs.width, cs.height
    x0, y0, x1, y1 = region if region is not None else (0, 0, w, h)
    x0, x1 = max(0, min(x0, w)), max(0, min(x1, w))
    y0, y1 = max(0, min(y0, h)), max(0, min(y1, h))
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"empty region {region} for a {w}x{h} image")
    tracer = Tracer(cs, max_depth=max_depth, threaded=THREADS > 1)
    film = Film(w, h)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    active = (yy * w + xx).reshape(-1)
    stats = PassStats()
    stopped = "spp"
    passes = 0
    aov_sum = {"albedo": np.zeros((w * h, 3)), "normal": np.zeros((w * h, 3)), "depth": np.zeros((w * h, 1))}
    # pixel positions: the R2 low-discrepancy sequence over passes, Cranley-Patterson rotated by a
    # seeded per-pixel shift (each pass stays uniformly distributed, so the estimate is unbiased)
    shift = np.random.default_rng([seed, 1 << 20]).random((w * h, 2))
    lens_shift = np.random.default_rng([seed, 1 << 21]).random((w * h, 2))
    pool = ThreadPoolExecutor(max_workers=THREADS) if THREADS > 1 else None
    region_px = active.size
    try:
        while passes < max_passes:
            k = _round_passes(active.size, max_passes - passes, noise_threshold is not None, passes,
                              time_limit is not None)
            for pix, vals, pass_aov, st in _trace_round(tracer, active, passes, k, w, shift, lens_shift, seed, pool):
                film.add(pix, vals)
                at = pixel_slice(pix)
                for key, v in pass_aov.items():
                    aov_sum[key][at] += v
                stats.paths += st.paths
                stats.nonfinite += st.nonfinite
            passes += k
            elapsed = time.perf_counter() - t_start
            if noise_threshold is not None and passes >= min(MIN_ADAPTIVE_SPP, max_passes):
                active = active[film.noise(active) >= noise_threshold]
                if not active.size:
                    stopped = "noise"
                    break
            if progress is not None:
                progress("sampling", *_progress(passes, spp, time_limit, noise_threshold, elapsed,
                                                int(active.size), region_px, tracer.accel.rays))
            if time_limit is not None and elapsed >= time_limit:
                stopped = "time"
                break
    finally:
        if pool is not None:
            pool.shutdown()
    elapsed = time.perf_counter() - t_start
    scale = cs.exposure * cs.camera.pixel_weight()[..., None]   # physical exposure, dome circle, vignetting
    img = film.mean() * scale
    region_mask = np.zeros((h, w), bool)
    region_mask[y0:y1, x0:x1] = True
    summary = RenderSummary(
        width=w, height=h, spp=passes, mean_spp=float(film.n.reshape(h, w)[region_mask].mean()),
        time_s=elapsed, compile_s=0.0, rays=tracer.accel.rays, mrays_per_s=tracer.accel.rays / max(elapsed, 1e-9) / 1e6,
        nonfinite=stats.nonfinite, stopped_by=stopped, warnings=list(cs.warnings.diagnostics),
        mean=tuple(float(x) for x in img[region_mask].mean(axis=0)))  # type: ignore[arg-type]
    count = np.maximum(film.n, 1)[:, None]
    aovs = {k: (v / count).reshape(h, w, v.shape[1]) for k, v in aov_sum.items()}
    nrm = aovs["normal"]
    length = np.linalg.norm(nrm, axis=2, keepdims=True)
    aovs["normal"] = np.where(length > 0, nrm / np.where(length > 0, length, 1), 0.0)
    if progress is not None:
        progress("done", 1.0, f"{passes} spp, {summary.mrays_per_s:.2f} Mrays/s")
    return RenderResult(img, film.variance() * scale * scale, film.n.reshape(h, w), summary, cs, aovs)


def _progress(passes: int, spp: int | None, time_limit: float | None, noise_threshold: float | None,
              elapsed: float, active: int, region_px: int, rays: int) -> tuple[float, str]:
    """(fraction done, detail) after a round: the furthest of the passes against ``spp``, the time
    against ``time_limit`` and the converged pixels against the region (each one non-decreasing),
    short of 1 (only the end is 1); the detail says passes, active pixels, speed and time left."""
    fractions, left = [], []
    if spp is not None:
        fractions.append(passes / spp)
        left.append(elapsed / passes * (spp - passes))
    if time_limit is not None:
        fractions.append(elapsed / time_limit)
        left.append(time_limit - elapsed)
    if noise_threshold is not None:
        fractions.append(1.0 - active / max(region_px, 1))
    rem = f", ~{max(0.0, min(left)):.0f} s left" if left else ""
    detail = f"{passes} spp, {active} px active, {rays / max(elapsed, 1e-9) / 1e6:.2f} Mrays/s{rem}"
    return min(max(fractions, default=0.0), 0.999), detail


def render_scene(scene: Scene, *, spp: int | None = None, time_limit: float | None = None,
                 noise_threshold: float | None = None, width: int | None = None, height: int | None = None,
                 region: tuple[int, int, int, int] | None = None, camera: str | None = None, seed: int = 0,
                 base_dir: str = ".", progress: RenderProgress | None = None) -> RenderResult:
    """Compile ``scene`` (files it names resolve against ``base_dir``) and render it once; see
    :func:`render_compiled`. ``width`` alone keeps SettingsOutput's aspect ratio."""
    t0 = time.perf_counter()
    if progress is not None:
        progress("compiling", 0.0, "")
    cs = compile_scene(scene, camera=camera, width=width, height=height, base_dir=base_dir)
    t_compile = time.perf_counter() - t0
    res = render_compiled(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold,
                          region=region, seed=seed, progress=progress)
    res.summary.compile_s = t_compile
    return res


def render_file(path: str, *, spp: int | None = None, time_limit: float | None = None,
                noise_threshold: float | None = None, width: int | None = None, height: int | None = None,
                region: tuple[int, int, int, int] | None = None, camera: str | None = None, seed: int = 0,
                progress: RenderProgress | None = None) -> RenderResult:
    """Load the scene file ``path`` and :func:`render_scene` it, the files it names resolved
    against its folder (what ``vrtool render`` does before writing the images)."""
    from ..parse import load
    return render_scene(load(path), spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, width=width,
                        height=height, region=region, camera=camera, seed=seed,
                        base_dir=os.path.dirname(os.path.abspath(path)), progress=progress)


__all__ = ["DEFAULT_SPP", "RenderProgress", "RenderResult", "RenderSummary", "color_map", "compile_scene",
           "render_compiled", "render_file", "render_scene", "tune_malloc", "write_image", "write_outputs"]
