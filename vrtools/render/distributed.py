"""Renders cut into tasks for vrtools' executor: the tiles of one image, or the frames of an animation.

A task is ``(handle, tile)`` or ``(handle, frame)``: the handle (``executor.shared(spec)``) brings the
:class:`RenderSpec` -- the scene file's absolute path and the render's options, a few hundred bytes --
to each worker once, and a worker process keeps the scene it compiled (or, for frames, parsed) in a
small module-level cache keyed by the spec's token, so that it compiles once however many of the
render's tasks it runs; the compiled scene keeps its tracer (``integrator.shared_tracer``), so the
worker builds the BVH once too (per tile, a million triangles cost ~1.2 s: 16 tiles of such a scene
took 20.0 s in one process before, 1.5 s since).

- :func:`render_tiles`: the image cut by :func:`split_tiles`, one :func:`~vrtools.render.render_tile`
  per task, put together by :func:`~vrtools.render.merge_tiles`: the same image, variance, spp map
  and AOVs as :func:`~vrtools.render.render_file` in one process at the same seed, bit for bit. A
  time limit is refused (each tile would stop at its own time). A failed tile fails the render
  (:class:`TileFailed`) and nothing is returned to write.
- :func:`render_frames`: each frame its own task at ``time=frame`` (V-Ray's ``interpolate`` times
  are frame numbers), its outputs written atomically by the worker under names made by
  :func:`frame_path`; results stream back in frame order as :class:`FrameResult`, a failed frame
  carrying its error while the others finish.

This module needs nothing of :mod:`vrtools.executor` but its interface (:class:`TaskRunner`): the
render layer does not import the executor, the CLI hands one in.
"""

from __future__ import annotations

import math
import os
import re
import threading
import uuid
from collections import OrderedDict
from dataclasses import dataclass, replace
from time import perf_counter
from typing import Any, Callable, Iterator, Sequence

from . import (RenderResult, RenderSummary, TileResult, merge_tiles, render_region, render_scene, render_tile,
               resolve_sampling)
from .codes import Warnings
from .compile import CompiledScene, compile_scene
from .output import write_outputs
from .sampling import command_line, refuse_endless, scene_sampling
from ..tasks import ProgressFn, TaskRunner

__all__ = ["CACHE_SIZE", "FrameResult", "RenderSpec", "TaskRunner", "TileFailed", "TileWork", "frame_path",
           "frame_task", "parse_frames", "render_frames", "render_tiles", "split_tiles", "tile_task"]

Box = tuple[int, int, int, int]


# ---------------------------------------------------------------------------------------- tiles

