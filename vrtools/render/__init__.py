"""vrtools.render: a NumPy + embreex reference path tracer for validating .vrscene scenes.

``render_scene(scene, ...)`` (or ``render_file(path, ...)``) returns a :class:`RenderResult`: the
linear image, its variance, the spp map, the AOVs and a :class:`RenderSummary` (statistics, what
stopped the render, the warnings as :class:`~vrtools.diagnostics.Diagnostic` s with the codes of
:mod:`vrtools.render.codes`). Nothing here prints: ``write_outputs(result, paths)`` writes the
images, and progress goes to a callback (``vrtool render`` passes :func:`vrtools.progress.terminal_bar`).

The render loop works in rounds of passes whose ends are fixed by the sampling settings alone (1, 2,
4, ... then +25% a round; noise is judged at round ends), each round traced over the active pixels by
a runner: this process (``jobs=1``) or worker processes on every core (parallel.py). A sample's
random numbers depend on (seed, pixel, pass, dimension) only (sequence.py) and each pixel's sums
are added in pass order, so the image depends on the seed only: not on ``jobs``, timing, or how the
image is cut into tiles (:func:`render_tile` renders one tile alone, bit for bit as in the whole;
:func:`merge_tiles` puts them together; :mod:`vrtools.render.distributed` runs tiles and animation
frames on vrtools' executor). Animated values are read at one scene time (``time``, a frame number).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from time import perf_counter
from typing import Callable, Iterator, Sequence

import numpy as np

from ..diagnostics import Diagnostic
from ..parse import Scene
from .compile import CompiledScene, compile_scene
from .film import Film, NoiseFloor, pixel_slice
from .integrator import PassStats
from .parallel import AOV_CHANNELS, default_jobs, make_runner, new_aovs
from ..malloc import tune_malloc
from .output import color_map, write_image, write_outputs
from .codes import CLAMPED
from .safety import RenderTooLarge, check_render_memory, quiet_numpy, zero_nonfinite
from .sampling import DEFAULT_SPP, MIN_NOISE_SAMPLES, EndlessRender, Sampling, command_line, refuse_endless

RenderProgress = Callable[[str, float, str], None]
"""``progress(stage, fraction, detail)``: "compiling" at 0 (render_scene), then while rounds of
passes are traced and after each "sampling" (fraction 0..1, non-decreasing, below 1), and once at
the end "done" at 1.0: the call of a :class:`vrtools.progress.ProgressBar`."""

MIN_ADAPTIVE_SPP = MIN_NOISE_SAMPLES   # passes before the first noise check when the scene does not say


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
    stop_setting: str = ""      # the setting that stopped it: "--spp 16", "SettingsImageSampler s.dmc_threshold=0.01"
    sampling: str = ""          # the stop conditions followed and where they came from
    seed: int = 0
    region: tuple[int, int, int, int] | None = None   # (x0, y0, x1, y1) when not the whole image
    pixel_filter: str = "1-pixel box"
    scene: str = ""             # the scene file rendered (render_file), for the EXR's metadata
    jobs: int = 1               # processes that traced (the image does not depend on it)
    frame: float | None = None  # the scene time animated values were read at (None: their first keys)
    tiles: int = 0              # tiles the image was cut into (vrtools.render.distributed; 0: not tiled)
    executor: str = ""          # where the tiles or frames ran (Executor.describe), when not in this call

    def line(self) -> str:
        spp = f"{self.spp} spp" if self.mean_spp >= self.spp - 1e-9 else f"{self.mean_spp:.1f}/{self.spp} spp"
        out = f" -> {', '.join(self.outputs)}" if self.outputs else ""
        why = f"{self.stopped_by}: {self.stop_setting}" if self.stop_setting else self.stopped_by
        frame = f"frame {self.frame:g}, " if self.frame is not None else ""
        where = self.executor or f"{self.jobs} processes"
        tiles = f", {self.tiles} tiles {'' if where.startswith('in ') else 'on '}{where}" if self.tiles else ""
        return (f"render: {frame}{self.width}x{self.height}, {spp}, {self.time_s:.2f} s, {self.mrays_per_s:.2f} Mrays/s, "
                f"{self.nonfinite} NaN/Inf, {len(self.warnings)} warning{'s' if len(self.warnings) != 1 else ''}"
                f" (stopped by {why}){tiles}{out}")

    def to_dict(self) -> dict:
        """The summary as plain data (``vrtool render --output-format json``)."""
        d = {k: getattr(self, k) for k in ("width", "height", "spp", "mean_spp", "time_s", "compile_s", "rays",
                                           "mrays_per_s", "nonfinite", "stopped_by", "stop_setting", "sampling",
                                           "seed", "pixel_filter", "outputs", "scene", "jobs")}
        d["region"] = list(self.region) if self.region is not None else None
        d["mean"] = list(self.mean)
        if self.frame is not None:      # these three only when set: a plain render's JSON stays as it was
            d["frame"] = self.frame
        if self.tiles:
            d["tiles"] = self.tiles
        if self.executor:
            d["executor"] = self.executor
        d["warnings"] = [{"code": x.code, "name": x.name, "message": x.message, "pointer": x.pointer,
                          "line": x.loc.line if x.loc is not None else None} for x in self.warnings]
        return d

    __str__ = line


@dataclass
class RenderResult:
    image: np.ndarray           # (H, W, 3) float64 linear radiance
    variance: np.ndarray        # (H, W, 3) variance of each pixel's mean
    spp: np.ndarray             # (H, W) samples per pixel
    summary: RenderSummary
    compiled: CompiledScene
    aovs: dict[str, np.ndarray] = field(default_factory=dict)
    """albedo, normal, background (H, W, 3); depth (inf where nothing is hit), alpha (H, W, 1): see finish_aovs"""

    @property
    def warnings(self) -> list[Diagnostic]:
        """What the renderer approximated, ignored or could not read (``summary.warnings``)."""
        return self.summary.warnings


def round_ends(smp: Sampling) -> Iterator[int]:
    """The pass counts at which rounds end, a function of the sampling settings only (so the same
    for any split of the image). Nothing is judged before the first noise check, so the first round
    runs up to it in one go (all the passes when there is no noise threshold); with a time limit,
    which is checked at round ends, the rounds double from 1 up to 16 passes instead. After the
    first check each round adds a quarter more -- a converged pixel or the time limit is overshot
    by about 25% at most -- never past the maximum. Progress is reported within rounds
    (:meth:`vrtools.render.parallel.LocalRunner.run`), so one long round still shows it."""
    cap = smp.max_spp if smp.max_spp is not None else 1 << 40
    check = smp.check_at() if smp.adaptive else MIN_NOISE_SAMPLES if smp.time_limit is not None else cap
    done = 0
    while done < cap:
        if done >= check:
            nxt = done + max(1, done // 4)
        elif smp.time_limit is not None:
            nxt = min(2 * done if done else 1, check)
        else:
            nxt = check
        nxt = min(max(nxt, done + 1), cap)
        yield nxt
        done = nxt


def finish_aovs(sums: dict[str, np.ndarray], n: np.ndarray, w: int, h: int, scale: np.ndarray) -> dict[str, np.ndarray]:
    """Per-pixel AOVs from their sums over ``n`` samples: albedo and normal averaged over every
    sample (misses count as 0; the normal renormalised), alpha the covered fraction, depth the mean
    distance of the samples that hit something and inf where none did, background in the beauty's
    units (``scale``: exposure and vignetting). A pixel without samples is 0 (depth inf)."""
    count = np.maximum(n, 1)[:, None]
    out = {k: (sums[k] / count).reshape(h, w, -1) for k in ("albedo", "normal", "alpha")}
    hits = sums["hit"][:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(hits > 0, sums["depth"][:, 0] / np.where(hits > 0, hits, 1.0), np.inf)
    out["depth"] = depth.reshape(h, w, 1)
    out["background"] = (sums["background"] / count).reshape(h, w, 3) * scale
    nrm = out["normal"]
    length = np.linalg.norm(nrm, axis=2, keepdims=True)
    out["normal"] = np.where(length > 0, nrm / np.where(length > 0, length, 1), 0.0)
    return out


def resolve_sampling(cs: CompiledScene, *, spp: int | None = None, time_limit: float | None = None,
                     noise_threshold: float | None = None, min_spp: int | None = None) -> Sampling:
    """The stop conditions of a render: the caller's (any of ``spp``, ``time_limit``,
    ``noise_threshold`` replaces the scene's as a whole), else the scene's (``cs.sampling``).
    Raises :class:`EndlessRender` (a ValueError) when they never stop."""
    s = command_line(spp, time_limit, noise_threshold, min_spp, base=cs.sampling) or cs.sampling
    refuse_endless(s)
    return s


def render_compiled(cs: CompiledScene, *, spp: int | None = None, time_limit: float | None = None,
                    noise_threshold: float | None = None, region: tuple[int, int, int, int] | None = None,
                    seed: int = 0, progress: RenderProgress | None = None,
                    max_depth: int = 64, min_spp: int | None = None, jobs: int = 1,
                    low_discrepancy: bool = True) -> RenderResult:
    """Render a compiled scene. With none of ``spp``, ``time_limit`` (seconds) and
    ``noise_threshold`` the scene's own sampling settings decide (``cs.sampling``: min/max samples,
    noise threshold, time limit; see sampling.py); any of them replaces those. ``region`` (x0, y0,
    x1, y1) limits the pixels traced (default: SettingsOutput's region). ``jobs`` worker processes
    trace (1: this process). The image depends on ``seed`` only. Every layer is checked: values
    that are not finite are zeroed, counted in ``summary.nonfinite`` and warned about (``VRR07``)."""
    check_render_memory(cs.width, cs.height)
    with quiet_numpy():
        return _render(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, region=region, seed=seed,
                       progress=progress, max_depth=max_depth, min_spp=min_spp, jobs=jobs, ld=low_discrepancy)


def render_region(cs: CompiledScene, region: tuple[int, int, int, int] | None = None) -> tuple[int, int, int, int]:
    """The pixels a render traces, (x0, y0, x1, y1): ``region`` (default: SettingsOutput's, else the
    whole image) clipped to the image; ValueError when nothing is left."""
    w, h = cs.width, cs.height
    region = region if region is not None else cs.region
    x0, y0, x1, y1 = region if region is not None else (0, 0, w, h)
    x0, x1 = max(0, min(x0, w)), max(0, min(x1, w))
    y0, y1 = max(0, min(y0, h)), max(0, min(y1, h))
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"empty region {region} for a {w}x{h} image")
    return x0, y0, x1, y1


@dataclass
class TileResult:
    """One tile's pixels (rows y0..y1, columns x0..x1 of the image), as :func:`render_tile` returns
    them: the same values the whole image's render has there, bit for bit."""
    tile: tuple[int, int, int, int]
    image: np.ndarray           # (th, tw, 3), like RenderResult.image
    variance: np.ndarray        # (th, tw, 3)
    spp: np.ndarray             # (th, tw)
    aovs: dict[str, np.ndarray]
    passes: int
    stopped_by: str
    paths: int
    rays: int
    nonfinite: int
    layers_nonfinite: dict[str, int] = field(default_factory=dict)
    """Of ``nonfinite``, the values of each layer (beauty, variance, an AOV) zeroed at the end."""


def _sample(cs: CompiledScene, smp: Sampling, box: tuple[int, int, int, int], seed: int, runner: object,
            guard: NoiseFloor | None, progress: RenderProgress | None,
            t_start: float) -> tuple[Film, dict[str, np.ndarray], int, str, PassStats]:
    """The render loop over the pixels of ``box``: rounds (round_ends) of passes over the active
    pixels, the noise judged at round ends by ``guard`` (given with a noise threshold; its halo is
    traced for the passes before the first check). Returns the region's film and AOV sums, the
    passes done, what stopped it and the statistics."""
    x0, y0, x1, y1 = box
    w = cs.width
    yy, xx = np.mgrid[y0:y1, x0:x1]
    gid = (yy * w + xx).reshape(-1)                      # global pixel ids, increasing
    film = Film(x1 - x0, y1 - y0)
    aov_sum = new_aovs(gid.size)
    active = np.arange(gid.size)
    stats = PassStats()
    threshold, limit = smp.noise_threshold, smp.time_limit
    check_at = smp.check_at()
    stopped, passes = "spp", 0

    def report(done: float) -> None:
        """Progress at ``done`` passes (fractional within a round)."""
        if progress is not None:
            progress("sampling", *_progress(done, smp.max_spp, limit, threshold, perf_counter() - t_start,
                                            int(active.size), gid.size, runner.rays))   # type: ignore[attr-defined]
    for end in round_ends(smp):
        k = end - passes
        within = None if progress is None else (lambda f, p0=passes, k=k: report(p0 + f * k))
        data, st = runner.run(gid[active], passes, k, within)   # type: ignore[attr-defined]
        at = pixel_slice(active)
        film.add_round(at, data, k)
        col = 6
        for key, c in AOV_CHANNELS.items():
            aov_sum[key][at] += data[:, col:col + c]
            col += c
        stats.paths += st.paths
        stats.nonfinite += st.nonfinite
        if guard is not None and guard.halo.size and passes < check_at:
            halo, _ = runner.run(guard.halo, passes, k)   # type: ignore[attr-defined]
            guard.ring.add_round(slice(None), halo, k)
        passes = end
        elapsed = perf_counter() - t_start
        if guard is not None and passes >= check_at:
            if guard.floor is None:
                guard.settle(film, passes)
            active = active[guard.noise(film, active) >= threshold]
            if not active.size:
                stopped = "noise"
                break
        report(passes)
        if limit is not None and elapsed >= limit:
            stopped = "time"
            break
    return film, aov_sum, passes, stopped, stats


def _runner(cs: CompiledScene, smp: Sampling, n_pixels: int, jobs: int, seed: int, max_depth: int, ld: bool) -> object:
    expected = float(n_pixels) * (smp.max_spp if smp.max_spp is not None else 1 << 20)
    return make_runner(cs, jobs=jobs, max_depth=max_depth, seed=seed, n_pixels=n_pixels, expected_samples=expected,
                       low_discrepancy=ld)


def render_tile(cs: CompiledScene, tile: tuple[int, int, int, int], seed: int = 0, *, spp: int | None = None,
                time_limit: float | None = None, noise_threshold: float | None = None, min_spp: int | None = None,
                max_depth: int = 64, jobs: int = 1) -> TileResult:
    """One tile (x0, y0, x1, y1) of the image, rendered alone: a pure function of (scene, tile, seed)
    and the stop conditions (the scene's unless given, as :func:`render_compiled`). Its pixels are
    bit for bit those of the whole image's render at the same seed (unless a time limit stops it),
    so tiles can be rendered anywhere (``vrtools.executor``) and put together."""
    smp = resolve_sampling(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, min_spp=min_spp)
    with quiet_numpy():
        tile_result, _ = _trace_tile(cs, smp, render_region(cs, tile), seed, jobs=jobs, max_depth=max_depth, ld=True,
                                     progress=None, t_start=perf_counter())
    return tile_result


def _trace_tile(cs: CompiledScene, smp: Sampling, box: tuple[int, int, int, int], seed: int, *, jobs: int,
                max_depth: int, ld: bool, progress: RenderProgress | None,
                t_start: float) -> tuple[TileResult, int]:
    """The pixels of ``box`` traced (the render loop, :func:`_sample`) and finished as a
    :class:`TileResult` (exposure and vignetting applied, values that are not finite zeroed and
    counted), and the number of processes that traced them."""
    x0, y0, x1, y1 = box
    guard = NoiseFloor(box, cs.width, cs.height) if smp.noise_threshold is not None else None
    halo = guard.halo.size if guard is not None else 0     # the runner traces the guard's halo too
    runner = _runner(cs, smp, (x1 - x0) * (y1 - y0) + halo, jobs, seed, max_depth, ld)
    try:
        film, aov_sum, passes, stopped, stats = _sample(cs, smp, box, seed, runner, guard, progress, t_start)
    finally:
        runner.close()   # type: ignore[attr-defined]
    th, tw = y1 - y0, x1 - x0
    scale = (cs.exposure * cs.camera.pixel_weight()[..., None])[y0:y1, x0:x1]   # physical exposure, vignetting
    img = film.mean() * scale
    var = film.variance() * scale * scale
    aovs = finish_aovs(aov_sum, film.n, tw, th, scale)
    bad = zero_nonfinite({"beauty": img, "variance": var, **aovs},
                         allow_inf={"depth": aovs["alpha"] >= 0})      # depth: inf means nothing hit
    tile = TileResult(box, img, var, film.n.reshape(th, tw), aovs, passes, stopped, stats.paths,
                      runner.rays, stats.nonfinite + sum(bad.values()), bad)   # type: ignore[attr-defined]
    return tile, getattr(runner, "jobs", 1)


def _clamped_warning(counts: dict[str, int]) -> Diagnostic:
    """The VRR07 warning of the values of the image's layers that were not finite and were zeroed."""
    return Diagnostic(CLAMPED.code, CLAMPED.name, CLAMPED.severity, "image: " + ", ".join(
        f"{n} value(s) of {k}" for k, n in counts.items()) + " were not finite (overflow of a very bright "
        "source?); set to 0", None, None)


def _summary(cs: CompiledScene, smp: Sampling, box: tuple[int, int, int, int], img: np.ndarray, *, passes: int,
             stopped: str, mean_spp: float, rays: int, nonfinite: int, elapsed: float, seed: int,
             jobs: int) -> RenderSummary:
    """The summary of a render of ``box`` whose image (non-finite values already zeroed) is ``img``."""
    w, h = cs.width, cs.height
    x0, y0, x1, y1 = box
    key = {"spp": "max_spp", "noise": "noise_threshold", "time": "time_limit"}[stopped]
    return RenderSummary(
        width=w, height=h, spp=passes, mean_spp=mean_spp,
        time_s=elapsed, compile_s=0.0, rays=rays, mrays_per_s=rays / max(elapsed, 1e-9) / 1e6,
        nonfinite=nonfinite, stopped_by=stopped, warnings=list(cs.warnings.diagnostics),
        mean=tuple(float(x) for x in img[y0:y1, x0:x1].reshape(-1, 3).mean(axis=0)),  # type: ignore[arg-type]
        stop_setting=smp.source(key), sampling=smp.describe(), seed=seed,
        region=box if box != (0, 0, w, h) else None,
        pixel_filter=cs.pixel_filter.name if cs.pixel_filter is not None else "1-pixel box",
        jobs=jobs, frame=cs.time)


def merge_tiles(cs: CompiledScene, tiles: Sequence[TileResult], *, sampling: Sampling, seed: int = 0,
                region: tuple[int, int, int, int] | None = None, time_s: float = 0.0, jobs: int = 1) -> RenderResult:
    """The tiles of one render put together (:func:`render_tile` of ``cs``, all at ``seed`` and with the
    stop conditions ``sampling``, as :func:`resolve_sampling` gives them): the :class:`RenderResult`
    that :func:`render_compiled` returns for ``region``, bit for bit in its image, variance, spp map
    and AOVs. Its summary adds up the tiles' rays and non-finite values; its passes are the most any
    tile took, and it stopped by noise only when every tile did. ``time_s`` is the wall time to
    report and ``jobs`` the processes that traced. ValueError unless the tiles cover the region
    exactly once."""
    w, h = cs.width, cs.height
    x0, y0, x1, y1 = box = render_region(cs, region)
    cover = np.zeros((h, w), np.int32)
    for t in tiles:
        tx0, ty0, tx1, ty1 = t.tile
        cover[ty0:ty1, tx0:tx1] += 1
    inside = np.zeros((h, w), bool)
    inside[y0:y1, x0:x1] = True
    if not tiles or (cover[inside] != 1).any() or (cover[~inside] != 0).any():
        raise ValueError(f"the {len(tiles)} tiles do not cover the region {box} exactly once")
    img, variance = np.zeros((h, w, 3)), np.zeros((h, w, 3))
    n_map = np.zeros((h, w), np.int64)
    aovs = {k: np.full((h, w, a.shape[2]), np.inf if k == "depth" else 0.0) for k, a in tiles[0].aovs.items()}
    order = ["beauty", "variance", *aovs]
    counts = dict.fromkeys(order, 0)
    for t in tiles:
        tx0, ty0, tx1, ty1 = t.tile
        img[ty0:ty1, tx0:tx1] = t.image
        variance[ty0:ty1, tx0:tx1] = t.variance
        n_map[ty0:ty1, tx0:tx1] = t.spp
        for k, a in t.aovs.items():
            aovs[k][ty0:ty1, tx0:tx1] = a
        for k, n in t.layers_nonfinite.items():
            counts[k] = counts.get(k, 0) + n
    counts = {k: n for k, n in counts.items() if n}
    stops = {t.stopped_by for t in tiles}
    stopped = "noise" if stops == {"noise"} else "time" if "time" in stops else "spp"
    summary = _summary(cs, sampling, box, img, passes=max(t.passes for t in tiles), stopped=stopped,
                       mean_spp=float(n_map[y0:y1, x0:x1].mean()), rays=sum(t.rays for t in tiles),
                       nonfinite=sum(t.nonfinite for t in tiles), elapsed=time_s, seed=seed, jobs=jobs)
    if counts:
        summary.warnings.append(_clamped_warning(counts))
    return RenderResult(img, variance, n_map, summary, cs, aovs)


def _render(cs: CompiledScene, *, spp: int | None, time_limit: float | None, noise_threshold: float | None,
            region: tuple[int, int, int, int] | None, seed: int, progress: RenderProgress | None, max_depth: int,
            min_spp: int | None, jobs: int, ld: bool) -> RenderResult:
    """The whole region as one tile, put in the image as :func:`merge_tiles` puts any tiling."""
    t_start = perf_counter()
    smp = resolve_sampling(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, min_spp=min_spp)
    box = render_region(cs, region)
    tile, traced_by = _trace_tile(cs, smp, box, seed, jobs=jobs, max_depth=max_depth, ld=ld, progress=progress,
                                  t_start=t_start)
    elapsed = perf_counter() - t_start      # the render loop's time, as before the image is put together
    res = merge_tiles(cs, [tile], sampling=smp, seed=seed, region=box, time_s=elapsed, jobs=traced_by)
    if progress is not None:
        progress("done", 1.0, f"{tile.passes} spp, {res.summary.mrays_per_s:.2f} Mrays/s")
    return res


def _progress(passes: float, spp: int | None, time_limit: float | None, noise_threshold: float | None,
              elapsed: float, active: int, region_px: int, rays: int) -> tuple[float, str]:
    """(fraction done, detail) at ``passes`` (fractional within a round): the furthest of the
    passes against ``spp``, the time against ``time_limit`` and the converged pixels against the
    region (each one non-decreasing), short of 1 (only the end is 1); the detail says passes,
    active pixels, speed and time left."""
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
    detail = f"{passes:.0f} spp, {active} px active, {rays / max(elapsed, 1e-9) / 1e6:.2f} Mrays/s{rem}"
    return min(max(fractions, default=0.0), 0.999), detail


def render_scene(scene: Scene, *, spp: int | None = None, time_limit: float | None = None,
                 noise_threshold: float | None = None, width: int | None = None, height: int | None = None,
                 region: tuple[int, int, int, int] | None = None, camera: str | None = None, seed: int = 0,
                 base_dir: str = ".", progress: RenderProgress | None = None, min_spp: int | None = None,
                 rt_engine: bool = False, jobs: int = 1, time: float | None = None) -> RenderResult:
    """Compile ``scene`` (files it names resolve against ``base_dir``) and render it once; see
    :func:`render_compiled`. ``width`` alone keeps SettingsOutput's aspect ratio; ``rt_engine``
    follows SettingsRTEngine's stop conditions instead of SettingsImageSampler's; ``time`` is the
    frame animated values are read at (:func:`compile_scene`; None: their first keys)."""
    t0 = perf_counter()
    if progress is not None:
        progress("compiling", 0.0, "")
    cs = compile_scene(scene, camera=camera, width=width, height=height, base_dir=base_dir, rt_engine=rt_engine,
                       time=time)
    t_compile = perf_counter() - t0
    res = render_compiled(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold,
                          region=region, seed=seed, progress=progress, min_spp=min_spp, jobs=jobs)
    res.summary.compile_s = t_compile
    return res


def render_file(path: str, *, spp: int | None = None, time_limit: float | None = None,
                noise_threshold: float | None = None, width: int | None = None, height: int | None = None,
                region: tuple[int, int, int, int] | None = None, camera: str | None = None, seed: int = 0,
                progress: RenderProgress | None = None, min_spp: int | None = None,
                rt_engine: bool = False, jobs: int = 1, time: float | None = None) -> RenderResult:
    """Load the scene file ``path`` and :func:`render_scene` it (at the frame ``time``), the files it
    names resolved against its folder (what ``vrtool render`` does before writing the images)."""
    from ..parse import load
    res = render_scene(load(path), spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, width=width,
                       height=height, region=region, camera=camera, seed=seed,
                       base_dir=os.path.dirname(os.path.abspath(path)), progress=progress, min_spp=min_spp,
                       rt_engine=rt_engine, jobs=jobs, time=time)
    res.summary.scene = str(path)
    return res


__all__ = ["DEFAULT_SPP", "EndlessRender", "RenderProgress", "RenderTooLarge", "RenderResult", "RenderSummary", "Sampling",
           "TileResult", "color_map", "compile_scene", "default_jobs", "merge_tiles", "render_compiled", "render_file",
           "render_region", "render_scene", "render_tile", "resolve_sampling", "round_ends", "tune_malloc", "write_image",
           "write_outputs"]
