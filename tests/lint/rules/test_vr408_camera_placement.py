"""VR408 camera-placement (a geometry rule: reads mesh vertices)."""

from __future__ import annotations

import numpy as np
import pytest

from vrtools.lint import LintConfig, lint_text

from ..helpers import lint, where

IDENTITY = "Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1))"
TURNED = "Matrix(Vector(-1, 0, 0), Vector(0, 1, 0), Vector(0, 0, -1))"     # 180 degrees about Y: looks down +Z


def box(name: str, centre: str, half: float = 1.0, extra: str = "") -> str:
    h = half
    mesh = f"vertices=ListVector(Vector({-h}, {-h}, {-h}), Vector({h}, {h}, {h}));"
    return (f"GeomStaticMesh {name}_mesh {{\n  {mesh}\n}}\n"
            f"Node {name} {{\n  geometry={name}_mesh;\n  transform=Transform({IDENTITY}, Vector({centre}));\n"
            f"{extra}}}\n")


def camera(position: str, matrix: str = IDENTITY, extra: str = "") -> str:
    return f"RenderView cam {{\n  transform=Transform({matrix}, Vector({position}));\n{extra}}}\n"


def test_camera_inside_an_object() -> None:
    text = box("crate", "0, 0, -10") + camera("0, 0, -10")
    d = lint(text, "VR408")
    assert where(d) == [("VR408", 9, 13)]
    assert d[0].message == ("camera 'cam' at (0, 0, -10) is inside the bounding box of 'crate' ((-1, -1, -11) to "
                            "(1, 1, -9)): it may be inside the object and see only its back faces")


def test_camera_facing_away_from_all_geometry() -> None:
    text = box("a", "0, 0, -10") + box("b", "5, 0, -20") + camera("0, 0, 0", TURNED)
    d = lint(text, "VR408")
    assert where(d) == [("VR408", 16, 13)]
    assert d[0].message == ("camera 'cam' at (0, 0, 0) looks along (0, 0, 1), away from all geometry: the "
                            "bounding boxes of all 2 objects are behind it")


def test_a_camera_that_sees_something() -> None:
    assert lint(box("a", "0, 0, -10") + camera("0, 0, 0"), "VR408") == []
    # one corner in front of the camera plane is enough
    assert lint(box("a", "5, 0, -0.5") + camera("0, 0, 0", TURNED), "VR408") == []
    assert lint(box("a", "0, 0, -10") + box("b", "0, 0, 10") + camera("0, 0, 0", TURNED), "VR408") == []


def test_node_transform_moves_the_box() -> None:
    mesh = "GeomStaticMesh m {\n  vertices=ListVector(Vector(-1, -1, -1), Vector(1, 1, 1));\n}\n"
    scaled = (mesh + "Node n {\n  geometry=m;\n  transform=Transform(Matrix(Vector(4, 0, 0), Vector(0, 4, 0), "
              "Vector(0, 0, 4)), Vector(0, 0, -10));\n}\n")
    assert where(lint(scaled + camera("3, 0, -10"), "VR408")) == [("VR408", 9, 13)]
    assert lint(scaled + camera("5, 0, -10"), "VR408") == []


def test_enclosures_are_not_reported() -> None:
    room = box("room", "0, 0, 0", 50) + box("chair", "10, 0, -10")
    assert lint(room + camera("0, 0, 0"), "VR408") == []
    d = lint(room + camera("10, 0, -10"), "VR408")
    assert len(d) == 1 and "inside the bounding box of 'chair'" in d[0].message


def test_what_is_not_counted() -> None:
    hidden = box("a", "0, 0, -10", extra="  visible=0;\n")
    assert lint(hidden + camera("0, 0, -10"), "VR408") == []
    other = "GeomStaticSmoothedMesh s {\n}\nNode n {\n  geometry=s;\n}\n"
    assert lint(other + camera("0, 0, 0", TURNED), "VR408") == []          # no mesh box to judge by
    assert lint(box("a", "0, 0, -10"), "VR408") == []                      # no camera
    projector = camera("0, 0, -10", extra="  dont_affect_settings=1;\n")
    assert lint(box("a", "0, 0, -10") + projector, "VR408") == []


def test_panorama_cameras_do_not_face_away() -> None:
    behind = box("a", "0, 0, 10") + camera("0, 0, 0")
    d = lint(behind, "VR408")
    assert where(d) == [("VR408", 9, 13)]
    assert d[0].message == ("camera 'cam' at (0, 0, 0) looks along (0, 0, -1), away from all geometry: the "
                            "bounding box of the only object is behind it")
    assert lint(behind + "SettingsCamera {\n  type=9;\n}\n", "VR408") == []


def test_runs_only_as_a_geometry_rule() -> None:
    text = box("crate", "0, 0, -10") + camera("0, 0, -10")
    result = lint_text(text, LintConfig(select=["VR4"], ignore=["VR408"]), "t.vrscene")
    assert not any(e.param.is_decoded for p in result.scene.plugins for e in p.entries() if e.param.name == "vertices")
    result = lint_text(text, LintConfig(select=["VR408"]), "t.vrscene")
    assert [d.code for d in result.diagnostics] == ["VR408"]


@pytest.mark.parametrize("seed", range(8))
def test_the_box_of_an_unrotated_transform_is_the_moved_vertices_box(seed: int) -> None:
    """world_box's shortcut (at most one nonzero per matrix row) gives what moving every vertex gives."""
    from vrtools.lint.rules.vr408_camera_placement import world_box
    rng = np.random.default_rng(seed)
    verts = rng.normal(size=(500, 3)).astype(np.float32) * 100
    m = np.zeros((3, 3))
    m[np.arange(3), rng.permutation(3)] = rng.choice([-3.5, -1.0, 0.25, 2.0], 3)
    if seed % 4 == 3:
        m[1] = 0.0                                   # a flattening row
    off = rng.normal(size=3) * 1000
    world = verts.astype(np.float64) @ m.T + off
    lo, hi = world_box(verts, m, off)  # type: ignore[misc]
    assert np.array_equal(lo, world.min(axis=0)) and np.array_equal(hi, world.max(axis=0))
    rotated = m.copy()
    rotated[0, :] = rng.normal(size=3)
    general = verts.astype(np.float64) @ rotated.T + off
    assert np.array_equal(world_box(verts, rotated, off)[0], general.min(axis=0))  # type: ignore[index]
    verts[7, 1] = np.inf
    assert world_box(verts, m, off) is None and world_box(verts, rotated, off) is None
