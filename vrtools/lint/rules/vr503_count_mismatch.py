"""VR503 count-mismatch: mesh lists whose lengths do not match each other.

Finds ``GeomStaticMesh`` blocks where a per-face-vertex, per-triangle or per-vertex list has the
wrong length (at any key of an animated mesh):

- ``faceNormals`` (when ``normals`` is set) and each ``map_channels`` entry's face list must have
  one index per index of ``faces``;
- ``face_mtlIDs`` must have one material ID per triangle (``faces`` length / 3);
- ``velocities`` must have one vector per entry of ``vertices``;
- ``edge_visibility`` packs the 3 edge bits of 10 triangles into each int, so it holds
  triangles / 10 ints. V-Ray for Maya and 3.25 exports round up and the Blender exporter rounds
  down (96 triangles: 10 or 9 ints), so either is accepted and only other lengths are reported.

Why: guide A.1 GeomStaticMesh: "Every index [of faceNormals] defines the normal for the
corresponding vertex in the faces array", each map channel index "corresponds to a vertex defined
in the faces array", and "The number of [face_mtlIDs] indices is equal to the length of the faces
array divided by 3". With a shorter list V-Ray reads past its end (wrong normals, UVs or
materials, or a crash); a longer one shows the lists come from different versions of the mesh.

Example: ``faces=ListInt(0,1,2,2,1,3); face_mtlIDs=ListInt(0);`` (2 triangles, 1 material ID).
Fix: re-export the mesh.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._geometry import at_frame, channel_label, meshes, plural, samples

PARAMS = ("vertices", "faces", "normals", "faceNormals", "face_mtlIDs", "edge_visibility", "velocities",
          "map_channels")
INDICES = ("index", "indices")
ENTRIES = ("entry", "entries")


@rule("VR503", "count-mismatch", Severity.ERROR, "mesh lists whose lengths do not match", needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    for plugin in meshes(ctx):
        reported: set[str] = set()

        def once(key: str) -> bool:
            if key in reported:
                return False
            reported.add(key)
            return True

        for m in samples(plugin, PARAMS):
            faces, at = m.ints("faces"), at_frame(m)
            if faces is not None:
                nf = len(faces)
                face_normals = m.ints("faceNormals")
                if (face_normals is not None and m.vectors("normals") is not None
                        and len(face_normals) != nf and once("faceNormals")):
                    yield ctx.finding(f"'faceNormals' has {plural(len(face_normals), *INDICES)}{at} but 'faces' "
                                      f"has {nf}: expected one normal index per face index", plugin, "faceNormals")
                for ch in m.channels():
                    if len(ch.corners) != nf and once(f"map_channels {ch.index!r}"):
                        count = plural(len(ch.corners), "face index", "face indices")
                        yield ctx.finding(f"{channel_label(ch)} has {count}"
                                          f"{at} but 'faces' has {nf}: expected one UVW index per face index",
                                          plugin, "map_channels")
                if nf % 3 == 0:  # otherwise the triangle count is undefined (VR501)
                    tris = nf // 3
                    mtl = m.ints("face_mtlIDs")
                    if mtl is not None and len(mtl) != tris and once("face_mtlIDs"):
                        yield ctx.finding(f"'face_mtlIDs' has {plural(len(mtl), *ENTRIES)}{at} but 'faces' makes "
                                          f"{plural(tris, 'triangle')}: expected one material ID per triangle",
                                          plugin, "face_mtlIDs")
                    edges = m.ints("edge_visibility")
                    low, high = tris // 10, -(-tris // 10)
                    if edges is not None and not low <= len(edges) <= high and once("edge_visibility"):
                        want = str(high) if low == high else f"{low} or {high}"
                        yield ctx.finding(f"'edge_visibility' has {plural(len(edges), 'int')}{at} but 'faces' "
                                          f"makes {plural(tris, 'triangle')}: expected {want} (10 triangles "
                                          "per int)", plugin, "edge_visibility")
            vertices, velocities = m.vectors("vertices"), m.vectors("velocities")
            if (vertices is not None and velocities is not None and len(velocities) != len(vertices)
                    and once("velocities")):
                yield ctx.finding(f"'velocities' has {plural(len(velocities), *ENTRIES)}{at} but 'vertices' has "
                                  f"{len(vertices)}: expected one velocity per vertex", plugin, "velocities")
