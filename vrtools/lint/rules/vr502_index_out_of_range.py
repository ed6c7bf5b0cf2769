"""VR502 index-out-of-range: a mesh index that points past the end of its array.

Finds ``GeomStaticMesh`` index lists with an entry below 0 or at or past the end of the array it
indexes: ``faces`` into ``vertices``, ``faceNormals`` into ``normals`` (when ``normals`` is set) and
each ``map_channels`` entry's face list into that channel's UVW list. Every key of an animated
mesh is checked; the message gives the first bad position and how many are bad.

Why: the index lists address their arrays directly (guide A.1 GeomStaticMesh: ``faces`` holds
"indices in the vertices array", ``faceNormals`` "indices in the normals array", each map channel
"an IntList with indices in the UVW array"). An index out of range reads memory that is not part
of the mesh: V-Ray crashes, or renders spikes, black normals or scrambled UVs.

Example: ``vertices=ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0)); faces=ListInt(0,1,3);``
Fix: re-export the mesh; the index lists and arrays come from different versions of it.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._geometry import at_frame, channel_label, meshes, plural, samples, valid_range

PARAMS = ("vertices", "faces", "normals", "faceNormals", "map_channels")


def _first_bad(index: np.ndarray, size: int) -> tuple[int, int, int] | None:
    """(position, value, count) of the indices outside [0, size), or None when all are valid."""
    bad = (index < 0) | (index >= size)
    if not bad.any():
        return None
    pos = int(np.argmax(bad))
    return pos, int(index[pos]), int(np.count_nonzero(bad))


def _message(what: str, pos: int, value: int, count: int, total: int, target: str, size: int,
             entry: str, at: str) -> str:
    verb = "is" if count == 1 else "are"
    return (f"{what}[{pos}] is {value}{at} but {target} has {plural(size, entry, entry[:-1] + 'ies')} "
            f"({valid_range(size)}); "
            f"{count} of {plural(total, 'index', 'indices')} {verb} out of range")


@rule("VR502", "index-out-of-range", Severity.ERROR, "a mesh index points past the end of its array",
      needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    for plugin in meshes(ctx):
        reported: set[str] = set()
        for m in samples(plugin, PARAMS):
            faces = m.ints("faces")
            if faces is not None and "faces" not in reported:
                vertices = m.vectors("vertices")
                size = 0 if vertices is None else len(vertices)
                hit = _first_bad(faces, size)
                if hit:
                    reported.add("faces")
                    yield ctx.finding(_message("'faces'", *hit, len(faces), "'vertices'", size, "entry", at_frame(m)),
                                      plugin, "faces")
            face_normals, normals = m.ints("faceNormals"), m.vectors("normals")
            if face_normals is not None and normals is not None and "faceNormals" not in reported:
                hit = _first_bad(face_normals, len(normals))
                if hit:
                    reported.add("faceNormals")
                    yield ctx.finding(_message("'faceNormals'", *hit, len(face_normals), "'normals'",
                                               len(normals), "entry", at_frame(m)), plugin, "faceNormals")
            for ch in m.channels():
                key = f"map_channels {ch.index!r}"
                if key in reported:
                    continue
                hit = _first_bad(ch.corners, len(ch.values))
                if hit:
                    reported.add(key)
                    yield ctx.finding(_message(f"{channel_label(ch)} faces", *hit, len(ch.corners), "the channel",
                                               len(ch.values), "UVW entry", at_frame(m)),
                                      plugin, "map_channels")
