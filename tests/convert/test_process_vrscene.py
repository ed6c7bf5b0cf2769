"""Processing (winding, axes, units, normals, weld, unwrap) and GeomStaticMesh reading/writing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools.convert import process as P
from vrtools.convert.mesh import MeshData
from vrtools.convert.triangulate import triangulate
from vrtools.convert.vrscene_io import MaterialInfo, read_vrscene, write_vrscene
from vrtools.lint import LintConfig, lint_file
from vrtools.vray.mesh import MapChannel, MeshError, pack_edge_visibility, unpack_edge_visibility

from ..conftest import CORPUS

CUBE_V = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], np.float32)
CUBE_Q = np.array([(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)], np.int32)


def cube(**extra) -> MeshData:
    return MeshData(CUBE_V.copy(), np.full(6, 4, np.int32), CUBE_Q.reshape(-1).copy(), **extra)


def outward(mesh: MeshData) -> bool:
    """Every face normal points away from the centroid."""
    fn = P.face_normals(mesh)
    centre = mesh.positions.mean(axis=0)
    face_centres = np.array([mesh.positions[mesh.corners[s:s + n]].mean(axis=0)
                             for s, n in zip(mesh.face_starts, mesh.face_sizes)])
    return bool((np.einsum("ij,ij->i", fn, face_centres - centre) > 0).all())


def test_cube_faces_point_out_and_reverse_winding_turns_them_in() -> None:
    m = cube()
    assert outward(m)
    P.reverse_winding(m)
    assert not outward(m) and (P.face_normals(m) == -P.face_normals(cube())).all()


@pytest.mark.parametrize("flip", sorted(P.AXIS_FLIPS))
def test_axis_flips_keep_the_winding_correct(flip: str) -> None:
    m = cube()
    P.apply_linear(m, P.AXIS_FLIPS[flip])
    assert outward(m), flip
    expected = CUBE_V.astype(float) @ P.AXIS_FLIPS[flip].T
    np.testing.assert_array_equal(m.positions, expected.astype(np.float32))


def test_up_axis_rotation_and_units() -> None:
    m = cube(up_axis="Y", meters_per_unit=0.01)
    assert P.set_up_axis(m, "z") and m.up_axis == "Z"
    np.testing.assert_array_equal(m.positions[7], [1, -1, 1])  # (1, 1, 1) y-up -> z-up
    assert outward(m)
    assert P.convert_units(m, 1.0) and m.meters_per_unit == 1.0
    np.testing.assert_allclose(m.positions[7], [0.01, -0.01, 0.01], rtol=1e-6)
    assert not P.set_up_axis(cube(), "z")  # the file said nothing: left as is
    with pytest.raises(MeshError, match="expected y or z"):
        P.set_up_axis(cube(), "x")


def test_smooth_normals_by_angle_and_smoothing_groups() -> None:
    hard = cube()
    assert P.smooth_normals(hard, 30)
    assert len(hard.normals) == 6                       # a cube at 30 degrees: one normal per face
    soft = cube()
    P.smooth_normals(soft, 100)
    assert len(soft.normals) == 8                       # averaged at every corner
    np.testing.assert_allclose(np.abs(soft.normals), 1 / np.sqrt(3), rtol=1e-5)
    # bottom (face 0) and front (face 2) share the edge 0-1 and a group: only there it is smooth
    groups = cube(smoothing_groups=np.array([1, 0, 1, 0, 0, 0], np.int32))
    P.smooth_normals(groups, 180)
    assert len(groups.normals) == 7
    np.testing.assert_allclose(groups.normals[groups.normal_corners[0]], [0, -0.7071068, -0.7071068], rtol=1e-5)
    kept = cube(normals=np.eye(3, dtype=np.float32), normal_corners=np.zeros(24, np.int32))
    assert not P.smooth_normals(kept, 30) and len(kept.normals) == 3   # source normals are kept


def test_weld_merges_duplicates_and_keeps_uv_seams() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    uv = MapChannel("uv", np.arange(18, dtype=np.float32).reshape(6, 3), np.arange(6, dtype=np.int32))
    m = MeshData(pts, np.array([3, 3], np.int32), np.arange(6, dtype=np.int32), channels=[uv])
    assert P.weld(m) == 2 and len(m.positions) == 4
    assert m.corners.tolist()[3:] == [m.corners[1], 3, m.corners[2]] or len(set(m.corners.tolist())) == 4
    assert m.channels[0].corners.tolist() == list(range(6))


def test_unwrap_adds_a_channel_in_the_unit_square() -> None:
    tri, _ = triangulate(cube())
    ch = P.unwrap(tri)
    assert ch.corners.shape == tri.faces.shape and ch.values.shape[1] == 3
    assert (ch.values[:, :2] >= 0).all() and (ch.values[:, :2] <= 1).all() and (ch.values[:, 2] == 0).all()
    with pytest.raises(MeshError, match="face budget"):
        P.unwrap(tri, max_faces=3)


def test_edge_visibility_packing_round_trips() -> None:
    bits = np.random.default_rng(3).integers(0, 8, 37)
    packed = pack_edge_visibility(bits)
    assert packed.size == 4 and packed[0] == sum(int(b) << (3 * i) for i, b in enumerate(bits[:10]))
    np.testing.assert_array_equal(unpack_edge_visibility(packed, 37), bits)


def test_write_then_read_a_geomstaticmesh(tmp_path: Path) -> None:
    uv = MapChannel("uvmap1", np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32),
                    np.tile(np.array([0, 1, 2, 3], np.int32), 6))
    m = cube(channels=[uv], material_ids=np.array([0, 0, 1, 1, 0, 1], np.int32), material_names=["red", "blue"])
    P.smooth_normals(m, 30)
    tri, _ = triangulate(m)
    out = tmp_path / "cube.vrscene"
    write_vrscene(out, [tri], materials=[MaterialInfo("red", (0.8, 0.1, 0.1))])
    scene = vrtools.load(out)
    assert [p.type for p in scene.plugins].count("Node") == 1
    assert scene.of_type("MtlMulti") and scene.of_type("BRDFVRayMtl")[0]["diffuse"] == vrtools.Color(0.8, 0.1, 0.1)
    (back,) = read_vrscene(str(out))
    np.testing.assert_array_equal(back.positions, tri.positions)
    np.testing.assert_array_equal(back.corners.reshape(-1, 3), tri.faces)
    np.testing.assert_array_equal(back.normal_corners.reshape(-1, 3), tri.normal_faces)
    np.testing.assert_array_equal(back.channels[0].corners.reshape(-1, 3), tri.channels[0].corners)
    assert back.channels[0].name == "uvmap1"
    np.testing.assert_array_equal(back.material_ids, tri.material_ids)
    np.testing.assert_array_equal(back.edge_visibility, tri.edge_visibility)
    # the written scene passes the linter with no error
    errors = [d for d in lint_file(str(out), LintConfig()).diagnostics if d.severity.value == "error"]
    assert errors == [], errors


def test_read_vrscene_by_node_with_transform(tmp_path: Path) -> None:
    text = ("GeomStaticMesh m {\n  vertices=ListVector(Vector(0,0,0), Vector(1,0,0), Vector(0,1,0));\n"
            "  faces=ListInt(0,1,2);\n}\n"
            "Node n {\n  geometry=m;\n  transform=Transform(Matrix(Vector(2,0,0),Vector(0,2,0),Vector(0,0,2)),"
            " Vector(10,0,0));\n}\n")
    path = tmp_path / "s.vrscene"
    path.write_text(text)
    (mesh,) = read_vrscene(str(path), node="n", apply_transform=True)
    np.testing.assert_array_equal(mesh.positions, [[10, 0, 0], [12, 0, 0], [10, 2, 0]])
    with pytest.raises(MeshError, match="no plugin named 'x'"):
        read_vrscene(str(path), node="x")


def test_corpus_tvs_source_scene() -> None:
    path = CORPUS / "vrmesh" / "t.vrscene"
    if not path.is_file():
        pytest.skip("../shared/corpus is absent")
    meshes = read_vrscene(str(path))
    assert meshes and all(m.face_count > 0 for m in meshes)
    m = meshes[0]
    assert len(m.channels) == 2 and m.normals is not None
    assert set(np.unique(m.material_ids).tolist()) == {3, 4}
