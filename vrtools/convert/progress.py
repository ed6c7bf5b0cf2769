"""Progress of one conversion as a single fraction, and a text bar that shows it on a terminal.

:class:`StageProgress` turns what each step reports (bytes of the input read, triangulation done,
geometry voxels written ``n`` of ``N``, the preview) into one overall fraction from 0 to 1 that
never goes back, for a ``callback(stage, fraction)``. The stages' shares of the bar are their
typical shares of the time of an OBJ -> .vrmesh conversion (``bench/convert.py``), so the bar
moves about evenly; they are estimates, not measurements of the running conversion.
:class:`ProgressBar` is such a callback drawing one line on a stream (stderr), redrawn at most ten
times a second, finished with a newline at 1.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

ProgressCallback = Callable[[str, float], None]
"""``callback(stage, fraction)``: the stage running ("read", "triangulate", "voxels", "preview",
"write", "done") and the overall fraction done, 0..1, non-decreasing, 1 exactly once at the end."""

# shares of the whole: per input, reading and triangulating; then writing the output
READ_SHARE, TRIANGULATE_SHARE, VOXEL_SHARE, PREVIEW_SHARE = 0.45, 0.07, 0.44, 0.04


class StageProgress:
    """Maps stage-local progress ``(done, total)`` onto the overall fraction for ``callback``.

    ``inputs`` is the number of files read (each gets an equal part of the reading and
    triangulating share). A fraction is passed on only when it grew (or the stage changed), so
    the callback sees a non-decreasing sequence that ends with exactly one 1.0 (:meth:`finish`)."""

    def __init__(self, callback: ProgressCallback | None, inputs: int = 1) -> None:
        self.callback = callback
        self.inputs = max(1, inputs)
        self.last = 0.0
        self.stage = ""
        self.done = False

    def _emit(self, stage: str, fraction: float) -> None:
        if self.callback is None or self.done:
            return
        fraction = min(max(fraction, self.last), 1.0 if stage == "done" else 0.999)
        if fraction > self.last or stage != self.stage:
            self.last, self.stage = fraction, stage
            self.callback(stage, fraction)

    def read(self, index: int, done: int, total: int) -> None:
        """Input ``index`` (0-based): ``done`` of ``total`` bytes read."""
        per = (READ_SHARE + TRIANGULATE_SHARE) / self.inputs
        self._emit("read", index * per + READ_SHARE / self.inputs * (done / total if total else 1.0))

    def triangulated(self, index: int) -> None:
        """Input ``index`` is triangulated."""
        self._emit("triangulate", (index + 1) * (READ_SHARE + TRIANGULATE_SHARE) / self.inputs)

    def write(self, stage: str, done: int, total: int) -> None:
        """The writer's report: ``stage`` "voxels" (geometry voxels written) or "preview"."""
        start = READ_SHARE + TRIANGULATE_SHARE
        part = done / total if total else 1.0
        if stage == "voxels":
            self._emit("voxels", start + VOXEL_SHARE * part)
        else:
            self._emit(stage, start + VOXEL_SHARE + PREVIEW_SHARE * part)

    def finish(self) -> None:
        """Everything is written: the one and only 1.0."""
        self._emit("done", 1.0)
        self.done = True


class ProgressBar:
    """A :data:`ProgressCallback` drawing ``label  stage  [#####.....]  42%`` on one line of
    ``stream`` (redrawn with a carriage return, at most every ``interval`` seconds; the final 1.0
    is always drawn and ends the line)."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30, interval: float = 0.1) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.interval = interval
        self.shown: float | None = None       # monotonic time of the last drawing (None: never drawn)
        self.open = False                     # a line is drawn and not ended yet

    def __call__(self, stage: str, fraction: float) -> None:
        now = time.monotonic()
        final = fraction >= 1.0
        if not final and self.shown is not None and now - self.shown < self.interval:
            return
        self.shown = now
        filled = int(round(self.width * fraction))
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label}  {stage:<11} [{bar}] {fraction * 100:3.0f}%")
        self.open = not final
        if final:
            self.stream.write("\n")
        self.stream.flush()

    def close(self) -> None:
        """End a line left unfinished (the conversion failed), so that what follows starts on
        its own line."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False
