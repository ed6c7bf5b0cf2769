"""VR501 faces-not-triangles: a mesh whose face index list is not a whole number of triangles.

Finds ``GeomStaticMesh`` blocks whose ``faces`` list length is not a multiple of 3 (at any key of
an animated mesh).

Why: V-Ray meshes are triangles only: every three indices of ``faces`` make one triangle (guide 4.2
and A.1 GeomStaticMesh). A leftover index or two means the list was cut or polygons were written
untriangulated; V-Ray rejects the mesh or builds wrong triangles from the rest.

Example: ``faces=ListInt(0,1,2,2,3);`` (five indices).
Fix: re-export the mesh triangulated.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._geometry import at_frame, meshes, plural, samples


@rule("VR501", "faces-not-triangles", Severity.ERROR, "a mesh's face list is not a whole number of triangles",
      needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    for plugin in meshes(ctx):
        for m in samples(plugin, ("faces",)):
            faces = m.ints("faces")
            if faces is None or len(faces) % 3 == 0:
                continue
            n = len(faces)
            yield ctx.finding(f"'faces' has {plural(n, 'index', 'indices')}{at_frame(m)}, not a multiple of 3: "
                              f"every 3 indices make one triangle ({plural(n % 3, 'index', 'indices')} "
                              "left over)", plugin, "faces")
            break
