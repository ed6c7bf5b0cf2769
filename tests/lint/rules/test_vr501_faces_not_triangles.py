"""VR501 faces-not-triangles: GeomStaticMesh.faces must be a whole number of triangles."""

from __future__ import annotations

import numpy as np

from vrtools.diagnostics import Severity
from vrtools.parse.writer import format_value

from ..helpers import lint, where
from ..helpers import static_mesh as mesh

VERTS = "ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0),Vector(1,1,0))"


def test_reports_leftover_indices() -> None:
    text = mesh(vertices=VERTS, faces="ListInt(0,1,2,2,1)") + mesh("n", faces="ListInt(0)")
    d = lint(text, "VR501")
    assert where(d) == [("VR501", 3, 9), ("VR501", 6, 9)]
    assert d[0].message == ("'faces' has 5 indices, not a multiple of 3: every 3 indices make one triangle "
                            "(2 indices left over)")
    assert d[1].message == ("'faces' has 1 index, not a multiple of 3: every 3 indices make one triangle "
                            "(1 index left over)")
    assert d[0].severity is Severity.ERROR and d[0].pointer == "GeomStaticMesh@m/faces"


def test_whole_triangles_and_empty_lists_pass() -> None:
    text = (mesh(vertices=VERTS, faces="ListInt(0,1,2,2,1,3)") + mesh("e", faces="ListInt()")
            + mesh("g", faces="List()") + mesh("none", vertices=VERTS))
    assert lint(text, "VR501") == []


def test_zipc_payload() -> None:
    faces = format_value(np.zeros(67, dtype=np.int32))
    assert faces.startswith('ListIntHex("ZIPC')
    d = lint(mesh(faces=faces), "VR501")
    assert [x.message for x in d] == [
        "'faces' has 67 indices, not a multiple of 3: every 3 indices make one triangle (1 index left over)"]
    assert lint(mesh(faces=format_value(np.zeros(66, dtype=np.int32))), "VR501") == []


def test_every_key_of_an_animated_mesh() -> None:
    text = mesh(faces="interpolate((1, ListInt(0,1,2)), (2, ListInt(0,1,2,3)), (3, ListInt(0,1)))")
    d = lint(text, "VR501")
    assert [x.message for x in d] == [
        "'faces' has 4 indices at frame 2, not a multiple of 3: every 3 indices make one triangle (1 index left over)"]


def test_undecodable_payload_is_left_to_vr003() -> None:
    text = mesh(faces='ListIntHex("ZIPC0C000000100000000")')
    assert lint(text, "VR501") == []
    assert [x.code for x in lint(text, "VR003")] == ["VR003"]
