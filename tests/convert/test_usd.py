"""USD reader: stages authored with pxr in tmp_path, read back and compared with what was written."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers.usd import read_usd, read_usd_frames

pxr = pytest.importorskip("pxr")
from pxr import Gf, Sdf, Usd, UsdGeom, UsdShade, Vt  # noqa: E402

F32 = np.float32

# a unit quad and a triangle beside it: faces [0 1 2 3] and [1 4 2]
POINTS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], F32)
COUNTS = [4, 3]
INDICES = [0, 1, 2, 3, 1, 4, 2]


def new_stage(tmp_path, name="s.usda"):
    path = tmp_path / name
    return Usd.Stage.CreateNew(str(path)), path


def define_mesh(stage, path="/m", points=POINTS, counts=COUNTS, indices=INDICES):
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.asarray(points, F32)))
    mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray(list(counts)))
    mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray(list(indices)))
    return mesh


def primvar(mesh, name, type_name, interpolation, values, indices=None):
    pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(name, type_name, interpolation)
    pv.Set(values)
    if indices is not None:
        pv.SetIndices(Vt.IntArray(indices))
    return pv


def read_one(path, **kw):
    [mesh] = read_usd(path, **kw)
    mesh.validate()
    return mesh


def test_quads_and_triangles(tmp_path):
    stage, path = new_stage(tmp_path)
    define_mesh(stage)
    stage.Save()
    mesh = read_one(path)
    np.testing.assert_array_equal(mesh.positions, POINTS)
    np.testing.assert_array_equal(mesh.face_sizes, COUNTS)
    np.testing.assert_array_equal(mesh.corners, INDICES)
    assert mesh.normals is None and mesh.channels == [] and mesh.material_ids is None
    assert mesh.name == "/m" and mesh.face_hidden is None
    np.testing.assert_array_equal(mesh.transform, np.eye(4))


def test_st_face_varying_indexed_and_vertex_uv(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    st_values = [(0, 0), (1, 0), (1, 1), (0, 1), (0.5, 0.25)]
    st_idx = [0, 1, 2, 3, 1, 4, 2]
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying, st_values, st_idx)
    uv2 = [(i / 8, 1 - i / 8) for i in range(5)]
    primvar(mesh, "auv", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex, uv2)
    w3 = [(0.25, 0.5, 0.75)] * 7
    primvar(mesh, "w3", Sdf.ValueTypeNames.TexCoord3fArray, UsdGeom.Tokens.faceVarying, w3)
    primvar(mesh, "notuv", Sdf.ValueTypeNames.Float2Array, UsdGeom.Tokens.vertex, uv2)   # no texcoord role
    stage.Save()
    m = read_one(path)
    assert [c.name for c in m.channels] == ["st", "auv", "w3"]       # st first, then by name
    st, auv, w3c = m.channels
    np.testing.assert_array_equal(st.values, [(u, v, 0) for u, v in st_values])   # no V flip for USD
    np.testing.assert_array_equal(st.corners, st_idx)
    np.testing.assert_array_equal(auv.values[:, :2], np.asarray(uv2, F32))
    np.testing.assert_array_equal(auv.corners, INDICES)              # vertex: corner -> its point
    np.testing.assert_array_equal(w3c.values, np.asarray(w3, F32))
    np.testing.assert_array_equal(w3c.corners, np.arange(7))         # flat faceVarying: itself


def test_uniform_and_constant_uvs(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.uniform, [(0.25, 0.5), (0.75, 1)])
    primvar(mesh, "st1", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.constant, [(0.5, 0.5)])
    primvar(mesh, "st2", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.uniform, [(0, 0), (1, 1)], [1, 0])
    stage.Save()
    m = read_one(path)
    st, st1, st2 = m.channels
    np.testing.assert_array_equal(st.corners, [0, 0, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(st1.corners, np.zeros(7))
    np.testing.assert_array_equal(st1.values, [[0.5, 0.5, 0]])
    np.testing.assert_array_equal(st2.corners, [1, 1, 1, 1, 0, 0, 0])


def test_st_float2_without_role_is_read(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    primvar(mesh, "st", Sdf.ValueTypeNames.Float2Array, UsdGeom.Tokens.vertex, [(i, 0) for i in range(5)])
    stage.Save()
    [st] = read_one(path).channels
    np.testing.assert_array_equal(st.values[:, 0], np.arange(5))


def test_primvar_count_mismatch(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying, [(0, 0)] * 6)
    stage.Save()
    with pytest.raises(MeshError, match="/m: primvar st: faceVarying primvar has 6 values for 7 face-vertices"):
        read_usd(path, notes=Notes(strict=True))
    notes = Notes()                                  # without --strict: the primvar is dropped, with a note
    assert read_usd(path, notes=notes)[0].channels == []
    assert notes.repairs == 1 and "the primvar is dropped" in notes.messages[-1]


def test_primvar_index_out_of_range(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying, [(0, 0)] * 2,
            [0, 1, 0, 1, 0, 1, 2])
    stage.Save()
    with pytest.raises(MeshError, match="primvar st: indices: entry 6 is 2, but there are 2 values"):
        read_usd(path, notes=Notes(strict=True))
    notes = Notes()
    assert read_usd(path, notes=notes)[0].channels == []
    assert notes.repairs == 1


def test_normals_primvar_preferred_over_attribute(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    mesh.CreateNormalsAttr(Vt.Vec3fArray([(1, 0, 0)] * 5))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    primvar(mesh, "normals", Sdf.ValueTypeNames.Normal3fArray, UsdGeom.Tokens.faceVarying,
            [(0, 0, 1), (0, 0, -1)], [0, 0, 0, 0, 1, 1, 1])
    stage.Save()
    m = read_one(path)
    np.testing.assert_array_equal(m.normals, [[0, 0, 1], [0, 0, -1]])
    np.testing.assert_array_equal(m.normal_corners, [0, 0, 0, 0, 1, 1, 1])


@pytest.mark.parametrize("interp, corners", [("vertex", INDICES), ("uniform", [0, 0, 0, 0, 1, 1, 1]),
                                             ("faceVarying", list(range(7)))])
def test_normals_attribute_with_interpolation(tmp_path, interp, corners):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    n = {"vertex": 5, "uniform": 2, "faceVarying": 7}[interp]
    values = np.zeros((n, 3), F32)
    values[:, 2] = 1
    values[:, 0] = np.arange(n) / 16
    mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(values))
    mesh.SetNormalsInterpolation(interp)
    stage.Save()
    m = read_one(path)
    np.testing.assert_array_equal(m.normals, values)
    np.testing.assert_array_equal(m.normal_corners, corners)


def test_display_color(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    pv = mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform)
    pv.Set(Vt.Vec3fArray([(1, 0, 0), (0, 0.5, 1)]))
    stage.Save()
    [c] = read_one(path).channels
    assert (c.name, c.kind) == ("displayColor", "color")
    np.testing.assert_array_equal(c.values, [[1, 0, 0], [0, 0.5, 1]])
    np.testing.assert_array_equal(c.corners, [0, 0, 0, 0, 1, 1, 1])


def material(stage, path):
    return UsdShade.Material.Define(stage, path)


def bind(prim, mat):
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(mat)


def test_geom_subsets_bound_to_two_materials(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage, counts=[4, 3, 3], indices=INDICES + [2, 4, 3])
    red, blue, base = (material(stage, f"/Looks/{n}") for n in ("red", "blue", "base"))
    bind(mesh.GetPrim(), base)
    for name, faces, mat in (("a", [1], red), ("b", [0], blue)):
        sub = UsdGeom.Subset.CreateGeomSubset(mesh, name, UsdGeom.Tokens.face, Vt.IntArray(faces),
                                              UsdShade.Tokens.materialBind)
        bind(sub.GetPrim(), mat)
    stage.Save()
    m = read_one(path)
    assert m.material_names == ["base", "red", "blue"]
    np.testing.assert_array_equal(m.material_ids, [2, 1, 0])        # face 2 is outside the subsets


def test_subsets_without_mesh_binding_get_default(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    sub = UsdGeom.Subset.CreateGeomSubset(mesh, "a", UsdGeom.Tokens.face, Vt.IntArray([1]),
                                          UsdShade.Tokens.materialBind)
    bind(sub.GetPrim(), material(stage, "/Looks/red"))
    stage.Save()
    m = read_one(path)
    assert m.material_names == ["red", "default"]
    np.testing.assert_array_equal(m.material_ids, [1, 0])


def test_material_names_unique_across_the_stage(tmp_path):
    stage, path = new_stage(tmp_path)
    a = define_mesh(stage, "/a/m")
    b = define_mesh(stage, "/b/m")
    bind(a.GetPrim(), material(stage, "/a/Looks/paint"))
    bind(b.GetPrim(), material(stage, "/b/Looks/paint"))
    stage.Save()
    ma, mb = read_usd(path)
    assert ma.material_names == ["paint"] and mb.material_names == ["b_Looks_paint"]


def test_subset_index_out_of_range(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    sub = UsdGeom.Subset.CreateGeomSubset(mesh, "a", UsdGeom.Tokens.face, Vt.IntArray([5]),
                                          UsdShade.Tokens.materialBind)
    bind(sub.GetPrim(), material(stage, "/Looks/red"))
    stage.Save()
    with pytest.raises(MeshError, match="/m/a: indices: entry 0 is 5, but there are 2 faces"):
        read_usd(path)


def test_left_handed_reverses_winding_and_corner_data(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    mesh.GetOrientationAttr().Set(UsdGeom.Tokens.leftHanded)
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying,
            [(i / 8, 0) for i in range(7)])
    mesh.CreateNormalsAttr(Vt.Vec3fArray([(0, 0, -1)] * 5))
    stage.Save()
    m = read_one(path)
    # (0 1 2 3) -> (0 3 2 1); (1 4 2) -> (1 2 4): first corner kept, the rest reversed
    np.testing.assert_array_equal(m.corners, [0, 3, 2, 1, 1, 2, 4])
    np.testing.assert_array_equal(m.channels[0].corners, [0, 3, 2, 1, 4, 6, 5])
    np.testing.assert_array_equal(m.channels[0].values[m.channels[0].corners, 0],
                                  np.array([0, 3, 2, 1, 4, 6, 5]) / 8)
    np.testing.assert_array_equal(m.normal_corners, m.corners)      # vertex normals follow the points


def test_hole_indices(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    mesh.GetHoleIndicesAttr().Set(Vt.IntArray([1]))
    stage.Save()
    np.testing.assert_array_equal(read_one(path).face_hidden, [False, True])


def test_units_and_up_axis(tmp_path):
    stage, path = new_stage(tmp_path)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    define_mesh(stage)
    stage.Save()
    m = read_one(path)
    assert (m.meters_per_unit, m.up_axis) == (0.01, "Z")
    stage, path = new_stage(tmp_path, "m.usda")
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    define_mesh(stage)
    stage.Save()
    assert (read_one(path).meters_per_unit, read_one(path).up_axis) == (1.0, "Y")


def test_parent_transform_baked(tmp_path):
    stage, path = new_stage(tmp_path)
    top = UsdGeom.Xform.Define(stage, "/top")
    top.AddTranslateOp().Set(Gf.Vec3d(10, 20, 30))
    mid = UsdGeom.Xform.Define(stage, "/top/mid")
    # row-vector matrix: 90 degrees about Z (x -> y, y -> -x) and scale 2
    mid.AddTransformOp().Set(Gf.Matrix4d(0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1))
    mesh = define_mesh(stage, "/top/mid/m")
    mesh.CreateNormalsAttr(Vt.Vec3fArray([(1, 0, 0)] * 5))
    mesh.CreateVelocitiesAttr(Vt.Vec3fArray([(24, 0, 0)] * 5))
    stage.Save()
    m = read_one(path)
    p = POINTS.astype(np.float64)
    want = np.stack([-2 * p[:, 1] + 10, 2 * p[:, 0] + 20, 2 * p[:, 2] + 30], 1).astype(F32)
    np.testing.assert_array_equal(m.positions, want)
    np.testing.assert_array_equal(m.normals, np.tile([0, 1, 0], (5, 1)))
    # 24 units per second at 24 time codes per second = 1 unit per frame; then rotated and scaled
    np.testing.assert_array_equal(m.velocities, np.tile([0, 2, 0], (5, 1)))
    np.testing.assert_array_equal(m.corners, INDICES)
    np.testing.assert_array_equal(m.transform, np.eye(4))


def test_mirroring_parent_keeps_faces_front(tmp_path):
    stage, path = new_stage(tmp_path)
    top = UsdGeom.Xform.Define(stage, "/top")
    top.AddScaleOp().Set(Gf.Vec3f(-1, 1, 1))
    define_mesh(stage, "/top/m")
    stage.Save()
    m = read_one(path)
    np.testing.assert_array_equal(m.positions[:, 0], -POINTS[:, 0])
    np.testing.assert_array_equal(m.corners, [0, 3, 2, 1, 1, 2, 4])


def test_time_sampled_points(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage)
    attr = mesh.GetPointsAttr()
    attr.Clear()
    for t in (1.0, 2.0, 3.0):
        attr.Set(Vt.Vec3fArray.FromNumpy(POINTS + F32(t)), t)
    stage.Save()
    frames = read_usd_frames(path)
    assert [t for t, _ in frames] == [1.0, 2.0, 3.0]
    for t, [m] in frames:
        np.testing.assert_array_equal(m.positions, POINTS + F32(t))
        np.testing.assert_array_equal(m.corners, INDICES)
    np.testing.assert_array_equal(read_one(path, time=2.0).positions, POINTS + F32(2))
    np.testing.assert_array_equal(read_one(path).positions, POINTS + F32(1))     # earliest sample


def test_time_sampled_transform_counts_as_frames(tmp_path):
    stage, path = new_stage(tmp_path)
    top = UsdGeom.Xform.Define(stage, "/top")
    op = top.AddTranslateOp()
    op.Set(Gf.Vec3d(0, 0, 0), 0.0)
    op.Set(Gf.Vec3d(0, 0, 4), 10.0)
    define_mesh(stage, "/top/m")
    stage.Save()
    frames = read_usd_frames(path)
    assert [t for t, _ in frames] == [0.0, 10.0]
    np.testing.assert_array_equal(frames[1][1][0].positions[:, 2], np.full(5, 4))


def test_static_stage_is_one_frame(tmp_path):
    stage, path = new_stage(tmp_path)
    define_mesh(stage)
    stage.SetStartTimeCode(7)
    stage.Save()
    [(t, [m])] = read_usd_frames(path)
    assert t == 7.0
    np.testing.assert_array_equal(m.positions, POINTS)


def test_invisible_inactive_and_guide_meshes_skipped(tmp_path):
    stage, path = new_stage(tmp_path)
    define_mesh(stage, "/keep")
    UsdGeom.Imageable(define_mesh(stage, "/hidden").GetPrim()).MakeInvisible()
    group = UsdGeom.Xform.Define(stage, "/group")
    define_mesh(stage, "/group/child")
    group.MakeInvisible()
    define_mesh(stage, "/off").GetPrim().SetActive(False)
    define_mesh(stage, "/guide").CreatePurposeAttr(UsdGeom.Tokens.guide)
    define_mesh(stage, "/render").CreatePurposeAttr(UsdGeom.Tokens.render)
    stage.Save()
    notes = Notes()
    assert [m.name for m in read_usd(path, notes=notes)] == ["/keep", "/render"]
    assert any("/guide: purpose 'guide' skipped" in n for n in notes.messages)


def test_instances_are_expanded(tmp_path):
    stage, path = new_stage(tmp_path)
    proto = stage.DefinePrim("/proto", "Xform")
    define_mesh(stage, "/proto/m")
    proto.SetSpecifier(Sdf.SpecifierClass)          # a class: not read on its own
    for i, name in enumerate(("a", "b")):
        x = UsdGeom.Xform.Define(stage, f"/{name}")
        x.AddTranslateOp().Set(Gf.Vec3d(5 * (i + 1), 0, 0))
        x.GetPrim().GetInherits().AddInherit("/proto")
        x.GetPrim().SetInstanceable(True)
    stage.Save()
    meshes = read_usd(path)
    assert [m.name for m in meshes] == ["/a/m", "/b/m"]
    np.testing.assert_array_equal(meshes[1].positions[:, 0], POINTS[:, 0] + 10)


def test_bad_indices_name_the_prim(tmp_path):
    stage, path = new_stage(tmp_path)
    define_mesh(stage, "/bad", indices=[0, 1, 2, 3, 1, 9, 2])
    stage.Save()
    with pytest.raises(MeshError, match="/bad: faceVertexIndices: entry 5 is 9, but there are 5 points"):
        read_usd(path)
    stage, path = new_stage(tmp_path, "b.usda")
    define_mesh(stage, "/bad", counts=[4, 4])
    stage.Save()
    with pytest.raises(MeshError, match="/bad: faceVertexCounts add up to 8 corners, but faceVertexIndices has 7"):
        read_usd(path)


def test_degenerate_faces_dropped_with_a_note(tmp_path):
    stage, path = new_stage(tmp_path)
    mesh = define_mesh(stage, counts=[4, 2, 3], indices=[0, 1, 2, 3, 0, 2, 1, 4, 2])
    primvar(mesh, "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying,
            [(i, 0) for i in range(9)])
    stage.Save()
    notes = Notes()
    m = read_usd(path, notes=notes)[0]
    np.testing.assert_array_equal(m.face_sizes, [4, 3])
    np.testing.assert_array_equal(m.corners, INDICES)
    np.testing.assert_array_equal(m.channels[0].corners, [0, 1, 2, 3, 6, 7, 8])
    assert any("/m: 1 face(s) with fewer than 3 corners: dropped" in n for n in notes.messages)
    with pytest.raises(MeshError, match="--strict"):
        read_usd(path, notes=Notes(strict=True))


def test_empty_stage(tmp_path):
    stage, path = new_stage(tmp_path)
    UsdGeom.Xform.Define(stage, "/x")
    stage.Save()
    with pytest.raises(MeshError, match="no visible meshes"):
        read_usd(path)


@pytest.mark.parametrize("ext", [".usdc", ".usd"])
def test_binary_crate(tmp_path, ext):
    stage, path = new_stage(tmp_path)
    define_mesh(stage)
    out = tmp_path / f"crate{ext}"
    stage.Export(str(out))
    np.testing.assert_array_equal(read_one(out).corners, INDICES)


def test_usdz(tmp_path):
    UsdUtils = pytest.importorskip("pxr.UsdUtils")
    stage, path = new_stage(tmp_path, "z.usdc")
    define_mesh(stage)
    stage.Save()
    out = tmp_path / "z.usdz"
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(path)), str(out))
    np.testing.assert_array_equal(read_one(out).positions, POINTS)


def test_unreadable_file(tmp_path):
    bad = tmp_path / "bad.usda"
    bad.write_text("#usda 1.0\n(\n this is not usd\n")
    with pytest.raises(MeshError, match="USD cannot open the file"):
        read_usd(bad)
    with pytest.raises(MeshError, match="no such file"):
        read_usd(tmp_path / "missing.usda")


def test_missing_usd_core_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pxr", None)
    with pytest.raises(MeshError, match=r"usd-core.*vrtools\[convert\]"):
        read_usd(tmp_path / "x.usda")
