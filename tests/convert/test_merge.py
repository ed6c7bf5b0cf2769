"""merge_meshes, bake_transform, reverse_winding and flat_normals on small meshes built inline."""

from __future__ import annotations

import numpy as np
import pytest

from vrtools.convert.merge import bake_transform, flat_normals, merge_meshes, reverse_winding
from vrtools.convert.mesh import MeshData
from vrtools.vray.mesh import MapChannel, MeshError

F32 = np.float32
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], F32)


def quad(offset=0.0, **kw) -> MeshData:
    return MeshData(positions=QUAD + F32(offset), face_sizes=np.array([4], np.int32),
                    corners=np.arange(4, dtype=np.int32), **kw)


def tri(**kw) -> MeshData:
    return MeshData(positions=QUAD[:3].copy(), face_sizes=np.array([3], np.int32),
                    corners=np.arange(3, dtype=np.int32), **kw)


def uv(name, values, corners, kind="uv"):
    return MapChannel(name, np.asarray(values, F32), np.asarray(corners, np.int32), kind)


def test_positions_faces_and_indices_are_concatenated():
    m = merge_meshes([quad(), tri(), quad(10)])
    m.validate()
    np.testing.assert_array_equal(m.positions, np.concatenate([QUAD, QUAD[:3], QUAD + 10]))
    np.testing.assert_array_equal(m.face_sizes, [4, 3, 4])
    np.testing.assert_array_equal(m.corners, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10])
    assert m.normals is None and m.channels == [] and m.material_ids is None and m.material_names == []
    assert m.corners.dtype == np.int32 and m.positions.dtype == F32


def test_channels_union_by_name_with_fills():
    a = quad(channels=[uv("st", [[0, 0, 0], [1, 1, 0]], [0, 1, 1, 0])])
    b = tri(channels=[uv("col", [[0.5, 0.5, 0.5]], [0, 0, 0], "color"),
                      uv("st", [[0.25, 0, 0]], [0, 0, 0])])
    c = tri()
    m = merge_meshes([a, b, c])
    m.validate()
    st, col = m.channels
    assert (st.name, st.kind, col.name, col.kind) == ("st", "uv", "col", "color")
    np.testing.assert_array_equal(st.values, [[0, 0, 0], [1, 1, 0], [0.25, 0, 0], [0, 0, 0]])
    np.testing.assert_array_equal(st.corners, [0, 1, 1, 0, 2, 2, 2, 3, 3, 3])
    # the quad and the plain triangle get white, the coloured triangle its own colour
    np.testing.assert_array_equal(col.values, [[1, 1, 1], [0.5, 0.5, 0.5], [1, 1, 1]])
    np.testing.assert_array_equal(col.corners, [0, 0, 0, 0, 1, 1, 1, 2, 2, 2])


def test_material_names_union_and_renumbering():
    a = quad(material_ids=np.array([1], np.int32), material_names=["red", "blue"])
    b = tri(material_ids=np.array([0], np.int32), material_names=["blue", "green"])
    c = quad(material_ids=np.array([1], np.int32), material_names=["x", "green"])
    m = merge_meshes([a, b, c])
    assert m.material_names == ["red", "blue", "green", "x"]
    np.testing.assert_array_equal(m.material_ids, [1, 1, 2])


def test_parts_without_materials_become_default():
    a = quad(material_ids=np.array([0], np.int32), material_names=["red"])
    m = merge_meshes([a, tri()])
    assert m.material_names == ["red", "default"]
    np.testing.assert_array_equal(m.material_ids, [0, 1])


def test_ids_without_names_are_kept_and_ids_past_names_are_named():
    m = merge_meshes([quad(material_ids=np.array([3], np.int32)), tri()])
    assert m.material_names == []
    np.testing.assert_array_equal(m.material_ids, [3, 0])
    m = merge_meshes([quad(material_ids=np.array([2], np.int32), material_names=["a"]), tri(material_names=["b"])])
    assert m.material_names == ["a", "material_1", "material_2", "b"]
    np.testing.assert_array_equal(m.material_ids, [2, 3])


