"""VR505 degenerate-triangles: mesh triangles with zero area.

Finds ``GeomStaticMesh`` triangles that use the same vertex twice or whose three points are
collinear: twice the area, ``|(b - a) x (c - a)|``, at most ``2 * area_epsilon * d^2`` where ``d``
is the diagonal of the bounding box of the mesh's finite vertices (option ``area_epsilon``, default
1e-12, so the test scales with the mesh). Reports the count and the first one, at each key of an
animated mesh. Triangles with an index out of range (VR502) or a non-finite vertex (VR504) are
left out; the check is vectorised (meshes have millions of triangles).

Why: a zero-area triangle has no normal: V-Ray cannot shade it (black specks with smoothed
normals), wastes memory in the ray-tracing tree, and breaks subdivision and displacement
(guide 4.2 GeomStaticSmoothedMesh and GeomDisplacedMesh take this mesh as their base). They come
from quads with a collapsed edge and from sloppy triangulation.

Example: ``faces=ListInt(0,1,2, 0,0,3);`` (the second triangle uses vertex 0 twice).
Fix: clean the mesh in the host application (merge vertices, delete degenerate faces) and
re-export.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._geometry import at_frame, meshes, plural, samples

PARAMS = ("vertices", "faces")
CHUNK = 1 << 20  # triangles per vectorised step: bounds temporary memory to ~100 MB


def degenerate(vertices: np.ndarray, faces: np.ndarray, epsilon: float) -> tuple[int, int, int]:
    """(degenerate count, first degenerate triangle or -1, number of triangles)."""
    tris = faces[: len(faces) // 3 * 3].reshape(-1, 3)
    nv = len(vertices)
    if not len(tris) or not nv:
        return 0, -1, len(tris)
    v = vertices.astype(np.float64)
    finite = np.isfinite(v).all(axis=1)
    if not finite.any():
        return 0, -1, len(tris)
    every_finite = bool(finite.all())
    lo, hi = (v.min(axis=0), v.max(axis=0)) if every_finite else (v[finite].min(axis=0), v[finite].max(axis=0))
    limit = (2.0 * epsilon * float(np.dot(hi - lo, hi - lo))) ** 2   # bound on |cross|^2
    in_range = bool(tris.min() >= 0 and tris.max() < nv)     # the common case: no mask to build
    count, first = 0, -1
    for start in range(0, len(tris), CHUNK):
        t = tris[start:start + CHUNK]
        ok: np.ndarray | None = None
        if not in_range:
            ok = ((t >= 0) & (t < nv)).all(axis=1)
            t = np.where(ok[:, None], t, 0)
        if not every_finite:
            near = finite[t].all(axis=1)
            ok = near if ok is None else ok & near
        i0, i1, i2 = t[:, 0], t[:, 1], t[:, 2]
        a = v[i0]
        e1, e2 = v[i1] - a, v[i2] - a
        # |e1 x e2|^2, the cross product written out (np.cross costs twice as much)
        cx = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
        cy = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
        cz = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        bad = cx * cx + cy * cy + cz * cz <= limit
        bad |= (i0 == i1) | (i1 == i2) | (i0 == i2)
        if ok is not None:
            bad &= ok
        n = int(np.count_nonzero(bad))
        if n and first < 0:
            first = start + int(np.argmax(bad))
        count += n
    return count, first, len(tris)


@rule("VR505", "degenerate-triangles", Severity.WARNING, "mesh triangles with zero area", needs_geometry=True,
      options={"area_epsilon": 1e-12})
def check(ctx: LintContext) -> Iterator[Finding]:
    epsilon = float(ctx.options.get("area_epsilon", 1e-12))
    for plugin in meshes(ctx):
        for m in samples(plugin, PARAMS):
            vertices, faces = m.vectors("vertices"), m.ints("faces")
            if vertices is None or faces is None:
                continue
            count, first, total = degenerate(vertices, faces, epsilon)
            if not count:
                continue
            a, b, c = (int(i) for i in faces[3 * first:3 * first + 3])
            verb = "has" if count == 1 else "have"
            yield ctx.finding(f"{count} of {plural(total, 'triangle')}{at_frame(m)} {verb} zero area (a repeated "
                              f"vertex or collinear points), the first is triangle {first} (vertices {a}, {b}, {c})",
                              plugin, "faces")
            break