def split_tiles(box: Box, n: int) -> list[Box]:
    """``n`` tiles (x0, y0, x1, y1) covering the pixels of ``box`` exactly once, row-major (top row
    first, left to right), as near square and as equal in area as ``n`` allows: rows of
    ``n // rows`` or one more tiles, each row as tall as its share of the tiles. A pure function
    of its arguments. ValueError when ``box`` is empty or has fewer pixels than ``n``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"the number of tiles must be a whole number >= 1: got {n!r}")
    x0, y0, x1, y1 = (int(v) for v in box)
    w, h = x1 - x0, y1 - y0
    if w < 1 or h < 1:
        raise ValueError(f"cannot cut the empty region {tuple(box)} into tiles")
    if n > w * h:
        raise ValueError(f"cannot cut the {w}x{h} pixel region {(x0, y0, x1, y1)} into {n} tiles: at most "
                         f"{w * h} (one pixel each)")
    ideal = math.sqrt(n * h / w)           # rows for square tiles: (w / (n / rows)) == (h / rows)
    for rows in sorted(range(1, min(n, h) + 1), key=lambda r: (abs(math.log(r / ideal)), r)):
        tiles = _grid(x0, y0, w, h, n, rows)
        if all(tx1 > tx0 and ty1 > ty0 for tx0, ty0, tx1, ty1 in tiles):
            return tiles
    raise ValueError(f"cannot cut the {w}x{h} pixel region {(x0, y0, x1, y1)} into {n} non-empty tiles")


def _grid(x0: int, y0: int, w: int, h: int, n: int, rows: int) -> list[Box]:
    """``n`` tiles in ``rows`` rows (the first ``n % rows`` rows one tile more), row heights in
    proportion to their tiles; some may be empty when the region is too small for the layout."""
    base, extra = divmod(n, rows)
    out: list[Box] = []
    done = 0
    for r in range(rows):
        k = base + (r < extra)
        ty0, ty1 = y0 + done * h // n, y0 + (done + k) * h // n
        out += [(x0 + j * w // k, ty0, x0 + (j + 1) * w // k, ty1) for j in range(k)]
        done += k
    return out


@dataclass(frozen=True)
class RenderSpec:
    """Everything a worker needs to render its tasks, sent to each worker once: the scene file (an
    absolute path, so that a worker elsewhere finds it on a shared file system), the compile options,
    the stop conditions and seed, and for frames the output patterns (absolute) and file options.
    ``token`` names the render in the workers' caches; ``scene`` is the path as the user gave it
    (the summary and the EXR's metadata name it)."""

    path: str
    token: str
    scene: str
    camera: str | None = None
    width: int | None = None
    height: int | None = None
    rt_engine: bool = False
    time: float | None = None
    spp: int | None = None
    time_limit: float | None = None
    noise_threshold: float | None = None
    min_spp: int | None = None
    region: Box | None = None
    seed: int = 0
    outputs: tuple[str, ...] = ()
    half: bool = False
    timestamp: bool = False

    @classmethod
    def make(cls, path: str, **options: Any) -> RenderSpec:
        """A spec for the scene file ``path`` with a new token."""
        return cls(path=os.path.abspath(path), token=uuid.uuid4().hex, scene=str(path), **options)

    def compile(self, scene: Any = None) -> CompiledScene:
        """The scene compiled as the spec says (``scene``: already loaded from :attr:`path`)."""
        from ..parse import load
        return compile_scene(load(self.path) if scene is None else scene, camera=self.camera, width=self.width,
                             height=self.height, base_dir=os.path.dirname(self.path), rt_engine=self.rt_engine,
                             time=self.time)


#: Scenes (compiled for tiles, parsed for frames) a worker process keeps, most recent last.
CACHE_SIZE = 2
_CACHE: OrderedDict[tuple[str, str], Any] = OrderedDict()
_CACHE_LOCK = threading.Lock()       # a Dask worker may run tasks in threads: one compile per scene


def _cached(key: tuple[str, str], make: Callable[[], Any]) -> tuple[Any, bool]:
    """``(object, made_now)``: the cached object under ``key``, else ``make()`` kept (the least
    recently used beyond :data:`CACHE_SIZE` is dropped)."""
    with _CACHE_LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key], False
        obj = make()
        _CACHE[key] = obj
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
        return obj, True


def _seed_cache(key: tuple[str, str], obj: Any) -> None:
    """Put what this process already has in its cache (tasks run in this process then reuse it)."""
    with _CACHE_LOCK:
        _CACHE[key] = obj
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)


def _forget(key: tuple[str, str]) -> None:
    with _CACHE_LOCK:
        _CACHE.pop(key, None)


@dataclass
class TileWork:
    """What a tile task sends back: the tile's pixels, and whether its worker compiled the scene for
    it (False: the worker's cache had it)."""

    result: TileResult
    compiled: bool


def tile_task(item: tuple[RenderSpec, Box]) -> TileWork:
    """One tile of a tiled render, in a worker: the scene compiled once per worker process (cached
    by the spec's token), then :func:`~vrtools.render.render_tile` in this process."""
    spec, tile = item
    cs, compiled = _cached(("compiled", spec.token), spec.compile)
    return TileWork(render_tile(cs, tuple(tile), spec.seed, spp=spec.spp, time_limit=spec.time_limit,  # type: ignore[arg-type]
                                noise_threshold=spec.noise_threshold, min_spp=spec.min_spp), compiled)


class TileFailed(RuntimeError):
    """A tile of a tiled render failed (its task raised, or its worker died on every attempt): the
    render fails with it; ``tile`` is its pixels, ``error`` the task's error."""

    def __init__(self, message: str, tile: Box, error: Any) -> None:
        super().__init__(message)
        self.tile, self.error = tile, error