def test_negative_material_id_is_an_error():
    with pytest.raises(MeshError, match="negative material id"):
        merge_meshes([quad(material_ids=np.array([-1], np.int32), material_names=["a"]), tri()])


def test_missing_normals_become_flat_normals():
    a = quad(normals=np.array([[0, 1, 0]], F32), normal_corners=np.zeros(4, np.int32))
    b = MeshData(positions=QUAD[:3].copy(), face_sizes=np.array([3], np.int32),
                 corners=np.array([0, 2, 1], np.int32))          # clockwise: faces -Z
    m = merge_meshes([a, b])
    m.validate()
    np.testing.assert_array_equal(m.normals, [[0, 1, 0], [0, 0, -1]])
    np.testing.assert_array_equal(m.normal_corners, [0, 0, 0, 0, 1, 1, 1])


def test_per_face_and_per_vertex_fills():
    a = quad(smoothing_groups=np.array([5], np.int32), face_hidden=np.array([True]),
             velocities=np.ones((4, 3), F32))
    b = tri(edge_visibility=np.array([3], np.int32))
    m = merge_meshes([a, b])
    np.testing.assert_array_equal(m.smoothing_groups, [5, 0])
    np.testing.assert_array_equal(m.face_hidden, [True, False])
    np.testing.assert_array_equal(m.edge_visibility, [7, 3])
    np.testing.assert_array_equal(m.velocities, np.concatenate([np.ones((4, 3)), np.zeros((3, 3))]))


def test_equal_transforms_are_kept_different_ones_baked():
    t = np.eye(4)
    t[:3, 3] = (1, 2, 3)
    m = merge_meshes([quad(transform=t), tri(transform=t)])
    np.testing.assert_array_equal(m.transform, t)
    np.testing.assert_array_equal(m.positions[:4], QUAD)
    m = merge_meshes([quad(transform=t), tri()])
    np.testing.assert_array_equal(m.transform, np.eye(4))
    np.testing.assert_array_equal(m.positions, np.concatenate([QUAD + F32([1, 2, 3]), QUAD[:3]]))


def test_units_must_agree():
    m = merge_meshes([quad(meters_per_unit=0.01, up_axis="Z"), tri()])
    assert (m.meters_per_unit, m.up_axis) == (0.01, "Z")
    with pytest.raises(MeshError, match="different units"):
        merge_meshes([quad(meters_per_unit=0.01), tri(meters_per_unit=1.0)])
    with pytest.raises(MeshError, match="different up axes"):
        merge_meshes([quad(up_axis="Y"), tri(up_axis="Z")])


def test_single_and_empty():
    q = quad(name="q")
    assert merge_meshes([q]) is q
    assert merge_meshes([q], name="r").name == "r"
    assert merge_meshes([q, tri()]).name == "q"
    with pytest.raises(MeshError, match="no meshes to merge"):
        merge_meshes([])


def test_reverse_winding_moves_corner_data_and_edge_bits():
    m = quad(normals=np.eye(3, dtype=F32), normal_corners=np.array([0, 1, 2, 0], np.int32),
             channels=[uv("st", np.zeros((4, 3)), [3, 2, 1, 0])])
    r = reverse_winding(m)
    np.testing.assert_array_equal(r.corners, [0, 3, 2, 1])
    np.testing.assert_array_equal(r.normal_corners, [0, 0, 2, 1])
    np.testing.assert_array_equal(r.channels[0].corners, [3, 0, 1, 2])
    np.testing.assert_array_equal(m.corners, [0, 1, 2, 3])          # the input is left alone
    # triangle edge bits: only a-b visible (bit 0); after (a, c, b) edge a-b is v2-v0 (bit 2)
    t = reverse_winding(tri(edge_visibility=np.array([1, ], np.int32)))
    np.testing.assert_array_equal(t.corners, [0, 2, 1])
    np.testing.assert_array_equal(t.edge_visibility, [4])
    t = reverse_winding(tri(edge_visibility=np.array([6], np.int32)))
    np.testing.assert_array_equal(t.edge_visibility, [3])


