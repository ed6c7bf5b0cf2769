"""Alembic (Ogawa) reader: hand-built bytes checked against the published layout, then archives
written by tests/convert/abc_writer.py read back (geometry checked by what it means: outward
fronts, exact UV pairs, known transforms, known sample times)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.merge import newell_normals
from vrtools.convert.readers.abc import ops_matrix, read_abc, read_abc_frames
from vrtools.convert.readers.abc_archive import (DATA_BIT, Archive, _Ogawa, parse_metadata,
                                                 parse_property_headers, parse_time_samplings)

from . import abc_writer as W

# A unit cube (Maya's pCube layout) with its faces counter-clockwise seen from outside...
CUBE_P = np.array([[-.5, -.5, .5], [.5, -.5, .5], [-.5, .5, .5], [.5, .5, .5],
                   [-.5, .5, -.5], [.5, .5, -.5], [-.5, -.5, -.5], [.5, -.5, -.5]], np.float32)
CUBE_CCW = [[0, 1, 3, 2], [2, 3, 5, 4], [4, 5, 7, 6], [6, 7, 1, 0], [1, 7, 5, 3], [6, 0, 2, 4]]
# ... and as Alembic stores them: clockwise (each face listed backwards)
CUBE_CW = [f[::-1] for f in CUBE_CCW]
CUBE_IDX = [i for f in CUBE_CW for i in f]
CUBE_COUNTS = [4] * 6


def u64(x: int) -> bytes:
    return struct.pack("<Q", x)


def outward(mesh) -> np.ndarray:
    """Per-face dot of the (Newell) front normal with the direction from the mesh centre."""
    n = newell_normals(mesh.positions, mesh.face_sizes, mesh.corners)
    starts = mesh.face_starts
    centre = np.array([mesh.positions[mesh.corners[s:s + k]].mean(axis=0)
                       for s, k in zip(starts, mesh.face_sizes)])
    return np.einsum("ij,ij->i", n, centre - mesh.positions.mean(axis=0))


# --- Ogawa container and Alembic headers on hand-built bytes ---------------------------------

def hand_file() -> bytes:
    """Header; a data block "hi" at 16; a group at 26 with [data "hi", empty group, empty data]."""
    body = u64(2) + b"hi" + u64(3) + u64(DATA_BIT | 16) + u64(0) + u64(DATA_BIT)
    return b"Ogawa\xff\x00\x01" + u64(26) + body


def test_ogawa_groups_and_data_on_hand_bytes():
    raw = hand_file()
    assert len(raw) == 58
    og = _Ogawa(raw, "hand.abc")
    assert og.root == 26
    kids = og.group(og.root, "root")
    assert kids.tolist() == [DATA_BIT | 16, 0, DATA_BIT]
    assert bytes(og.data(int(kids[0]), "k0")) == b"hi"
    assert og.group(int(kids[1]), "k1").size == 0            # offset 0: the empty group
    assert bytes(og.data(int(kids[2]), "k2")) == b""         # bit 63 alone: the empty data
    with pytest.raises(MeshError, match="expected a group"):
        og.group(int(kids[0]), "k0")
    with pytest.raises(MeshError, match="expected a data block"):
        og.data(26, "g")


@pytest.mark.parametrize("patch, message", [
    (lambda b: b[:40], "group at 26 claims 3 children"),                     # truncated group
    (lambda b: b[:16] + u64(99) + b[24:], "claims 99 bytes"),                # data size too big
    (lambda b: b[:8] + u64(10 ** 9) + b[16:], "beyond the end of the file"),  # root out of range
    (lambda b: b"Ogawb" + b[5:], "Ogawa header is missing"),
    (lambda b: b[:5] + b"\x00" + b[6:], "not closed by its writer"),
    (lambda b: b[:6] + b"\x00\x02" + b[8:], "unsupported Ogawa version 2"),
])
def test_ogawa_bad_bytes(patch, message):
    raw = patch(bytearray(hand_file()))
    with pytest.raises(MeshError, match=message) as err:
        og = _Ogawa(bytes(raw), "bad.abc")
        for k in og.group(og.root, "root"):
            if int(k) & DATA_BIT:
                og.data(int(k), "child")
    assert str(err.value).startswith("bad.abc: ")


def test_property_headers_on_hand_bytes():
    # "P": array (2), float32 (10), extent 3, 3 samples, time sampling 1, homogeneous, inline metadata
    info_p = 2 | (10 << 4) | 0x100 | 0x400 | (3 << 12) | (0xFF << 20)
    p = struct.pack("<I", info_p) + bytes([3, 1, 1]) + b"P" + bytes([20]) + b"interpretation=point"
    # ".selfBnds": scalar (1), float64 (11), extent 6, 5 samples, first/last changed 2 and 3,
    # metadata from the indexed table (entry 1)
    info_b = 1 | (11 << 4) | 0x200 | (6 << 12) | (1 << 20)
    b = struct.pack("<I", info_b) + bytes([5, 2, 3, 9]) + b".selfBnds"
    # ".geom": compound with inline metadata, 2-byte size hint
    info_g = 0 | (1 << 2) | (0xFF << 20)
    g = struct.pack("<I", info_g) + struct.pack("<H", 5) + b".geom" + struct.pack("<H", 22) + b"schema=AbcGeom_SubD_v1"
    children = np.array([100, 200, 300, DATA_BIT | 400], dtype=np.uint64)
    indexed = [{}, {"interpretation": "box"}]
    hp, hb, hg = parse_property_headers(p + b + g, children, indexed, "h.abc", "test")
    assert (hp.name, hp.kind, hp.pod, hp.extent, hp.num_samples, hp.time_sampling, hp.offset) == \
        ("P", "array", 10, 3, 3, 1, 100)
    assert (hp.first_changed, hp.last_changed, hp.meta) == (1, 2, {"interpretation": "point"})
    assert (hb.name, hb.kind, hb.pod, hb.extent, hb.num_samples, hb.first_changed, hb.last_changed,
            hb.time_sampling, hb.meta, hb.homogeneous) == \
        (".selfBnds", "scalar", 11, 6, 5, 2, 3, 0, {"interpretation": "box"}, False)
    assert [hb.stored_index(i) for i in range(5)] == [0, 0, 1, 2, 2]
    assert (hg.name, hg.kind, hg.offset, hg.meta) == (".geom", "compound", 300, {"schema": "AbcGeom_SubD_v1"})
    # the test writer encodes the same header for the same property
    w = W.Writer([(1 / 24, [1 / 24])])
    _, head = w._property(W.Array("P", "float32", 3, [np.full((1, 3), i) for i in range(3)], 1,
                                  {"interpretation": "point"}))
    assert head == p
    with pytest.raises(MeshError, match="refers to metadata 1"):
        parse_property_headers(b, children, [{}], "h.abc", "test")
    with pytest.raises(MeshError, match="truncated"):
        parse_property_headers(p[:-3], children, indexed, "h.abc", "test")


def test_time_samplings_and_metadata_on_hand_bytes():
    raw = (struct.pack("<IdI", 1, 1.0, 1) + struct.pack("<d", 0.0)
           + struct.pack("<IdI", 3, 1 / 24, 1) + struct.pack("<d", 1 / 24)
           + struct.pack("<IdI", 6, 1 / 24, 3) + struct.pack("<3d", 0.0, 0.25 / 24, 0.5 / 24)
           + struct.pack("<IdI", 3, W.ACYCLIC, 3) + struct.pack("<3d", 0.0, 0.1, 0.7))
    ident, uniform, cyclic, acyclic = parse_time_samplings(raw, "t.abc")
    assert (ident.kind, uniform.kind, cyclic.kind, acyclic.kind) == ("uniform", "uniform", "cyclic", "acyclic")
    np.testing.assert_allclose(uniform.sample_times(3), [1 / 24, 2 / 24, 3 / 24])
    np.testing.assert_allclose(cyclic.sample_times(5), np.array([0, .25, .5, 1, 1.25]) / 24)
    np.testing.assert_allclose(acyclic.sample_times(3), [0.0, 0.1, 0.7])
    with pytest.raises(MeshError, match="lists 3 times"):
        acyclic.sample_times(4, "P", "t.abc")
    with pytest.raises(MeshError, match="3 times do not fit"):
        parse_time_samplings(raw[:-4], "t.abc")
    with pytest.raises(MeshError, match="truncated entry"):
        parse_time_samplings(raw[:-30], "t.abc")
    assert parse_metadata("schema=AbcGeom_Xform_v3;schemaObjTitle=AbcGeom_Xform_v3:.xform") == \
        {"schema": "AbcGeom_Xform_v3", "schemaObjTitle": "AbcGeom_Xform_v3:.xform"}


def test_writer_layout_matches_the_spec(tmp_path):
    path = W.write_archive(tmp_path / "empty.abc", [])
    raw = path.read_bytes()
    assert raw[:8] == b"Ogawa\xff\x00\x01"
    root = struct.unpack_from("<Q", raw, 8)[0]
    assert struct.unpack_from("<Q", raw, root)[0] == 6 and root + 8 + 6 * 8 == len(raw)   # root last
    arc = Archive(path)
    assert arc.library_version == 10709 and arc.children(arc.top) == []
    assert arc.metadata == {"_ai_Application": "vrtools tests"}
    with pytest.raises(MeshError, match="no polygon meshes"):
        read_abc(path)


# --- meshes ----------------------------------------------------------------------------------

def cube(**kw) -> W.Obj:
    # facevarying indexed UVs: each face's corners get the unit square's corners, listed in the
    # file's (clockwise) corner order
    uv_vals = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    uv_idx = [3, 2, 1, 0] * 6                     # CCW corner k got square corner k; reversed
    # facevarying (not indexed) normals: the outward axis of each face
    axes = np.array([[0, 0, 1], [0, 1, 0], [0, 0, -1], [0, -1, 0], [1, 0, 0], [-1, 0, 0]], np.float32)
    normals = np.repeat(axes, 4, axis=0)
    return W.polymesh("pCubeShape1", CUBE_P, CUBE_IDX, CUBE_COUNTS,
                      uv=W.geom_param("uv", uv_vals, "fvr", indices=uv_idx),
                      normals=W.geom_param("N", normals, "fvr"), **kw)


def test_cube_with_uvs_and_normals(tmp_path):
    path = W.write_archive(tmp_path / "cube.abc", [W.xform("pCube1", None, [cube()])])
    [mesh] = read_abc(path)
    assert mesh.name == "/pCube1/pCubeShape1"
    np.testing.assert_array_equal(mesh.positions, CUBE_P)
    np.testing.assert_array_equal(mesh.face_sizes, CUBE_COUNTS)
    # clockwise (a, b, c, d) comes back as (a, d, c, b): counter-clockwise, first corner kept
    expected = [[f[0], f[3], f[2], f[1]] for f in CUBE_CW]
    np.testing.assert_array_equal(mesh.corners.reshape(6, 4), expected)
    assert (outward(mesh) > 0).all()                      # every front faces out
    # each corner keeps its own UV: CCW corner k of each original face has square corner k
    [ch] = mesh.channels
    assert ch.name == "uv" and ch.kind == "uv"
    uv = ch.values[ch.corners].reshape(6, 4, 3)
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    for f in range(6):
        got = {int(v): tuple(t) for v, t in zip(mesh.corners.reshape(6, 4)[f], uv[f])}
        assert got == {v: tuple(square[k]) for k, v in enumerate(CUBE_CCW[f])}
    # per-corner normals agree with the faces' fronts
    fn = newell_normals(mesh.positions, mesh.face_sizes, mesh.corners)
    n = mesh.normals[mesh.normal_corners].reshape(6, 4, 3)
    np.testing.assert_allclose(n, np.repeat(fn[:, None, :], 4, axis=1), atol=1e-6)
    assert mesh.material_ids is None and mesh.velocities is None


def test_cube_converts_to_vrmesh(tmp_path):
    from vrtools.convert.pipeline import convert
    from vrtools.vray.vrmesh import read_vrmesh
    path = W.write_archive(tmp_path / "cube.abc", [cube()])
    result = convert([str(path)], str(tmp_path / "cube.vrmesh"))
    assert (result.triangles, result.vertices, result.map_channels) == (12, 8, 1)
    tri = read_vrmesh(str(tmp_path / "cube.vrmesh")).mesh(0)
    p = tri.positions[tri.faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.einsum("ij,ij->i", n, p.mean(axis=1)) > 0).all()   # triangles face out too


def test_vertex_scope_uv_velocities_and_arbitrary_params(tmp_path):
    uv = CUBE_P[:, :2] + 0.5                               # one UV per point
    vel = np.tile([[24.0, 0.0, 0.0]], (8, 1))               # 24 units per second
    arb = [W.geom_param("map2", uv * 2, "fvr", indices=CUBE_IDX),     # indexed facevarying
           W.geom_param("Cd", np.ones((8, 3)), "vtx"),
           W.geom_param("notuv", uv, "vtx", meta={"notUV": "1"})]
    mesh_obj = W.polymesh("m", [CUBE_P, CUBE_P + 1], CUBE_IDX, CUBE_COUNTS, ts=1,
                          uv=W.geom_param("uv", uv, "vtx"), velocities=vel, arb=arb)
    path = W.write_archive(tmp_path / "v.abc", [mesh_obj], [(1 / 48, [0.0])])   # 48 fps
    notes = Notes()
    [mesh] = read_abc(path, notes=notes)
    uvch, map2 = mesh.channels
    assert (uvch.name, map2.name) == ("uv", "map2")
    np.testing.assert_allclose(uvch.values[uvch.corners, :2], uv[mesh.corners])   # vertex scope
    np.testing.assert_allclose(map2.values[map2.corners, :2], 2 * uv[mesh.corners])
    np.testing.assert_allclose(mesh.velocities, np.tile([[0.5, 0, 0]], (8, 1)))    # 24 / 48 per frame
    assert any("Cd: arbitrary geometry parameter ignored" in n for n in notes.messages)
    assert any("notuv: arbitrary geometry parameter ignored" in n for n in notes.messages)


def test_velocities_without_frame_rate_assume_24_fps(tmp_path):
    path = W.write_archive(tmp_path / "v.abc", [
        W.polymesh("m", CUBE_P, CUBE_IDX, CUBE_COUNTS, velocities=np.tile([[48.0, 0, 0]], (8, 1)))])
    notes = Notes()
    [mesh] = read_abc(path, notes=notes)
    np.testing.assert_allclose(mesh.velocities[:, 0], 2.0)
    assert any("24 fps assumed" in n for n in notes.messages)


def test_animated_mesh_three_samples_three_frames(tmp_path):
    frames_p = np.stack([CUBE_P + [i, 0, 0] for i in range(3)])
    path = W.write_archive(tmp_path / "anim.abc", [W.polymesh("m", frames_p, CUBE_IDX, CUBE_COUNTS, ts=1)],
                           [(1 / 24, [1 / 24])])
    frames = read_abc_frames(path)
    assert [t for t, _ in frames] == pytest.approx([1 / 24, 2 / 24, 3 / 24])
    for i, (_, [mesh]) in enumerate(frames):
        np.testing.assert_allclose(mesh.positions, frames_p[i])
    # between samples: the floor sample; before the first: sample 0
    np.testing.assert_allclose(read_abc(path, time=2.5 / 24)[0].positions, frames_p[1])
    np.testing.assert_allclose(read_abc(path, time=-1.0)[0].positions, frames_p[0])
    np.testing.assert_allclose(read_abc(path, time=99.0)[0].positions, frames_p[2])

    from vrtools.convert.pipeline import convert
    result = convert([str(path)], str(tmp_path / "anim.vrmesh"))
    assert result.frames == 3


def test_repeated_samples_and_acyclic_times(tmp_path):
    # samples A A B C C: stored once each (first changed 2, last changed 3)
    a, b, c = CUBE_P, CUBE_P * 2, CUBE_P * 3
    pts = np.stack([a, a, b, c, c])
    times = [0.0, 0.1, 0.15, 0.4, 1.0]
    path = W.write_archive(tmp_path / "rep.abc", [W.polymesh("m", pts, CUBE_IDX, CUBE_COUNTS, ts=1)],
                           [(W.ACYCLIC, times)])
    arc = Archive(path)
    [obj] = arc.children(arc.top)
    p = arc.compound(arc.properties(obj)[".geom"], obj.path)["P"]
    assert (p.num_samples, p.first_changed, p.last_changed) == (5, 2, 3)
    frames = read_abc_frames(path)
    assert [t for t, _ in frames] == pytest.approx(times)
    for (_, [mesh]), want in zip(frames, [a, a, b, c, c]):
        np.testing.assert_allclose(mesh.positions, want)


def test_cyclic_sampling(tmp_path):
    pts = np.stack([CUBE_P + [i, 0, 0] for i in range(4)])
    # two samples per frame: shutter open and half a frame later
    path = W.write_archive(tmp_path / "cyc.abc", [W.polymesh("m", pts, CUBE_IDX, CUBE_COUNTS, ts=1)],
                           [(1 / 24, [1 / 24, 1.5 / 24])])
    frames = read_abc_frames(path)
    assert [t for t, _ in frames] == pytest.approx(np.array([1, 1.5, 2, 2.5]) / 24)
    np.testing.assert_allclose(frames[3][1][0].positions, pts[3])


# --- transforms ------------------------------------------------------------------------------

def test_xform_ops_compose_first_op_outermost():
    # translate(1,2,3) * rotate 90 about z * scale 2: the point (1,0,0) -> (2,0,0) -> (0,2,0) -> (1,4,3)
    ops = np.array([W.TRANSLATE, W.ROTATE, W.SCALE], np.uint8)
    vals = np.array([1, 2, 3, 0, 0, 1, 90, 2, 2, 2], float)
    m = ops_matrix(ops, vals)
    np.testing.assert_allclose(m @ [1, 0, 0, 1], [1, 4, 3, 1], atol=1e-12)
    # rotateX 90 maps +y to +z (right-handed); rotateY 90 maps +z to +x
    np.testing.assert_allclose(ops_matrix(np.array([W.ROTATE_X], np.uint8), np.array([90.0])) @ [0, 1, 0, 1],
                               [0, 0, 1, 1], atol=1e-12)
    np.testing.assert_allclose(ops_matrix(np.array([W.ROTATE_Y], np.uint8), np.array([90.0])) @ [0, 0, 1, 1],
                               [1, 0, 0, 1], atol=1e-12)
    # a matrix op is Imath's row-major, row-vector matrix: translation in the last row
    row_major = np.eye(4)
    row_major[3, :3] = [5, 6, 7]
    np.testing.assert_allclose(ops_matrix(np.array([W.MATRIX], np.uint8), row_major.reshape(-1)) @ [0, 0, 0, 1],
                               [5, 6, 7, 1])
    with pytest.raises(MeshError, match="channel values"):
        ops_matrix(ops, vals[:-1])
    with pytest.raises(MeshError, match="unknown xform op"):
        ops_matrix(np.array([7 << 4], np.uint8), np.zeros(3))


def hierarchy(inherits: bool = True, mirror: bool = False) -> list[W.Obj]:
    row_major = np.eye(4)
    row_major[3, :3] = [0, 0, 10]                         # child: translate z by 10
    child_ops = [(W.MATRIX, row_major.reshape(-1))]
    if mirror:
        child_ops.append((W.SCALE, [-1, 1, 1]))
    child = W.xform("child", child_ops, [cube()], inherits=inherits)
    return [W.xform("parent", [(W.TRANSLATE, [1, 2, 3]), (W.ROTATE_Z, [90]), (W.SCALE, [2, 2, 2])], [child])]


def test_xform_hierarchy_baked(tmp_path):
    path = W.write_archive(tmp_path / "x.abc", hierarchy())
    [mesh] = read_abc(path)
    # p -> child: p + (0,0,10) -> parent: scale 2, rotate z 90 ((x,y) -> (-y,x)), translate (1,2,3)
    q = CUBE_P.astype(float) + [0, 0, 10]
    want = np.stack([-2 * q[:, 1] + 1, 2 * q[:, 0] + 2, 2 * q[:, 2] + 3], axis=1)
    np.testing.assert_allclose(mesh.positions, want, atol=1e-5)
    assert (outward(mesh) > 0).all()
    # normals follow the rotation (scale is uniform)
    fn = newell_normals(mesh.positions, mesh.face_sizes, mesh.corners)
    np.testing.assert_allclose(mesh.normals[mesh.normal_corners].reshape(6, 4, 3)[:, 0], fn, atol=1e-6)


def test_xform_hierarchy_per_object(tmp_path):
    path = W.write_archive(tmp_path / "x.abc", hierarchy())
    [mesh] = read_abc(path, per_object=True)
    np.testing.assert_array_equal(mesh.positions, CUBE_P)
    np.testing.assert_allclose(mesh.transform @ [0.5, 0, 0, 1], [1, 3, 23, 1], atol=1e-12)


def test_xform_not_inheriting_and_mirrored(tmp_path):
    [mesh] = read_abc(W.write_archive(tmp_path / "x.abc", hierarchy(inherits=False)))
    np.testing.assert_allclose(mesh.positions, CUBE_P + [0, 0, 10], atol=1e-6)   # the parent is ignored
    [mirrored] = read_abc(W.write_archive(tmp_path / "m.abc", hierarchy(mirror=True)))
    assert (outward(mirrored) > 0).all()                   # the mirror reverses the winding back


def test_xform_vals_as_array_property(tmp_path):
    """More than 255 channels do not fit a scalar's 8-bit extent: Alembic then writes .vals as an
    array property; the reader takes either."""
    obj = W.xform("x", [(W.TRANSLATE, [1, 2, 3])], [cube()])
    xf = obj.props[0].props
    xf[2] = W.Array(".vals", "float64", 1, [np.array([1.0, 2.0, 3.0])])
    [mesh] = read_abc(W.write_archive(tmp_path / "xa.abc", [obj]))
    np.testing.assert_allclose(mesh.positions, CUBE_P + [1, 2, 3])


def test_animated_xform_makes_frames(tmp_path):
    obj = W.xform("x", [(W.TRANSLATE, [0, 0, 0])], [cube()], ts=1, val_samples=[[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    path = W.write_archive(tmp_path / "ax.abc", [obj], [(1 / 24, [0.0])])
    frames = read_abc_frames(path)
    assert len(frames) == 3
    np.testing.assert_allclose(frames[2][1][0].positions, CUBE_P + [2, 0, 0])


# --- face sets, sub-d, visibility ------------------------------------------------------------

def test_face_sets_become_material_ids(tmp_path):
    mesh_obj = cube(children=[W.face_set("top_bottom", [1, 3]), W.face_set("sides", [0, 2])])
    path = W.write_archive(tmp_path / "fs.abc", [mesh_obj], indexed_meta=True)
    [mesh] = read_abc(path)
    assert mesh.material_names == ["top_bottom", "sides", "default"]
    np.testing.assert_array_equal(mesh.material_ids, [1, 0, 1, 0, 2, 2])
    # the face ids survive triangulation in the converted mesh
    from vrtools.convert.pipeline import convert
    result = convert([str(path)], str(tmp_path / "fs.vrmesh"))
    assert result.materials == 3


def test_face_set_out_of_range(tmp_path):
    path = W.write_archive(tmp_path / "fs.abc", [cube(children=[W.face_set("bad", [6])])])
    with pytest.raises(MeshError, match=r"bad: \.faces: entry 0 is 6, but there are 6 faces"):
        read_abc(path)


def test_subd_is_read_as_its_cage_and_hidden_objects_are_skipped(tmp_path):
    subd = W.polymesh("s", CUBE_P, CUBE_IDX, CUBE_COUNTS, subd=True)
    subd.props[0].props.append(W.Array(".holes", "int32", 1, [np.array([2], np.int32)]))
    hidden = W.polymesh("h", CUBE_P + 5, CUBE_IDX, CUBE_COUNTS, visible=0)
    cam = W.Obj("cam", {"schema": "AbcGeom_Camera_v1"})
    notes = Notes()
    [mesh] = read_abc(W.write_archive(tmp_path / "s.abc", [subd, hidden, cam]), notes=notes)
    assert mesh.name == "/s" and mesh.face_count == 6
    np.testing.assert_array_equal(mesh.face_hidden, [False, False, True, False, False, False])
    assert any("control cage" in n for n in notes.messages)
    assert any("/h: hidden" in n for n in notes.messages)
    assert any("Camera objects are not read" in n for n in notes.messages)


def test_small_faces_dropped_with_note(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    path = W.write_archive(tmp_path / "t.abc", [W.polymesh("t", pts, [2, 1, 0, 0, 1], [3, 2])])
    notes = Notes()
    [mesh] = read_abc(path, notes=notes)
    assert mesh.face_count == 1 and mesh.corners.tolist() == [2, 0, 1]
    assert any("fewer than 3 corners" in n for n in notes.messages)


def test_explicit_dimensions_are_checked(tmp_path):
    obj = W.polymesh("m", CUBE_P, CUBE_IDX, CUBE_COUNTS)
    obj.props[0].props[0].explicit_dims = True              # P with its u64 dimensions block
    [mesh] = read_abc(W.write_archive(tmp_path / "d.abc", [obj]))
    np.testing.assert_array_equal(mesh.positions, CUBE_P)


# --- bad files -------------------------------------------------------------------------------

def test_hdf5_and_foreign_files(tmp_path):
    h5 = tmp_path / "old.abc"
    h5.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    with pytest.raises(MeshError, match="HDF5 Alembic is not supported; re-export as Ogawa"):
        read_abc(h5)
    txt = tmp_path / "text.abc"
    txt.write_text("not alembic at all, but long enough")
    with pytest.raises(MeshError, match=r"text\.abc: not an Alembic file"):
        read_abc(txt)
    tiny = tmp_path / "tiny.abc"
    tiny.write_bytes(b"Oga")
    with pytest.raises(MeshError, match="shorter than the 16-byte"):
        read_abc(tiny)
    with pytest.raises(MeshError, match="no such file"):
        read_abc(tmp_path / "missing.abc")


def test_bad_topology(tmp_path):
    bad_index = W.polymesh("m", CUBE_P, [0, 1, 8], [3])
    with pytest.raises(MeshError, match=r"\.faceIndices: entry 2 is 8, but there are 8 points"):
        read_abc(W.write_archive(tmp_path / "a.abc", [bad_index]))
    bad_counts = W.polymesh("m", CUBE_P, [0, 1, 2], [4])
    with pytest.raises(MeshError, match="add up to 4 corners"):
        read_abc(W.write_archive(tmp_path / "b.abc", [bad_counts]))
    short_uv = cube()
    short_uv.props[0].props[4] = W.geom_param("uv", np.zeros((5, 2)), "vtx")
    short = W.write_archive(tmp_path / "c.abc", [short_uv])
    with pytest.raises(MeshError, match="vertex parameter has 5 values for 8 points"):
        read_abc(short, notes=Notes(strict=True))
    notes = Notes()                                  # without --strict: the UVs are dropped, with a note
    assert read_abc(short, notes=notes)[0].channels == []
    assert notes.repairs == 1 and "the parameter is dropped" in notes.messages[-1]


def test_truncated_and_corrupted_files_raise_mesh_errors(tmp_path):
    """Every truncation and many byte flips end in a MeshError or a valid mesh, never another
    exception and never an unvalidated mesh."""
    good = W.write_archive(tmp_path / "good.abc", hierarchy() + [cube(children=[W.face_set("fs", [0])])]).read_bytes()
    bad = tmp_path / "bad.abc"
    rng = np.random.default_rng(7)
    cuts = list(range(16, len(good), max(1, len(good) // 150)))
    flips = [(int(rng.integers(16, len(good))), int(rng.integers(0, 256))) for _ in range(150)]
    errors = 0
    for k, case in enumerate(cuts + flips):
        raw = bytearray(good)
        if isinstance(case, tuple):
            raw[case[0]] = case[1]
        else:
            raw = raw[:case]
        bad.write_bytes(bytes(raw))
        try:
            for mesh in read_abc(bad):
                mesh.validate()
        except MeshError as exc:
            assert str(exc).startswith(f"{bad}: ")
            errors += 1
    assert errors >= len(cuts)                             # every truncation is refused


def test_fps_option_converts_velocities_without_a_frame_time(tmp_path):
    """--fps 12: 48 units/s become 4 units per frame in the .vrmesh, and nothing is 'assumed'."""
    from click.testing import CliRunner
    from vrtools.cli import main
    from vrtools.convert.pipeline import ConvertOptions, read_meshes
    from vrtools.vray.vrmesh import read_vrmesh
    path = W.write_archive(tmp_path / "v.abc", [
        W.polymesh("m", CUBE_P, CUBE_IDX, CUBE_COUNTS, velocities=np.tile([[48.0, 0, 0]], (8, 1)))])
    notes = Notes()
    [[mesh]] = read_meshes(str(path), ConvertOptions(fps=12.0), notes=notes)
    np.testing.assert_allclose(mesh.velocities[:, 0], 4.0)
    assert not any("fps assumed" in n for n in notes.messages)
    out = tmp_path / "v.vrmesh"
    r = CliRunner().invoke(main, ["convert", str(path), str(out), "--fps", "12", "-q"])
    assert r.exit_code == 0, r.output
    vel = read_vrmesh(str(out)).mesh().velocities
    np.testing.assert_allclose(np.asarray(vel)[:, 0], 4.0, rtol=1e-6)
