"""The one progress display of vrtools: a text bar on a terminal, nothing anywhere else.

Long work (a big conversion, a render, a batch) reports ``(stage, fraction)`` -- and optionally a
short detail such as "16 spp, 2.5 Mrays/s" -- to a callback. :func:`terminal_bar` gives the
callback that draws it on stderr when stderr is a terminal, and None otherwise (CI logs, pipes,
``--quiet``), so that no carriage return ever reaches a log file.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

ProgressCallback = Callable[[str, float], None]
"""``callback(stage, fraction)``: the stage running and the overall fraction done, 0..1,
non-decreasing, 1 exactly once at the end."""


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is an interactive terminal (a closed or odd stream is not)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class ProgressBar:
    """A :data:`ProgressCallback` drawing ``label  stage  [#####.....]  42%  detail`` on one line
    of ``stream`` (redrawn with a carriage return, at most every ``interval`` seconds; the final
    1.0 is always drawn and ends the line). Use :func:`terminal_bar` to get one only on a terminal."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30, interval: float = 0.1) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.interval = interval
        self.shown: float | None = None       # monotonic time of the last drawing (None: never drawn)
        self.open = False                     # a line is drawn and not ended yet

    def __call__(self, stage: str, fraction: float, detail: str = "") -> None:
        now = time.monotonic()
        final = fraction >= 1.0
        if not final and self.shown is not None and now - self.shown < self.interval:
            return
        self.shown = now
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(self.width * fraction))
        bar = "#" * filled + "." * (self.width - filled)
        tail = f"  {detail}" if detail else ""
        self.stream.write(f"\r{self.label}  {stage:<11} [{bar}] {fraction * 100:3.0f}%{tail}")
        self.open = not final
        if final:
            self.stream.write("\n")
        self.stream.flush()

    def clear(self) -> None:
        """Wipe an unfinished line (so that other output can be printed in its place); the next
        report draws it again at once."""
        if self.open:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self.open, self.shown = False, None

    def close(self) -> None:
        """End a line left unfinished (the work failed or stopped early), so that what follows
        starts on its own line."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False


def terminal_bar(label: str, stream: TextIO | None = None, *, quiet: bool = False,
                 interval: float = 0.1) -> ProgressBar | None:
    """A :class:`ProgressBar` on ``stream`` (stderr) when it is a terminal and not ``quiet``;
    otherwise None: nothing is drawn into logs or pipes."""
    stream = stream if stream is not None else sys.stderr
    if quiet or not is_terminal(stream):
        return None
    return ProgressBar(label, stream, interval=interval)