def render_tiles(path: str, executor: TaskRunner, tiles: int, *, spp: int | None = None,
                 time_limit: float | None = None, noise_threshold: float | None = None, min_spp: int | None = None,
                 width: int | None = None, height: int | None = None, region: Box | None = None,
                 camera: str | None = None, seed: int = 0, rt_engine: bool = False, time: float | None = None,
                 on_progress: ProgressFn | None = None) -> RenderResult:
    """Render the scene file ``path`` cut into ``tiles`` tiles (:func:`split_tiles` of the region),
    each a task on ``executor``: the :class:`~vrtools.render.RenderResult` of
    :func:`~vrtools.render.render_file` with the same options, bit for bit in its pixels. The scene is
    also compiled here, first: its errors and warnings come from here, before any task runs.

    ValueError for a bad tile count, and for a time limit (``time_limit`` or the scene's): tiles that
    each stop at their own time are not one render. :class:`TileFailed` when a tile fails (the rest
    is cancelled). ``on_progress(done, total)`` after each tile."""
    from ..parse import load
    spec = RenderSpec.make(path, camera=camera, width=width, height=height, rt_engine=rt_engine, time=time, spp=spp,
                           time_limit=time_limit, noise_threshold=noise_threshold, min_spp=min_spp, seed=seed)
    t0 = perf_counter()
    cs = spec.compile(load(spec.path))
    compile_s = perf_counter() - t0
    smp = resolve_sampling(cs, spp=spp, time_limit=time_limit, noise_threshold=noise_threshold, min_spp=min_spp)
    if smp.time_limit is not None:
        raise ValueError(f"a tiled render cannot stop at a time limit ({smp.source('time_limit')}): each tile would "
                         "stop at its own time, and the tiles would not make the image of one render; give --spp or "
                         "--noise-threshold (either replaces the scene's limits), or render without --tiles")
    box = render_region(cs, region)
    boxes = split_tiles(box, tiles)
    key = ("compiled", spec.token)
    _seed_cache(key, cs)                # tasks run in this process (one local job) use it as it is
    t1 = perf_counter()
    try:
        handle = executor.shared(spec)
        done = _collect_tiles(executor.map_tasks(tile_task, [(handle, b) for b in boxes], on_progress=on_progress),
                              boxes)
    finally:
        _forget(key)
    res = merge_tiles(cs, done, sampling=smp, seed=seed, region=box, time_s=perf_counter() - t1,
                      jobs=executor.slots)
    res.summary.compile_s = compile_s
    res.summary.scene = str(path)
    res.summary.tiles = len(boxes)
    res.summary.executor = executor.describe()
    return res


def _collect_tiles(results: Iterator[Any], boxes: list[Box]) -> list[TileResult]:
    """The tiles' results in order; :class:`TileFailed` at the first failed one (the generator is
    closed: the executor cancels what has not run)."""
    out: list[TileResult] = []
    try:
        for r in results:
            if r.error is not None:
                where = f" on {r.worker}" if r.worker else ""
                raise TileFailed(f"tile {r.index + 1} of {len(boxes)} (pixels {boxes[r.index]}) failed{where}: "
                                 f"{r.error}", boxes[r.index], r.error)
            out.append(r.value.result)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()
    return out


# --------------------------------------------------------------------------------------- frames

_FRAMES = re.compile(r"\s*(\d+)\s*(?:-\s*(\d+)\s*(?::\s*(\d+)\s*)?)?")


def parse_frames(text: str) -> list[int]:
    """The frames of ``A``, ``A-B`` (both included) or ``A-B:STEP`` (every STEP-th from A), as V-Ray's
    ``-frames`` writes them; ValueError naming the expected forms otherwise."""
    m = _FRAMES.fullmatch(text)
    if m is None:
        raise ValueError(f"'{text}' is not a frame range: expected A, A-B or A-B:STEP with whole numbers >= 0 "
                         "(e.g. 1-24 or 1-24:2)")
    first = int(m.group(1))
    last = int(m.group(2)) if m.group(2) is not None else first
    step = int(m.group(3)) if m.group(3) is not None else 1
    if last < first:
        raise ValueError(f"frame range '{text}': the last frame {last} is before the first {first}")
    if step < 1:
        raise ValueError(f"frame range '{text}': the step must be >= 1, not {step}")
    return list(range(first, last + 1, step))


_HASHES = re.compile(r"#+")


def frame_path(pattern: str, frame: int) -> str:
    """The output file of ``frame`` for the path ``pattern``: a run of ``#`` in its file name is the
    frame zero-padded to that many digits (``out.####.exr`` -> ``out.0001.exr``; the last run when
    there are several), otherwise ``.NNNN`` (4 digits) goes before the extension, as V-Ray names
    animation frames (``out.exr`` -> ``out.0001.exr``)."""
    folder, name = os.path.split(pattern)
    runs = list(_HASHES.finditer(name))
    if runs:
        run = runs[-1]
        name = f"{name[:run.start()]}{frame:0{run.end() - run.start()}d}{name[run.end():]}"
    else:
        stem, ext = os.path.splitext(name)
        name = f"{stem}.{frame:04d}{ext}"
    return os.path.join(folder, name)


