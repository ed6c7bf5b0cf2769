"""Guards for careless and hostile input: the memory a render needs, checked before anything is
allocated; NumPy's floating-point warnings kept off stderr (every result is checked explicitly
instead); non-finite or overflowing layers zeroed and counted; non-finite transforms found before
they are replaced."""

from __future__ import annotations

import os
import warnings
from contextlib import contextmanager
from typing import Any, Iterator

import numpy as np

from ..parse import Transform

BYTES_PER_PIXEL = 700
"""Peak bytes a render holds per image pixel: the film (sums, squares, counts: 56), the AOV sums
(96), the finished image, variance and layers (~150), what write_outputs stacks for an EXR
(float64 layers, their float32 copy: ~170), and with worker processes the shared buffers of a
round's pixels and sums (158), with headroom (measured with tracemalloc in one process: 482 B/px at
1024 x 1024 including the chunks in flight; tests/render/test_robust_input.py checks the estimate
against the measured peak)."""

MEMORY_FRACTION = 0.8
"""The share of the machine's available memory one render may plan to use."""


class RenderTooLarge(ValueError):
    """The image would need more memory than the machine has."""


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (MemAvailable on Linux; None when unknown).
    ``VRTOOL_MAX_RENDER_BYTES`` overrides it (a number of bytes)."""
    env = os.environ.get("VRTOOL_MAX_RENDER_BYTES")
    if env:
        try:
            return int(float(env))
        except (ValueError, OverflowError):
            pass
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


FIXED_BYTES = 256 << 20
"""Peak bytes that do not grow with the image: the chunks of samples in flight (CHUNK samples per
thread with their per-sample layers), the ray batches."""


def render_bytes(width: int, height: int) -> int:
    """The estimated peak memory of rendering and writing a width x height image."""
    return int(width) * int(height) * BYTES_PER_PIXEL + FIXED_BYTES


def _gib(n: float) -> str:
    return f"{n / 2 ** 30:.1f} GiB"


def check_render_memory(width: int, height: int, available: int | None = None) -> None:
    """Raise :class:`RenderTooLarge` (exit 2 in the CLI) before allocating a render whose estimated
    peak exceeds MEMORY_FRACTION of the available memory, with the estimate in the message."""
    need = render_bytes(width, height)
    have = available_memory() if available is None else available
    if have is None:
        return
    if need > MEMORY_FRACTION * have:
        raise RenderTooLarge(f"a {width}x{height} render needs about {_gib(need)} of memory (about "
                             f"{BYTES_PER_PIXEL} bytes per pixel for the film, the layers and the written image); "
                             f"{_gib(have)} is available: render a smaller --width/--height "
                             "(VRTOOL_MAX_RENDER_BYTES raises the limit)")


@contextmanager
def quiet_numpy() -> Iterator[None]:
    """No NumPy floating-point warnings (overflow, invalid, divide) on stderr: the renderer checks its
    results for non-finite values itself and reports them as diagnostics. NumPy's error state is
    per thread: the render threads enter this too."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def written_transform_is_finite(view: Any, name: str = "transform") -> bool:
    """False when the plugin writes ``name`` as a Transform with a non-finite entry (a getter
    would replace it by the identity; an object or light placed there is skipped instead)."""
    val = view.stored(name)
    if isinstance(val, Transform):
        return bool(np.isfinite(val.to_4x4()).all())
    return True


def zero_nonfinite(layers: dict[str, np.ndarray], allow_inf: dict[str, np.ndarray] | None = None
                   ) -> dict[str, int]:
    """Set every NaN and infinity of the layers to 0, in place, and count them per layer;
    ``allow_inf`` maps a layer to a mask where +inf is meant (depth where nothing was hit)."""
    counts = {}
    for name, a in layers.items():
        bad = ~np.isfinite(a)
        if allow_inf and name in allow_inf:
            bad &= ~(np.isposinf(a) & allow_inf[name])
        n = int(bad.sum())
        if n:
            a[bad] = 0.0
            counts[name] = n
    return counts


__all__ = ["BYTES_PER_PIXEL", "FIXED_BYTES", "RenderTooLarge", "available_memory", "check_render_memory", "quiet_numpy",
           "render_bytes", "written_transform_is_finite", "zero_nonfinite"]
