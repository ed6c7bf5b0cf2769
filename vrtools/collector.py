"""Pausing Python's cyclic garbage collector around work that builds millions of objects."""

from __future__ import annotations

import gc
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def collector_paused() -> Iterator[None]:
    """Run the body with the cyclic garbage collector off (and restore its state after).

    Reading or linting a scene makes one or a few small objects per plugin and keeps them; the
    collector, triggered by every 700 new objects, walks the growing set of survivors again and
    again without finding anything to free (on 10^5 one-parameter plugins it was half of a lint's
    time). Reference counting still frees everything that is not in a cycle; the cycles a body
    drops are collected after it, by the collector's next ordinary run. Nests: an inner pause
    leaves the collector off for the outer one."""
    was_enabled = gc.isenabled()
    if was_enabled:
        gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