def frame_task(item: tuple[RenderSpec, int]) -> RenderSummary:
    """One frame of an animation, in a worker: the scene parsed once per worker process (cached by
    the spec's token), compiled and rendered at ``time=frame`` in this process, its outputs written
    atomically (:func:`~vrtools.render.write_outputs`) under :func:`frame_path` names. Returns the
    summary (its ``outputs`` the files written)."""
    from ..parse import load
    spec, frame = item
    scene, _ = _cached(("scene", spec.token), lambda: load(spec.path))
    res = render_scene(scene, spp=spec.spp, time_limit=spec.time_limit, noise_threshold=spec.noise_threshold,
                       width=spec.width, height=spec.height, region=spec.region, camera=spec.camera, seed=spec.seed,
                       base_dir=os.path.dirname(spec.path), min_spp=spec.min_spp, rt_engine=spec.rt_engine,
                       time=float(frame))
    res.summary.scene = spec.scene
    write_outputs(res, [frame_path(p, frame) for p in spec.outputs], half=spec.half, timestamp=spec.timestamp)
    return res.summary


@dataclass
class FrameResult:
    """One frame of :func:`render_frames`: its number, its output files (as the caller named them),
    its summary when it rendered, and ``error`` ("Type: message") when it failed or a file it
    reported is not there; ``worker`` says where it ran."""

    frame: int
    outputs: list[str]
    summary: RenderSummary | None = None
    error: str | None = None
    worker: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def render_frames(path: str, executor: TaskRunner, frames: Sequence[int], outputs: Sequence[str], *,
                  spp: int | None = None, time_limit: float | None = None, noise_threshold: float | None = None,
                  min_spp: int | None = None, width: int | None = None, height: int | None = None,
                  region: Box | None = None, camera: str | None = None, seed: int = 0, rt_engine: bool = False,
                  half: bool = False, timestamp: bool = False,
                  on_progress: ProgressFn | None = None) -> Iterator[FrameResult]:
    """Render each of ``frames`` of the scene file ``path`` as its own task on ``executor``, at
    ``time=frame``, each writing ``outputs`` (patterns for :func:`frame_path`). Yields one
    :class:`FrameResult` per frame, in frame order, as they finish; a failed frame is reported and
    the others go on. Checks here, before any task: the scene parses, the stop conditions end
    (EndlessRender), there are frames and outputs (ValueError); consume the iterator inside the
    executor's ``with`` block."""
    from ..parse import load
    frames = [int(f) for f in frames]
    if not frames:
        raise ValueError("no frames to render")
    if any(f < 0 for f in frames):
        raise ValueError(f"frame numbers must be >= 0: got {min(frames)}")
    if not outputs:
        raise ValueError("no outputs: give the output file pattern(s) for the frames")
    scene = load(path)
    base = scene_sampling(scene, Warnings(float(frames[0])), rt_engine=rt_engine)
    refuse_endless(command_line(spp, time_limit, noise_threshold, min_spp, base=base) or base)
    spec = RenderSpec.make(path, camera=camera, width=width, height=height, rt_engine=rt_engine, spp=spp,
                           time_limit=time_limit, noise_threshold=noise_threshold, min_spp=min_spp,
                           region=None if region is None else tuple(region), seed=seed,  # type: ignore[arg-type]
                           outputs=tuple(os.path.abspath(p) for p in outputs), half=half, timestamp=timestamp)
    handle = executor.shared(spec)
    results = executor.map_tasks(frame_task, [(handle, f) for f in frames], on_progress=on_progress)
    return _stream_frames(results, spec, scene, frames, list(outputs))


def _stream_frames(results: Iterator[Any], spec: RenderSpec, scene: Any, frames: list[int],
                   outputs: list[str]) -> Iterator[FrameResult]:
    """:func:`render_frames`' results, each checked: every file the frame reports must exist here."""
    key = ("scene", spec.token)
    _seed_cache(key, scene)             # frames run in this process (one local job) reuse the parsed scene
    try:
        for r in results:
            frame = frames[r.index]
            shown = [frame_path(p, frame) for p in outputs]
            if r.error is not None:
                yield FrameResult(frame, shown, None, str(r.error), r.worker)
                continue
            summary: RenderSummary = r.value
            missing = [s for s, p in zip(shown, spec.outputs) if not os.path.isfile(frame_path(p, frame))]
            summary = replace(summary, outputs=shown)
            error = None
            if missing:
                error = (f"MissingOutput: {', '.join(missing)} not found here although the worker"
                         f"{' ' + r.worker if r.worker else ''} wrote it (is the output folder shared with the "
                         "workers?)")
            yield FrameResult(frame, shown, summary, error, r.worker)
    finally:
        _forget(key)
        close = getattr(results, "close", None)
        if close is not None:
            close()
