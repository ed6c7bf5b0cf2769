"""VR502 index-out-of-range: faces, faceNormals and map channel indices inside their arrays."""

from __future__ import annotations

import numpy as np

from vrtools.diagnostics import Severity
from vrtools.parse.writer import format_value

from ..helpers import lint, where
from ..helpers import static_mesh as mesh

VERTS = "ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0),Vector(1,1,0))"
UVW = "ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0))"


def test_reports_the_first_bad_index_of_each_list() -> None:
    text = mesh(vertices=VERTS, faces="ListInt(0,1,2,2,4,-1)", normals="ListVector(Vector(0,0,1))",
                faceNormals="ListInt(0,0,0,0,0,1)",
                map_channels=f"List(List(1, {UVW}, ListInt(0,1,2,2,1,0)), List(2, {UVW}, ListInt(0,1,2,2,1,3)))")
    d = lint(text, "VR502")
    assert where(d) == [("VR502", 3, 9), ("VR502", 5, 15), ("VR502", 6, 16)]
    assert [x.message for x in d] == [
        "'faces'[4] is 4 but 'vertices' has 4 entries (valid 0 to 3); 2 of 6 indices are out of range",
        "'faceNormals'[5] is 1 but 'normals' has 1 entry (only 0 is valid); 1 of 6 indices is out of range",
        "'map_channels' channel 2 faces[5] is 3 but the channel has 3 UVW entries (valid 0 to 2); "
        "1 of 6 indices is out of range",
    ]
    assert {x.severity for x in d} == {Severity.ERROR}


def test_boundaries_pass() -> None:
    text = mesh(vertices=VERTS, faces="ListInt(0,1,2,3,2,1)", normals="ListVector(Vector(0,0,1),Vector(0,0,1))",
                faceNormals="ListInt(0,1,0,1,0,1)", map_channels=f"List(List(1, {UVW}, ListInt(0,1,2,2,1,0)))")
    assert lint(text, "VR502") == []
    # faceNormals without normals are not checked; a mesh without faces has nothing to index
    assert lint(mesh(vertices=VERTS, faces="ListInt(0,1,2)", faceNormals="ListInt(7,7,7)"), "VR502") == []
    assert lint(mesh(vertices=VERTS), "VR502") == []


def test_faces_without_vertices() -> None:
    d = lint(mesh(faces="ListInt(0,1,2)"), "VR502")
    assert [x.message for x in d] == [
        "'faces'[0] is 0 but 'vertices' has 0 entries (so no index is valid); 3 of 3 indices are out of range"]


def test_zipc_payload_and_animation() -> None:
    faces = np.arange(90, dtype=np.int32) % 4
    faces[70] = 4
    text = mesh(vertices=f"interpolate((1, {VERTS}), (5, {VERTS}))",
                faces=f"interpolate((1, ListInt(0,1,2)), (5, {format_value(faces)}))")
    d = lint(text, "VR502")
    assert where(d) == [("VR502", 3, 9)]
    assert d[0].message == ("'faces'[70] is 4 at frame 5 but 'vertices' has 4 entries (valid 0 to 3); "
                            "1 of 90 indices is out of range")


def test_generic_lists_are_read_as_v_ray_coerces_them() -> None:
    """``List(Vector(...), ...)`` and ``List(0, 1, 2)`` are vector and int lists to V-Ray (and to
    render and convert, which read meshes through vrtools.vray.mesh), so they are checked too."""
    text = mesh(vertices="List(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0))", faces="List(0,1,3)")
    assert [x.message for x in lint(text, "VR502")] == [
        "'faces'[2] is 3 but 'vertices' has 3 entries (valid 0 to 2); 1 of 3 indices is out of range"]