def test_bake_transform():
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    m[:3, 3] = (0, 0, 1)
    n = np.array([[1, 1, 0]], F32) / np.sqrt(F32(2))
    b = bake_transform(quad(transform=m, normals=n, normal_corners=np.zeros(4, np.int32),
                            velocities=np.ones((4, 3), F32)))
    np.testing.assert_array_equal(b.positions, QUAD * F32([2, 1, 1]) + F32([0, 0, 1]))
    np.testing.assert_allclose(b.normals, [[0.5 / np.sqrt(1.25), 1 / np.sqrt(1.25), 0]], rtol=1e-6)
    np.testing.assert_array_equal(b.velocities, np.tile([2, 1, 1], (4, 1)))
    np.testing.assert_array_equal(b.transform, np.eye(4))
    np.testing.assert_array_equal(b.corners, [0, 1, 2, 3])
    mirrored = bake_transform(quad(transform=np.diag([1.0, -1.0, 1.0, 1.0])))
    np.testing.assert_array_equal(mirrored.corners, [0, 3, 2, 1])
    q = quad()
    assert bake_transform(q) is q
    with pytest.raises(MeshError, match="singular"):
        bake_transform(quad(transform=np.diag([1.0, 0.0, 1.0, 1.0]), normals=n,
                            normal_corners=np.zeros(4, np.int32)))


def test_flat_normals():
    pos = np.array([[0, 0, 0], [2, 0, 0], [2, 0, 2], [0, 0, 2], [0, 0, 0]], F32)
    normals, corners = flat_normals(pos, np.array([4, 3], np.int32), np.array([0, 1, 2, 3, 0, 4, 1], np.int32))
    np.testing.assert_array_equal(normals, [[0, -1, 0], [0, 0, 1]])     # the degenerate triangle: +Z
    np.testing.assert_array_equal(corners, [0, 0, 0, 0, 1, 1, 1])


def test_newell_normals_far_from_the_origin_and_for_chosen_faces():
    from vrtools.convert.merge import newell_normals
    # a unit quad tilted 45 degrees about x, and a triangle with no area, both 1e6 from the origin
    # (float32 steps there are 0.0625: the quad spans 16 of them)
    s = np.float32(1.0)
    quad = np.array([[0, 0, 0], [s, 0, 0], [s, s, s], [0, s, s]], np.float64)
    pos = np.vstack([quad, [[0, 0, 0], [1, 1, 1], [2, 2, 2]]]).astype(np.float32) + np.float32(1e6)
    sizes = np.array([4, 3], np.int32)
    corners = np.arange(7, dtype=np.int32)
    n = newell_normals(pos, sizes, corners)
    assert n.dtype == np.float64 and n.shape == (2, 3)
    np.testing.assert_allclose(n[0], [0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    assert (n[1] == 0).all()                                   # collinear: no normal
    np.testing.assert_array_equal(newell_normals(pos, sizes, corners, np.array([1, 0])), n[::-1])
    assert newell_normals(pos, sizes, corners, np.zeros(0, np.int64)).shape == (0, 3)
    # the same polygon through every face-normal entry point gives the same direction
    from vrtools.convert import process as P
    from vrtools.convert.readers.obj import _newell
    mesh = MeshData(pos, sizes, corners)
    np.testing.assert_array_equal(P.face_normals(mesh), n)
    flat, per_corner = flat_normals(pos, sizes, corners)
    np.testing.assert_array_equal(flat, np.array([n[0], [0, 0, 1]], np.float32))
    assert per_corner.tolist() == [0, 0, 0, 0, 1, 1, 1]
    np.testing.assert_array_equal(_newell(pos, corners, sizes, np.array([1, 0])), flat[::-1])
