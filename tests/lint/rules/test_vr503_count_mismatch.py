"""VR503 count-mismatch: per-face-vertex, per-triangle and per-vertex lists of the right length."""

from __future__ import annotations

import numpy as np

from vrtools.diagnostics import Severity
from vrtools.parse.writer import format_value

from ..helpers import lint, where
from ..helpers import static_mesh as mesh

VERTS = "ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0),Vector(1,1,0))"
UVW = "ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0))"
FACES = "ListInt(0,1,2,2,1,3)"


def test_reports_each_mismatch() -> None:
    text = mesh(vertices=VERTS, faces=FACES, normals="ListVector(Vector(0,0,1))", faceNormals="ListInt(0,0,0)",
                map_channels=f"List(List(1, {UVW}, ListInt(0,1,2,2,1,0)), List(2, {UVW}, ListInt(0,1,2,2)))",
                face_mtlIDs="ListInt(0)", edge_visibility="ListInt(7,7)",
                velocities="ListVector(Vector(0,0,1),Vector(0,0,1))")
    d = lint(text, "VR503")
    assert where(d) == [("VR503", 5, 15), ("VR503", 6, 16), ("VR503", 7, 15), ("VR503", 8, 19),
                        ("VR503", 9, 14)]
    assert [x.message for x in d] == [
        "'faceNormals' has 3 indices but 'faces' has 6: expected one normal index per face index",
        "'map_channels' channel 2 has 4 face indices but 'faces' has 6: expected one UVW index per face index",
        "'face_mtlIDs' has 1 entry but 'faces' makes 2 triangles: expected one material ID per triangle",
        "'edge_visibility' has 2 ints but 'faces' makes 2 triangles: expected 0 or 1 (10 triangles per int)",
        "'velocities' has 2 entries but 'vertices' has 4: expected one velocity per vertex",
    ]
    assert {x.severity for x in d} == {Severity.ERROR}


def test_matching_lengths_pass() -> None:
    text = mesh(vertices=VERTS, faces=FACES, normals="ListVector(Vector(0,0,1))", faceNormals="ListInt(0,0,0,0,0,0)",
                map_channels=f"List(List(1, {UVW}, ListInt(0,1,2,2,1,0)))", face_mtlIDs="ListInt(0,1)",
                edge_visibility="ListInt(63)", velocities=VERTS)
    assert lint(text, "VR503") == []
    # faceNormals without normals are not checked; nor triangle counts of a broken face list (VR501)
    assert lint(mesh(vertices=VERTS, faces=FACES, faceNormals="ListInt(0)"), "VR503") == []
    assert lint(mesh(vertices=VERTS, faces="ListInt(0,1,2,3)", face_mtlIDs="ListInt(0)"), "VR503") == []


def test_edge_visibility_rounding_of_both_exporters() -> None:
    faces = format_value(np.zeros(3 * 96, dtype=np.int32))  # 96 triangles: 10 ints (Maya) or 9 (Blender)
    for n, bad in ((9, False), (10, False), (8, True), (11, True)):
        d = lint(mesh(faces=faces, edge_visibility=f"ListInt({','.join(['0'] * n)})"), "VR503")
        assert [x.message for x in d] == ([f"'edge_visibility' has {n} ints but 'faces' makes 96 triangles: "
                                           "expected 9 or 10 (10 triangles per int)"] if bad else [])


def test_zipc_payload_and_animation() -> None:
    mtl = format_value(np.zeros(65, dtype=np.int32))
    assert mtl.startswith('ListIntHex("ZIPC')
    faces = format_value(np.zeros(3 * 66, dtype=np.int32))
    text = mesh(faces=f"interpolate((0, {faces}), (1, {format_value(np.zeros(3 * 65, dtype=np.int32))}))",
                face_mtlIDs=mtl)
    d = lint(text, "VR503")
    assert where(d) == [("VR503", 3, 15)]
    assert d[0].message == ("'face_mtlIDs' has 65 entries at frame 0 but 'faces' makes 66 triangles: "
                            "expected one material ID per triangle")
