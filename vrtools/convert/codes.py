"""Convert's note codes, defined once, and :class:`Notes`, the one collector that readers and the
pipeline write their notes to as :class:`~vrtools.diagnostics.Diagnostic` s.

A note says what a conversion did that the user did not spell out: data it left out or filled in,
what it assumed, what an option did. ``vrtool convert`` prints each message after ``note:``. The
``loc`` of a note about an input is that file (line 0 when the note is about the file as a
whole, else the line it names); a note about the processing or the output has no ``loc``. Codes
are never reused (a retired one stays retired):

- ``VRC01 skipped-geometry``: geometry the reader does not convert is left out (primitives other
  than closed polygons, points, lines, free-form statements, unexpanded instances and instancers,
  objects of other kinds, meshes without points or faces, Nodes without a GeomStaticMesh).
- ``VRC02 skipped-data``: data the reader does not carry is left out (attributes, properties,
  primvars, arbitrary geometry parameters, other elements, unknown statements, velocities that
  do not match the points).
- ``VRC03 dropped-faces``: faces with fewer than 3 corners, or degenerate ones, are dropped.
- ``VRC04 filled-in``: what the file gives some elements and not others is filled in (white for
  vertices without a colour, UV (0, 0), a face's flat normal).
- ``VRC05 unused-data``: data no face uses is not written (texture coordinates, normals).
- ``VRC06 simplified``: a feature is read in a simpler form (a glTF extension not applied, a skin's
  bind pose, morph targets' base shape, a subdivision surface's control cage, overlapping face sets).
- ``VRC07 assumed``: the reader assumed what the file does not say (a frame rate for velocities,
  which PLY face list holds the vertex indices).
- ``VRC08 hidden-skipped``: what a render would not show is left out (invisible objects and
  Nodes, USD prims of another purpose).
- ``VRC09 material-library``: an OBJ's material library is missing or unreadable; its materials
  keep their names only.
- ``VRC10 processed``: what an option or a unit conversion did to the mesh (units scaled, up axis
  rotated, vertices welded, normals smoothed, duplicates dropped, a UV channel unwrapped,
  velocities per second made per frame).
- ``VRC11 option-without-effect``: an option found nothing to act on.
- ``VRC12 no-uvs``: the mesh has no UV channel (``--unwrap`` makes one).
- ``VRC13 frames``: which frames and inputs make the output (key times of a .vrscene, merged
  inputs, frames appended to an existing .vrmesh).
- ``VRC14 first-frame-only``: the output format holds one frame; the others are not written.
- ``VRC15 repaired``: dirty input with one obvious repair was repaired (an attribute whose indices
  are out of range dropped, faces with fewer than 3 corners dropped, non-finite colours, UVs or
  velocities set to 0, non-finite normals dropped, values beyond a PLY header's properties
  ignored). Each note names the file, the first line (where there is one) and the count.
  ``--strict`` (``Notes(strict=True)``) makes every repair a :class:`MeshError` instead: nothing
  is written. What has no honest repair (non-finite positions a face uses, vertex indices past
  the vertex count, a truncated binary file) is an error in both modes.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

from ..diagnostics import Diagnostic, Severity, SourceLoc
from ..schema.checker import Code

SKIPPED_GEOMETRY = Code("VRC01", "skipped-geometry", Severity.WARNING)
SKIPPED_DATA = Code("VRC02", "skipped-data", Severity.WARNING)
DROPPED_FACES = Code("VRC03", "dropped-faces", Severity.WARNING)
FILLED_IN = Code("VRC04", "filled-in", Severity.WARNING)
UNUSED_DATA = Code("VRC05", "unused-data", Severity.INFO)
SIMPLIFIED = Code("VRC06", "simplified", Severity.WARNING)
ASSUMED = Code("VRC07", "assumed", Severity.WARNING)
HIDDEN_SKIPPED = Code("VRC08", "hidden-skipped", Severity.INFO)
MATERIAL_LIBRARY = Code("VRC09", "material-library", Severity.WARNING)
PROCESSED = Code("VRC10", "processed", Severity.INFO)
OPTION_WITHOUT_EFFECT = Code("VRC11", "option-without-effect", Severity.WARNING)
NO_UVS = Code("VRC12", "no-uvs", Severity.INFO)
FRAMES = Code("VRC13", "frames", Severity.INFO)
FIRST_FRAME_ONLY = Code("VRC14", "first-frame-only", Severity.WARNING)
REPAIRED = Code("VRC15", "repaired", Severity.WARNING)
CODES = [SKIPPED_GEOMETRY, SKIPPED_DATA, DROPPED_FACES, FILLED_IN, UNUSED_DATA, SIMPLIFIED, ASSUMED, HIDDEN_SKIPPED,
         MATERIAL_LIBRARY, PROCESSED, OPTION_WITHOUT_EFFECT, NO_UVS, FRAMES, FIRST_FRAME_ONLY, REPAIRED]

__all__ = ["ASSUMED", "CODES", "DROPPED_FACES", "FILLED_IN", "FIRST_FRAME_ONLY", "FRAMES", "HIDDEN_SKIPPED",
           "MATERIAL_LIBRARY", "NO_UVS", "OPTION_WITHOUT_EFFECT", "PROCESSED", "REPAIRED", "SIMPLIFIED",
           "SKIPPED_DATA", "SKIPPED_GEOMETRY", "UNUSED_DATA", "Notes", "file_loc"]


def file_loc(path: str | None, line: int | None = None) -> SourceLoc | None:
    """Where a note about an input points: the file at ``line``, or line 0 for the whole file."""
    if path is None:
        return None
    return SourceLoc(path, line, 1) if line else SourceLoc(path, 0, 0)


class Notes:
    """Notes in the order they were made, as Diagnostics.

    One collector goes down a conversion; a reader makes its own for the file it reads with
    ``Notes(into=notes, path=file, log=log)``: its notes point at that file, are logged (INFO,
    ``file: message``) and also go to ``into``. With ``once`` a message already noted here is not
    noted again (a reader that reads every frame notes a thing once per file).

    Repairs (:meth:`repair`, code VRC15) are counted in ``repairs``; with ``strict`` (here or on
    any collector it passes notes ``into``) a repair raises :class:`MeshError` naming the file and
    line instead, so that nothing is written."""

    def __init__(self, into: Notes | None = None, *, path: str | None = None,
                 log: logging.Logger | None = None, once: bool = False, strict: bool = False) -> None:
        self.diagnostics: list[Diagnostic] = []
        self.into, self.path, self.log, self.once = into, path, log, once
        self._strict = strict
        self.repairs = 0
        self._seen: set[str] = set()

    @property
    def strict(self) -> bool:
        """Whether a repair is an error here (this collector's flag, or the one it reports to)."""
        return self._strict or (self.into is not None and self.into.strict)

    def repair(self, problem: str, action: str, line: int | None = None, *, loc: SourceLoc | None = None) -> None:
        """Note a repair of dirty input (VRC15), ``"<problem>: <action>"``, at ``line`` of this
        collector's file; under ``--strict`` raise ``MeshError`` saying the problem instead."""
        if self.strict:
            from ..vray.mesh import MeshError
            text = f"{problem} (--strict refuses dirty input; without it: {action})"
            if loc is not None:
                raise MeshError(text, loc.path or self.path, loc.line or None)
            raise MeshError(text, self.path, line or None)
        self.add(REPAIRED, f"{problem}: {action}", line, loc=loc)

    def add(self, code: Code, message: str, line: int | None = None, *, loc: SourceLoc | None = None) -> None:
        """Note ``message`` under ``code``, at ``loc``, else at ``line`` of this collector's file."""
        if loc is None:
            loc = file_loc(self.path, line)
        self.report(Diagnostic(code.code, code.name, code.severity, message, loc))

    def report(self, diagnostic: Diagnostic) -> None:
        """A Diagnostic made elsewhere (a reader's), passed on to ``into``."""
        if self.once:
            if diagnostic.message in self._seen:
                return
            self._seen.add(diagnostic.message)
        if self.log is not None:
            self.log.info("%s: %s", self.path, diagnostic.message)
        self.diagnostics.append(diagnostic)
        if diagnostic.code == REPAIRED.code:
            self.repairs += 1
        if self.into is not None:
            self.into.report(diagnostic)

    @property
    def messages(self) -> list[str]:
        """The messages, in order: the text ``vrtool convert`` prints after ``note:``."""
        return [d.message for d in self.diagnostics]

    def __iter__(self) -> Iterator[Diagnostic]:
        return iter(self.diagnostics)

    def __len__(self) -> int:
        return len(self.diagnostics)
