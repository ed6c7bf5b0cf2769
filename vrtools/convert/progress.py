"""Progress of one conversion as a single fraction, for the progress display of
:mod:`vrtools.progress`.

:class:`StageProgress` turns what each step reports (bytes of the input read, triangulation done,
geometry voxels written ``n`` of ``N``, the preview) into one overall fraction from 0 to 1 that
never goes back, for a ``callback(stage, fraction)`` such as :func:`vrtools.progress.terminal_bar`'s
bar. The stages' shares of the bar are their typical shares of the time of an OBJ -> .vrmesh
conversion (``bench/convert.py``), so the bar moves about evenly; they are estimates, not
measurements of the running conversion.
"""

from __future__ import annotations

from ..progress import ProgressCallback

__all__ = ["PREVIEW_SHARE", "READ_SHARE", "TRIANGULATE_SHARE", "VOXEL_SHARE", "ProgressCallback", "StageProgress"]

# shares of the whole: per input, reading and triangulating; then writing the output
READ_SHARE, TRIANGULATE_SHARE, VOXEL_SHARE, PREVIEW_SHARE = 0.45, 0.07, 0.44, 0.04


class StageProgress:
    """Maps stage-local progress ``(done, total)`` onto the overall fraction for ``callback``.

    ``inputs`` is the number of files read (each gets an equal part of the reading and
    triangulating share). A fraction is passed on only when it grew (or the stage changed), so
    the callback sees a non-decreasing sequence that ends with exactly one 1.0 (:meth:`finish`).
    The stages, in order: "read", "triangulate", "voxels" and "preview" (a .vrmesh) or "write"
    (other outputs), "done"."""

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
