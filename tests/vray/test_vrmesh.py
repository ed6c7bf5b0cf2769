"""The .vrmesh reader and writer (vrtools.vray.vrmesh): the ply2vrmesh corpus files read back as
their sources, and what the writer produces reads back exactly, through the library reader and
through an independent reader written from the format document (vrmesh_spec_reader)."""

from __future__ import annotations

import math
import re
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

from vrtools.vray.mesh import MapChannel, MeshError, TriMesh
from vrtools.vray.vrmesh import (VrmeshNames, encode_vrmesh, parse_exporter_info, parse_vrmesh, read_vrmesh,
                                    write_vrmesh)

from . import vrmesh_spec_reader as spec

VRMESH_CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "corpus" / "vrmesh"
needs_vrmesh_corpus = pytest.mark.skipif(not VRMESH_CORPUS.is_dir(), reason="../shared/corpus/vrmesh is absent")
CORPUS_FILES = sorted(VRMESH_CORPUS.glob("*.vrmesh")) if VRMESH_CORPUS.is_dir() else []


# ------------------------------------------------------------------ tiny source parsers (tests only)

def parse_obj(path: Path) -> list[dict]:
    """Triangles of an OBJ, polygons fan-split from their first corner as ply2vrmesh does:
    corner positions, UVs (w = 0), normals, the usemtl index (order of first use), the `s` group."""
    v, vt, vn, mtls, out = [], [], [], [], []
    mtl, sg = 0, 0
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        if parts[0] == "v":
            v.append(tuple(float(x) for x in parts[1:4]))
        elif parts[0] == "vt":
            vt.append((float(parts[1]), float(parts[2]), 0.0))
        elif parts[0] == "vn":
            vn.append(tuple(float(x) for x in parts[1:4]))
        elif parts[0] == "usemtl":
            if parts[1] not in mtls:
                mtls.append(parts[1])
            mtl = mtls.index(parts[1])
        elif parts[0] == "s":
            sg = 0 if parts[1] == "off" else int(parts[1])
        elif parts[0] == "f":
            refs = [(p.split("/") + ["", ""])[:3] for p in parts[1:]]
            for a, b in ((refs[i], refs[i + 1]) for i in range(1, len(refs) - 1)):
                corners = (refs[0], a, b)
                out.append({"pos": tuple(v[int(c[0]) - 1] for c in corners),
                            "uv": tuple(vt[int(c[1]) - 1] for c in corners) if corners[0][1] else None,
                            "normals": tuple(vn[int(c[2]) - 1] for c in corners) if corners[0][2] else None,
                            "mtl": mtl, "sg": sg})
    return out


def parse_ascii_ply(path: Path) -> tuple[list[tuple], list[tuple], list[tuple]]:
    """(positions, colours as 0..1 floats, triangles) of a small ASCII PLY with x y z red green blue."""
    lines = path.read_text().splitlines()
    nv = int(next(ln for ln in lines if ln.startswith("element vertex")).split()[2])
    body = lines[lines.index("end_header") + 1:]
    verts = [[float(x) for x in ln.split()] for ln in body[:nv]]
    faces = [tuple(int(x) for x in ln.split()[1:]) for ln in body[nv:] if ln.strip()]
    return [tuple(r[:3]) for r in verts], [tuple(c / 255.0 for c in r[3:6]) for r in verts], faces


def _vectors(text: str) -> list[tuple]:
    return [tuple(float(x) for x in m.split(",")) for m in re.findall(r"Vector\(([^()]*)\)", text)]


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.replace(" ", "").split(",") if x]


def parse_static_mesh(path: Path) -> dict:
    """The GeomStaticMesh of a small .vrscene: vertices, faces, normals, faceNormals, map channels, ids."""
    text = path.read_text()

    def param(name: str) -> str:
        return re.search(rf"\b{name}=(.*?);\n", text, re.S).group(1)

    channels = re.findall(r"List\((\d+),\s*ListVector\(((?:\s*Vector\([^()]*\),?)*)\),\s*ListInt\(([^()]*)\)\)",
                          param("map_channels"))
    return {
        "vertices": _vectors(param("vertices")), "faces": _ints(param("faces")[8:-1]),
        "normals": _vectors(param("normals")), "faceNormals": _ints(param("faceNormals")[8:-1]),
        "channels": [(int(k), _vectors(vals), _ints(idx)) for k, vals, idx in channels],
        "names": re.findall(r'"([^"]*)"', param("map_channels_names")),
        "face_mtlIDs": _ints(param("face_mtlIDs")[8:-1]),
    }


def corners(values: np.ndarray, faces: np.ndarray) -> list[tuple]:
    """Per triangle, its three corner values as tuples of floats."""
    return [tuple(map(tuple, tri)) for tri in values[faces].tolist()]


def triangle_rows(m: TriMesh) -> np.ndarray:
    """One float64 row per triangle with everything a renderer sees at it (float32 and int32 are
    exact in float64); rows sorted so that two meshes with the same triangles compare equal."""
    cols = [m.positions[m.faces].reshape(-1, 9).astype(np.float64)]
    if m.normals is not None:
        cols.append(m.normals[m.normal_faces].reshape(-1, 9))
    for ch in m.channels:
        cols.append(ch.values[ch.corners].reshape(-1, 9))
    for arr in (m.material_ids, m.smoothing_groups, m.edge_visibility):
        if arr is not None:
            cols.append(arr.reshape(-1, 1))
    if m.velocities is not None:
        cols.append(m.velocities[m.faces].reshape(-1, 9))
    rows = np.concatenate(cols, axis=1).astype(np.float64)
    return rows[np.lexsort(rows.T[::-1])]


def spec_rows(frame: list[dict]) -> np.ndarray:
    """The same rows from the independent reader's geometry voxels (voxel flag 1)."""
    rows = []
    for vox in frame:
        if vox["flags"] != 1:
            continue
        for t in spec.triangles(vox):
            row = [x for c in t["pos"] for x in c]
            if "normals" in t:
                row += [x for c in t["normals"] for x in c]
            for k in sorted(t.get("maps", {})):
                row += [x for c in t["maps"][k] for x in c]
            if "mtl" in t:
                row += [t["mtl"], t["smoothing"], t["edges"]]
            if "velocity" in t:
                row += [x for c in t["velocity"] for x in c]
            rows.append(row)
    arr = np.array(rows, dtype=np.float64)
    return arr[np.lexsort(arr.T[::-1])]


# ----------------------------------------------------------------------------- generated meshes

def grid_mesh(n: int = 200, seed: int = 1) -> TriMesh:
    """An n x n quad grid with bumps, UVs, per-corner normals with their own topology, two named
    materials, smoothing groups, edge visibility and velocities."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(n + 1) / n, np.arange(n + 1) / n)
    pos = np.c_[x.ravel(), y.ravel(), 0.05 * rng.random(x.size)].astype(np.float32)
    i = (np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]).ravel()
    faces = np.empty((2 * i.size, 3), dtype=np.int32)
    faces[0::2] = np.c_[i, i + 1, i + n + 2]
    faces[1::2] = np.c_[i, i + n + 2, i + n + 1]
    t = faces.shape[0]
    normals = rng.normal(size=(3 * t // 2, 3)).astype(np.float32)
    normal_faces = rng.integers(0, normals.shape[0], size=(t, 3)).astype(np.int32)
    uv = MapChannel("uvmain", (rng.random((pos.shape[0], 3)) * [1, 1, 0]).astype(np.float32), faces.copy())
    centroid_x = pos[faces][:, :, 0].mean(axis=1)
    return TriMesh(positions=pos, faces=faces, normals=normals, normal_faces=normal_faces, channels=[uv],
                   material_ids=(centroid_x > 0.5).astype(np.int32), material_names=["oak", "brushed steel"],
                   smoothing_groups=(np.arange(t) % 5).astype(np.int32),
                   edge_visibility=np.where(np.arange(t) % 2 == 0, 3, 6).astype(np.int32),
                   velocities=rng.normal(size=pos.shape).astype(np.float32))


def soup_mesh(t: int, seed: int = 2) -> TriMesh:
    """``t`` random unshared triangles (every triangle distinct)."""
    rng = np.random.default_rng(seed)
    pos = rng.random((3 * t, 3)).astype(np.float32) * 10
    return TriMesh(positions=pos, faces=np.arange(3 * t, dtype=np.int32).reshape(t, 3))


def one_triangle() -> TriMesh:
    return TriMesh(positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
                   faces=np.array([[0, 1, 2]], np.int32),
                   normals=np.array([[0, 0, 1]], np.float32), normal_faces=np.zeros((1, 3), np.int32),
                   channels=[MapChannel("map1", np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
                                        np.array([[0, 1, 2]], np.int32))],
                   material_ids=np.array([7], np.int32), material_names=[""] * 7 + ["glass"])


# ---------------------------------------------------------------------------------- corpus files

@needs_vrmesh_corpus
@pytest.mark.parametrize("path", CORPUS_FILES, ids=lambda p: p.name)
def test_corpus_file_reads_verifies_and_both_readers_agree(path: Path) -> None:
    vf = read_vrmesh(path)                         # verify=True: a bad checksum raises
    ref = spec.read(path)
    assert vf.version == ref["version"] == 0x1000
    assert vf.frame_count == len(ref["frames"]) >= 1
    for fr, ref_frame in zip(vf.frames, ref["frames"]):
        assert len(fr.voxels) == len(ref_frame)
        for vox, rv in zip(fr.voxels, ref_frame):
            assert vox.offset == rv["offset"] and vox.flags == rv["flags"]
            assert [c.channel_id for c in vox.channels] == [c["id"] for c in rv["channels"]]
            for ch, rc in zip(vox.channels, rv["channels"]):
                assert ch.data == rc["data"]
                assert rc["checksum"] == rc["stored_checksum"] == ch.stored_checksum
        assert fr.preview_voxel is fr.voxels[-1] and fr.preview_voxel.flags == 2
        assert fr.geometry_voxels and all(v.flags == 1 for v in fr.voxels[:-1])
        mesh = vf.mesh(fr.index)
        assert mesh.triangle_count == sum(v["channels"][1]["count"] for v in ref_frame if v["flags"] == 1)
        assert spec_rows(ref_frame).shape[0] == mesh.triangle_count
        assert vf.preview(fr.index).triangle_count == fr.preview_voxel.face_count


@needs_vrmesh_corpus
def test_positions_are_object_space_not_relative_to_the_voxel() -> None:
    # grid.vrmesh: every voxel's own positions span exactly its bbox (an offset from bbox min
    # would start at 0 in every voxel)
    vf = read_vrmesh(VRMESH_CORPUS / "grid.vrmesh")
    mins = set()
    for vox in vf.frames[0].geometry_voxels:
        pos = np.frombuffer(vox.channel(0).data, "<f4").reshape(-1, 3)
        np.testing.assert_array_equal(pos.min(axis=0), vox.bbox[0])
        np.testing.assert_array_equal(pos.max(axis=0), vox.bbox[1])
        mins.add(tuple(vox.bbox[0].tolist()))
    assert len(mins) == len(vf.frames[0].geometry_voxels) > 1


@needs_vrmesh_corpus
def test_cube_matches_cube_obj() -> None:
    src = parse_obj(VRMESH_CORPUS / "cube.obj")
    vf = read_vrmesh(VRMESH_CORPUS / "cube.vrmesh")
    m = vf.mesh()
    assert m.triangle_count == len(src) == 12 and m.positions.shape == (8, 3)
    assert set(map(tuple, m.positions.tolist())) == {p for t in src for p in t["pos"]}
    (uv,) = m.channels
    assert uv.name == "uvmap1" and uv.kind == "uv"
    got = sorted(zip(corners(m.positions, m.faces), corners(uv.values, uv.corners),
                     corners(m.normals, m.normal_faces), m.material_ids.tolist()))
    want = sorted((t["pos"], t["uv"], t["normals"], t["mtl"]) for t in src)
    assert got == want
    assert sorted(set(m.material_ids.tolist())) == [0, 1] and m.material_ids.tolist().count(0) == 4
    assert sorted(m.edge_visibility.tolist()) == [3] * 6 + [6] * 6      # 6 quads split in two
    s = vf.summary()
    assert (s["frames"], s["voxels"], s["faces"], s["vertices"], s["preview_faces"]) == (1, 1, 12, 8, 12)
    assert s["bbox"] == [[0, 0, 0], [1, 1, 1]]
    assert [c["name"] for c in s["map_channels"]] == ["uvmap1"] and s["shader_sets"] == ["default"]
    assert s["exporter_info"].startswith("Exporter build date: Oct  7 2014;Exporter command line: ")


@needs_vrmesh_corpus
def test_sg_smoothing_groups() -> None:
    src = parse_obj(VRMESH_CORPUS / "sg.obj")
    m = read_vrmesh(VRMESH_CORPUS / "sg.vrmesh").mesh()
    assert sorted(zip(corners(m.positions, m.faces), m.smoothing_groups.tolist())) == \
        sorted((t["pos"], t["sg"]) for t in src)
    assert m.smoothing_groups.tolist() == [3, 5, 0]
    assert m.edge_visibility.tolist() == [7, 7, 7] and m.material_ids.tolist() == [0, 0, 0]


@needs_vrmesh_corpus
def test_tri_vertex_colours_from_ply() -> None:
    pos, cols, faces = parse_ascii_ply(VRMESH_CORPUS / "tri.ply")
    vf = read_vrmesh(VRMESH_CORPUS / "tri.vrmesh")
    m = vf.mesh()
    (col,) = m.channels
    assert col.kind == "color" and vf.map_channel_info()[0] == {"index": 0, "name": "colors0", "kind": "color",
                                                                "shared_topology": True}
    np.testing.assert_array_equal(col.corners, m.faces)          # dep 1: the geometry topology
    got = sorted(zip(corners(m.positions, m.faces), corners(col.values, col.corners)))
    want = sorted((tuple(pos[i] for i in f), tuple(cols[i] for i in f)) for f in faces)
    assert got == want


@needs_vrmesh_corpus
def test_tvs_matches_the_vrscene_static_mesh() -> None:
    src = parse_static_mesh(VRMESH_CORPUS / "t.vrscene")
    vf = read_vrmesh(VRMESH_CORPUS / "tvs.vrmesh")
    m = vf.mesh()
    faces = np.array(src["faces"]).reshape(-1, 3)
    np.testing.assert_array_equal(m.positions, np.array(src["vertices"], np.float32))   # transform not applied
    np.testing.assert_array_equal(m.faces, faces)
    assert corners(m.normals, m.normal_faces) == corners(np.array(src["normals"], np.float32),
                                                         np.array(src["faceNormals"]).reshape(-1, 3))
    assert [c.name for c in m.channels] == src["names"] == ["uvA", "uvB"]
    assert [c["index"] for c in vf.map_channel_info()] == [k for k, _, _ in src["channels"]] == [1, 3]
    for ch, (_k, vals, idx) in zip(m.channels, src["channels"]):
        assert corners(ch.values, ch.corners) == corners(np.array(vals, np.float32), np.array(idx).reshape(-1, 3))
    assert m.material_ids.tolist() == src["face_mtlIDs"] == [3, 4]
    assert m.material_names[3:] == ["Shader 3", "Shader 4"] and m.material_names[:3] == ["", "", ""]
    assert m.edge_visibility.tolist() == [7, 7]      # the 2014 tool ignores edge_visibility=27 (a defect)
    assert vf.frames[0].names == VrmeshNames(uv_sets=["uvA", "uvB"], color_sets=[], marker=1,
                                             shader_sets=["Shader 3", "Shader 4"])
    assert parse_exporter_info(vf.frames[0].exporter_info) == {
        "build date": "Oct  7 2014", "command line": "./ply2vrmesh.bin t.vrscene tvs.vrmesh -vrsceneNodeName node1"}


@needs_vrmesh_corpus
def test_anim_has_two_frames() -> None:
    vf = read_vrmesh(VRMESH_CORPUS / "anim.vrmesh")
    assert vf.frame_count == 2
    assert [len(f.voxels) for f in vf.frames] == [2, 2]
    assert vf.frames[1].voxels[0].offset > vf.frames[0].preview_voxel.offset
    assert vf.mesh(0).triangle_count == len(parse_obj(VRMESH_CORPUS / "cube.obj"))
    # the second run appended tri.ply (its command line says so), not cube.obj as MANIFEST.tsv states
    assert "-append" in vf.frames[1].exporter_info
    assert vf.mesh(1).triangle_count == len(parse_ascii_ply(VRMESH_CORPUS / "tri.ply")[2])
    with pytest.raises(MeshError, match="frame 2 does not exist"):
        vf.mesh(2)


@needs_vrmesh_corpus
def test_grid_voxels_add_up() -> None:
    vf = read_vrmesh(VRMESH_CORPUS / "grid.vrmesh")
    geo = vf.frames[0].geometry_voxels
    assert len(geo) > 1 and all(v.face_count <= 10000 for v in geo)        # default -facesPerVoxel
    m = vf.mesh()
    assert m.triangle_count == sum(v.face_count for v in geo)
    xs, ys = np.unique(m.positions[:, 0]), np.unique(m.positions[:, 1])
    assert m.triangle_count == 2 * (len(xs) - 1) * (len(ys) - 1)             # a full quad grid
    unique_vertices = np.unique(m.positions, axis=0).shape[0]
    assert m.positions.shape[0] > unique_vertices == len(xs) * len(ys)       # duplicated at voxel borders
    assert vf.frames[0].preview_voxel.face_count == 9973                     # default -previewFaces


@needs_vrmesh_corpus
def test_written_cube_has_the_corpus_channel_layout(tmp_path: Path) -> None:
    src = parse_obj(VRMESH_CORPUS / "cube.obj")
    m = _mesh_from_obj_triangles(src)
    out = tmp_path / "cube.vrmesh"
    write_vrmesh(out, [m])
    mine, theirs = spec.read(out), spec.read(VRMESH_CORPUS / "cube.vrmesh")

    def layout(f: dict, with_counts: bool) -> list:
        # the byte sizes of the names (8) and exporter info (39) depend on their text
        return [(v["flags"], [(c["id"], c["dep"], c["flags"]) +
                              ((c["element_size"], c["count"]) if with_counts and c["id"] < 8 else ())
                              for c in v["channels"]]) for v in f["frames"][0]]

    assert layout(mine, False) == layout(theirs, False)
    assert layout(mine, True) == layout(theirs, True)             # same element counts too
    # same triangles: positions, normals, UVs and material id per corner (columns 0..27); edge
    # visibility differs: the parsed OBJ triangles carry none (7), ply2vrmesh stores 3/6 per quad
    np.testing.assert_array_equal(spec_rows(mine["frames"][0])[:, :28], spec_rows(theirs["frames"][0])[:, :28])
    names = spec.names(by_id_preview(mine)[8])
    assert names == {"uv": ["uvmap1"], "color": [], "word": 1, "shaders": ["red", "blue"]}


def by_id_preview(f: dict) -> dict:
    return spec.by_id(f["frames"][0][-1])


def _mesh_from_obj_triangles(src: list[dict]) -> TriMesh:
    """A TriMesh from parsed OBJ triangles, corners welded on equal values as the OBJ indexes them."""
    def weld(key: str) -> tuple[np.ndarray, np.ndarray]:
        values, inverse = np.unique(np.array([c for s in src for c in s[key]], np.float32), axis=0,
                                    return_inverse=True)
        return values, inverse.reshape(-1, 3).astype(np.int32)

    (pos, faces), (nrm, nfaces), (uv, uvfaces) = weld("pos"), weld("normals"), weld("uv")
    return TriMesh(positions=pos, faces=faces, normals=nrm, normal_faces=nfaces,
                   channels=[MapChannel("uvmap1", uv, uvfaces)],
                   material_ids=np.array([s["mtl"] for s in src], np.int32), material_names=["red", "blue"],
                   smoothing_groups=np.array([s["sg"] for s in src], np.int32))


# ------------------------------------------------------------------------------- writer round trip

def test_grid_round_trip_through_both_readers(tmp_path: Path) -> None:
    m = grid_mesh(200)
    out = tmp_path / "grid.vrmesh"
    summary = write_vrmesh(out, [m])
    assert summary["faces"] == 80000 and summary["voxels"] == 8 and summary["bytes"] == out.stat().st_size
    want = triangle_rows(m)
    vf = read_vrmesh(out)
    back = vf.mesh()
    np.testing.assert_array_equal(triangle_rows(back), want)
    assert back.material_names == ["oak", "brushed steel"]
    assert [(c.name, c.kind) for c in back.channels] == [("uvmain", "uv")]
    ref = spec.read(out)
    np.testing.assert_array_equal(spec_rows(ref["frames"][0]), want)
    assert spec.names(spec.by_id(ref["frames"][0][-1])[8]) == {
        "uv": ["uvmain"], "color": [], "word": 1, "shaders": ["oak", "brushed steel"]}
    for vox in ref["frames"][0]:
        for ch in vox["channels"]:
            assert ch["checksum"] == ch["stored_checksum"]
            assert ch["flags"] & 16 and ch["data"] is not None


def test_channel_flags_follow_the_documented_table(tmp_path: Path) -> None:
    out = tmp_path / "g.vrmesh"
    m = grid_mesh(8)
    m.channels.append(MapChannel("cd", np.random.default_rng(0).random((m.positions.shape[0], 3)).astype(np.float32),
                                 m.faces.copy(), "color"))
    write_vrmesh(out, [m], faces_per_voxel=40)
    frame = spec.read(out)["frames"][0]
    # id -> (dep, flags) from shared/reference/vrmesh-format.md (geometry voxel)
    geometry = {0: (1, 0x411), 1: (0, 0x412), 4: (5, 0x411), 5: (0, 0x412), 6: (1, 0x418), 7: (1, 0x411),
                1001: (2001, 0x411), 2001: (0, 0x412), 1002: (1, 0x411)}
    assert len(frame) == 5
    for vox in frame[:-1]:
        assert vox["flags"] == 1
        assert {c["id"]: (c["dep"], c["flags"]) for c in vox["channels"]} == geometry
        assert all(c["element_size"] == 12 for c in vox["channels"])
    preview = frame[-1]
    assert preview["flags"] == 2
    assert [(c["id"], c["dep"], c["flags"]) for c in preview["channels"]] == [
        (0, 1, 0x11), (1, 0, 0x12), (8, 0, 0x430), (39, 0, 0x414)]
    assert spec.names(spec.by_id(preview)[8])["color"] == ["cd"]
    exporter = spec.by_id(preview)[39]
    assert exporter["count"] == 1 and exporter["data"].endswith(b"\0")
    assert exporter["data"].startswith(b"Exporter build date: ")


def test_exporter_info_is_a_command_line_unless_complete(tmp_path: Path) -> None:
    out = tmp_path / "e.vrmesh"
    write_vrmesh(out, [one_triangle()], exporter_info="vrtool convert a.obj b.vrmesh")
    text = spec.by_id(spec.read(out)["frames"][0][-1])[39]["data"]
    assert text.startswith(b"Exporter build date: vrtools ")
    assert text.endswith(b";Exporter command line: vrtool convert a.obj b.vrmesh\0")
    assert parse_exporter_info(read_vrmesh(out).frames[0].exporter_info)["command line"] == \
        "vrtool convert a.obj b.vrmesh"


def test_one_triangle_round_trip(tmp_path: Path) -> None:
    out = tmp_path / "one.vrmesh"
    m = one_triangle()
    summary = write_vrmesh(out, [m], exporter_info="Exporter build date: test;Exporter command line: x y")
    assert (summary["voxels"], summary["faces"], summary["preview_faces"]) == (1, 1, 1)
    back = read_vrmesh(out)
    # the face info channel holds all three per-face values: the absent ones come back as defaults
    m.smoothing_groups, m.edge_visibility = np.array([0], np.int32), np.array([7], np.int32)
    np.testing.assert_array_equal(triangle_rows(back.mesh()), triangle_rows(m))
    assert back.mesh().material_names == [""] * 7 + ["glass"]
    assert back.frames[0].exporter_info == "Exporter build date: test;Exporter command line: x y"
    ref = spec.read(out)
    np.testing.assert_array_equal(spec_rows(ref["frames"][0]), triangle_rows(m))
    assert spec.names(spec.by_id(ref["frames"][0][-1])[8])["shaders"] == ["glass"]
    preview = spec.by_id(ref["frames"][0][-1])
    assert spec.triples(preview[0], "f") == [(0, 0, 0), (1, 0, 0), (0, 1, 0)]


@pytest.mark.parametrize("ids, names, expected", [
    ([0, 2, 2], [], ["Shader 0", "Shader 2"]),
    ([0, 1, 1], ["a", ""], ["a", "Shader 1"]),
    ([5, 1, 5], ["x", "one", "", "", "", "five"], ["one", "five"]),
    (None, [], ["default"]),
])
def test_shader_set_names_fall_back_to_shader_n(tmp_path: Path, ids, names, expected) -> None:
    m = soup_mesh(3)
    m.material_ids = None if ids is None else np.array(ids, np.int32)
    m.material_names = names
    out = tmp_path / "s.vrmesh"
    write_vrmesh(out, [m])
    assert spec.names(spec.by_id(spec.read(out)["frames"][0][-1])[8])["shaders"] == expected


def test_big_mesh_is_split_into_voxels(tmp_path: Path) -> None:
    m = soup_mesh(25000)
    out = tmp_path / "soup.vrmesh"
    summary = write_vrmesh(out, [m], faces_per_voxel=3000, preview_faces=500)
    ref = spec.read(out)["frames"][0]
    geo = [v for v in ref if v["flags"] == 1]
    sizes = [spec.by_id(v)[1]["count"] for v in geo]
    # halving 25000 until <= 3000: 4 levels, 16 voxels of 1562 or 1563 faces
    assert len(geo) == summary["voxels"] == 2 ** math.ceil(math.log2(25000 / 3000)) == 16
    assert sum(sizes) == 25000 and set(sizes) == {1562, 1563}
    # every face in exactly one voxel (all 25000 triangles are distinct)
    np.testing.assert_array_equal(spec_rows(ref), triangle_rows(m))
    for vox in geo:
        pos = spec.triples(spec.by_id(vox)[0], "f")
        tris = spec.triples(spec.by_id(vox)[1], "i")
        used = sorted({i for t in tris for i in t})
        assert used == list(range(len(pos)))                   # locally indexed, no unused vertex
        lo, hi = vox["bbox"]
        assert lo == tuple(min(p[a] for p in pos) for a in range(3))    # the bbox covers whole triangles
        assert hi == tuple(max(p[a] for p in pos) for a in range(3))
    assert ref[-1]["flags"] == 2 and all(v["flags"] == 1 for v in ref[:-1])


def test_split_is_spatial(tmp_path: Path) -> None:
    # a long strip along x: every split is on x at the median, so voxel x-ranges are disjoint in centroid
    m = grid_mesh(64)
    m.positions = m.positions * np.array([16, 1, 1], np.float32)
    vf = read_vrmesh(_write(tmp_path, m, faces_per_voxel=1024))
    geo = vf.frames[0].geometry_voxels
    assert len(geo) == 8
    spans = sorted((float(v.bbox[0][0]), float(v.bbox[1][0])) for v in geo)
    for (_, hi), (lo, _) in zip(spans, spans[1:]):
        assert lo <= hi + 1e-6 and hi - lo < 16 / 64 + 1e-6     # neighbours overlap by at most one cell
    assert all(v.bbox[1][1] - v.bbox[0][1] == 1 for v in geo)   # each spans the full height


def test_borders_duplicate_vertices(tmp_path: Path) -> None:
    m = grid_mesh(40)
    vf = read_vrmesh(_write(tmp_path, m, faces_per_voxel=800))
    back = vf.mesh()
    assert back.positions.shape[0] > np.unique(m.positions, axis=0).shape[0]
    assert np.unique(back.positions, axis=0).shape[0] == np.unique(m.positions, axis=0).shape[0]
    np.testing.assert_array_equal(triangle_rows(back), triangle_rows(m))


def _write(tmp_path: Path, m: TriMesh, **kw) -> Path:
    out = tmp_path / "w.vrmesh"
    write_vrmesh(out, [m], **kw)
    return out


def test_preview_voxel_is_last_and_face_sampled(tmp_path: Path) -> None:
    m = grid_mesh(100)                          # 20000 faces
    out = _write(tmp_path, m, faces_per_voxel=5000, preview_faces=997)
    frame = spec.read(out)["frames"][0]
    preview = frame[-1]
    assert preview["flags"] == 2 and [v["flags"] for v in frame[:-1]] == [1] * 4
    chans = spec.by_id(preview)
    assert chans[1]["count"] == 997 and chans[0]["count"] == 3 * 997          # unshared vertices
    assert spec.triples(chans[1], "i") == [(3 * i, 3 * i + 1, 3 * i + 2) for i in range(997)]
    source = set(corners(m.positions, m.faces))
    sampled = spec.corner_values(preview, 0)
    assert len(set(sampled)) == 997 and set(sampled) <= source               # distinct source triangles
    boxes = [v["bbox"] for v in frame[:-1]]
    assert preview["bbox"] == (tuple(min(b[0][a] for b in boxes) for a in range(3)),
                               tuple(max(b[1][a] for b in boxes) for a in range(3)))
    # evenly spread: samples from both halves of the face list, nearly equally
    xs = [sum(p[0] for p in t) / 3 for t in sampled]
    assert abs(sum(x < 0.5 for x in xs) - 997 / 2) < 997 * 0.05


def test_small_mesh_preview_is_the_whole_mesh(tmp_path: Path) -> None:
    m = soup_mesh(40)
    frame = spec.read(_write(tmp_path, m))["frames"][0]
    assert spec.by_id(frame[-1])[1]["count"] == 40
    assert sorted(spec.corner_values(frame[-1], 0)) == sorted(corners(m.positions, m.faces))


def test_edge_collapse_preview(tmp_path: Path) -> None:
    pytest.importorskip("pymeshlab")
    m = grid_mesh(60)                           # 7200 faces
    out = _write(tmp_path, m, preview_faces=700, preview_type="edge_collapse")
    vf = read_vrmesh(out)
    pv = vf.preview()
    assert 600 <= pv.triangle_count <= 700
    assert pv.positions.shape[0] < 3 * pv.triangle_count                      # shared vertices
    lo, hi = pv.bounds()
    np.testing.assert_allclose(lo[:2], [0, 0], atol=1e-6)                     # the outline is kept
    np.testing.assert_allclose(hi[:2], [1, 1], atol=1e-6)
    assert out.read_bytes() == _write(tmp_path, m, preview_faces=700, preview_type="edge_collapse").read_bytes()


def test_edge_collapse_without_pymeshlab_names_the_extra(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pymeshlab", None)        # import pymeshlab -> ImportError
    with pytest.raises(MeshError, match=r"pymeshlab.*`convert` extra"):
        write_vrmesh(tmp_path / "x.vrmesh", [soup_mesh(50)], preview_faces=10, preview_type="edge_collapse")
    assert not (tmp_path / "x.vrmesh").exists()


def test_multi_frame_file_has_one_table_entry_per_frame(tmp_path: Path) -> None:
    a, b = grid_mesh(30), soup_mesh(700)
    out = tmp_path / "anim.vrmesh"
    summary = write_vrmesh(out, [a, b], faces_per_voxel=500, preview_faces=100)
    ref = spec.read(out)
    assert [[v["flags"] for v in f] for f in ref["frames"]] == [[1, 1, 1, 1, 2], [1, 1, 2]]
    offsets = [v["offset"] for f in ref["frames"] for v in f]
    assert offsets == sorted(offsets) and offsets[0] == 19                    # frames in order, table last
    assert ref["table_offset"] == ref["size"] - 4 - sum(4 + 36 * len(f) for f in ref["frames"])
    vf = read_vrmesh(out)
    assert vf.frame_count == 2 and summary["frames"] == 2 and summary["voxels"] == 6
    np.testing.assert_array_equal(triangle_rows(vf.mesh(0)), triangle_rows(a))
    np.testing.assert_array_equal(triangle_rows(vf.mesh(1)), triangle_rows(b))
    np.testing.assert_array_equal(spec_rows(ref["frames"][1]), triangle_rows(b))
    assert vf.mesh(1).material_names == ["default"] and vf.summary()["frame_info"][1]["faces"] == 700


def test_vertex_colours_share_the_geometry_topology(tmp_path: Path) -> None:
    m = grid_mesh(20)
    rng = np.random.default_rng(5)
    cols = MapChannel("Cd", rng.random((m.positions.shape[0], 3)).astype(np.float32), m.faces.copy(), "color")
    wild = MapChannel("wildcol", rng.random((9, 3)).astype(np.float32),
                      rng.integers(0, 9, m.faces.shape).astype(np.int32), "color")
    m.channels = [cols, m.channels[0], wild]                # colours listed before the UVs
    vf = read_vrmesh(_write(tmp_path, m, faces_per_voxel=300, first_map_channel=0))
    assert vf.map_channel_info() == [
        {"index": 0, "name": "uvmain", "kind": "uv", "shared_topology": False},
        {"index": 1, "name": "Cd", "kind": "color", "shared_topology": True},
        {"index": 2, "name": "wildcol", "kind": "color", "shared_topology": False}]
    back = vf.mesh()
    m.channels = [m.channels[1], cols, wild]
    np.testing.assert_array_equal(triangle_rows(back), triangle_rows(m))
    assert [c.kind for c in back.channels] == ["uv", "color", "color"]


def test_flat_corner_lists_are_accepted(tmp_path: Path) -> None:
    m = grid_mesh(6)
    want = triangle_rows(m)
    m.normal_faces = m.normal_faces.reshape(-1)
    m.channels[0].corners = m.channels[0].corners.reshape(-1)
    np.testing.assert_array_equal(triangle_rows(read_vrmesh(_write(tmp_path, m)).mesh()), want)


def test_output_is_deterministic(tmp_path: Path) -> None:
    frames = [grid_mesh(50), soup_mesh(3000)]
    a, b = tmp_path / "a.vrmesh", tmp_path / "b.vrmesh"
    write_vrmesh(a, frames, faces_per_voxel=700, preview_faces=333)
    write_vrmesh(b, [grid_mesh(50), soup_mesh(3000)], faces_per_voxel=700, preview_faces=333)
    assert a.read_bytes() == b.read_bytes()


def test_interrupted_write_leaves_no_file(tmp_path: Path, monkeypatch) -> None:
    import vrtools._fsutil as fsutil

    def boom(*_a, **_k):
        raise KeyboardInterrupt

    monkeypatch.setattr(fsutil.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        write_vrmesh(tmp_path / "x.vrmesh", [grid_mesh(10)])
    assert list(tmp_path.iterdir()) == []
    old = tmp_path / "old.vrmesh"
    old.write_bytes(b"previous")
    with pytest.raises(KeyboardInterrupt):
        write_vrmesh(old, [grid_mesh(10)])
    assert old.read_bytes() == b"previous" and list(tmp_path.iterdir()) == [old]


@pytest.mark.parametrize("change, message", [
    (lambda m: setattr(m, "faces", np.array([[0, 1, 9]], np.int32)), r"triangle 0 refers to vertex \[0, 1, 9\]"),
    (lambda m: m.positions.__setitem__((1, 2), np.nan), "vertex 1 has a NaN"),
    (lambda m: setattr(m, "material_ids", np.array([1, 2], np.int32)), r"material_ids: shape \(2,\)"),
    (lambda m: setattr(m, "normal_faces", None), "normals and normal_faces go together"),
    (lambda m: setattr(m.channels[0], "corners", np.array([[0, 1, 3]], np.int32)), "'map1' value"),
    (lambda m: setattr(m, "velocities", np.zeros((2, 3), np.float32)), "velocities: 2 for 3 vertices"),
])
def test_writer_refuses_bad_meshes(tmp_path: Path, change, message) -> None:
    m = one_triangle()
    change(m)
    with pytest.raises(MeshError, match=message):
        write_vrmesh(tmp_path / "bad.vrmesh", [m])
    assert not (tmp_path / "bad.vrmesh").exists()


def test_writer_refuses_bad_options(tmp_path: Path) -> None:
    with pytest.raises(MeshError, match="no frames"):
        write_vrmesh(tmp_path / "x.vrmesh", [])
    with pytest.raises(MeshError, match="faces_per_voxel is 0"):
        write_vrmesh(tmp_path / "x.vrmesh", [one_triangle()], faces_per_voxel=0)
    with pytest.raises(MeshError, match="unknown preview type 'quadric'"):
        write_vrmesh(tmp_path / "x.vrmesh", [one_triangle()], preview_type="quadric")


# ------------------------------------------------------------------------------------- bad input

def small_file() -> bytes:
    m = one_triangle()
    m.smoothing_groups = np.array([2], np.int32)
    return encode_vrmesh([m])[0]


def test_checksum_mismatch_names_channel_and_voxel(tmp_path: Path) -> None:
    data = bytearray(small_file())
    ref_path = tmp_path / "ok.vrmesh"
    ref_path.write_bytes(bytes(data))
    vox = spec.read(ref_path)["frames"][0][0]
    n = len(vox["channels"])
    # the checksums follow the last payload; damage the one of the second channel (triangles)
    start = vox["offset"] + 4 + 16 * n + sum(4 + _csize(data, vox, i) for i in range(n))
    data[start + 4] ^= 0x01
    with pytest.raises(MeshError, match=r"channel 1 \(triangles\) of geometry voxel 0 of frame 0 .*checksum"):
        parse_vrmesh(bytes(data))
    lax = parse_vrmesh(bytes(data), verify=False)
    assert [c.checksum_ok for c in lax.frames[0].voxels[0].channels] == [True, False] + [True] * (n - 2)


def _csize(data: bytearray, vox: dict, i: int) -> int:
    """Compressed size of channel i of a voxel whose channels are all compressed."""
    pos = vox["offset"] + 4 + 16 * len(vox["channels"])
    for j in range(i + 1):
        (size,) = struct.unpack_from("<I", data, pos)
        if j == i:
            return size
        pos += 4 + size
    raise AssertionError


def test_uncompressed_channels_read(tmp_path: Path) -> None:
    # an independent writer may store raw channels; build one by hand from the documented layout
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    tri = struct.pack("<3i", 0, 1, 2)
    chans = [(12, 3, 0, 1, 0x1, pos), (12, 1, 1, 0, 0x2, tri)]
    body = struct.pack("<I", 2) + b"".join(struct.pack("<IIHHI", *c[:5]) for c in chans) + pos + tri
    body += b"".join(struct.pack("<I", spec.spec_checksum({"element_size": c[0], "count": c[1], "id": c[2],
                                                           "dep": c[3], "flags": c[4], "data": c[5]}))
                     for c in chans)
    table = struct.pack("<IQ6fII", 1, 19, 0, 0, 0, 1, 1, 0, 1, 0)
    data = struct.pack("<7sIQ", b"vrmesh\0", 0x1000, 19 + len(body)) + body + table
    vf = parse_vrmesh(data)
    m = vf.mesh()
    assert m.faces.tolist() == [[0, 1, 2]] and m.positions.tolist()[1] == [1, 0, 0]
    assert vf.preview() is None and m.material_ids is None and m.channels == []


def test_every_truncation_raises_mesh_error() -> None:
    data = small_file()
    for n in range(len(data)):
        with pytest.raises(MeshError):
            parse_vrmesh(data[:n])


def test_every_single_byte_corruption_is_a_mesh_error_or_reads() -> None:
    data = small_file()
    for i in range(len(data)):
        for value in (0x00, 0xFF, data[i] ^ 0x80):
            bad = bytearray(data)
            bad[i] = value
            try:
                vf = parse_vrmesh(bytes(bad), verify=False)
                for f in range(vf.frame_count):
                    vf.mesh(f)
                    vf.preview(f)
                vf.summary()
            except MeshError:
                pass


@pytest.mark.parametrize("patch, message", [
    (lambda d: d.__setitem__(slice(0, 7), b"vrmeshX"), "at byte 0: bad magic"),
    (lambda d: d.__setitem__(slice(11, 19), struct.pack("<Q", 10**9)), "at byte 11: the lookup table offset"),
    (lambda d: d.__setitem__(slice(11, 19), struct.pack("<Q", 3)), "at byte 11: the lookup table offset"),
    (lambda d: d.__setitem__(slice(19, 23), struct.pack("<I", 10**6)), "at byte 19: .* claims 1000000 channels"),
    (lambda d: d.__setitem__(slice(27, 31), struct.pack("<I", 999)), "cannot come from|holds|truncated"),
])
def test_bad_headers_name_the_byte_offset(patch, message) -> None:
    data = bytearray(small_file())
    patch(data)
    with pytest.raises(MeshError, match=message):
        parse_vrmesh(bytes(data), verify=False)


def test_voxel_offset_and_voxel_count_past_the_end() -> None:
    data = bytearray(small_file())
    (table,) = struct.unpack_from("<Q", data, 11)
    bad = bytearray(data)
    struct.pack_into("<Q", bad, table + 4, len(data) + 5)
    with pytest.raises(MeshError, match=rf"at byte {table + 4}: voxel 0 of frame 0 starts at"):
        parse_vrmesh(bytes(bad))
    bad = bytearray(data)
    struct.pack_into("<I", bad, table, 1000)
    with pytest.raises(MeshError, match=rf"at byte {table}: frame 0 lists 1000 voxels"):
        parse_vrmesh(bytes(bad))
    with pytest.raises(MeshError, match="shorter than the 19-byte header"):
        parse_vrmesh(b"vrmesh\0")


def test_out_of_range_index_in_a_file_is_a_mesh_error() -> None:
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    tri = struct.pack("<3i", 0, 1, 5)
    chans = [(12, 3, 0, 1, 0x1, pos), (12, 1, 1, 0, 0x2, tri)]
    body = struct.pack("<I", 2) + b"".join(struct.pack("<IIHHI", *c[:5]) for c in chans) + pos + tri
    body += struct.pack("<2I", 0, 0)
    table = struct.pack("<IQ6fII", 1, 19, 0, 0, 0, 1, 1, 0, 1, 0)
    data = struct.pack("<7sIQ", b"vrmesh\0", 0x1000, 19 + len(body)) + body + table
    vf = parse_vrmesh(data, verify=False)
    with pytest.raises(MeshError, match=r"triangle 0 refers to vertices \[0, 1, 5\], but there are 3"):
        vf.mesh()


def test_read_vrmesh_missing_file(tmp_path: Path) -> None:
    with pytest.raises(MeshError, match="cannot read the file"):
        read_vrmesh(tmp_path / "nope.vrmesh")


def test_streamed_file_equals_the_encoded_bytes_and_reports_voxels(tmp_path: Path) -> None:
    frames = [grid_mesh(40), soup_mesh(2500)]
    data, summary = encode_vrmesh(frames, faces_per_voxel=300, preview_faces=77)
    seen: list[tuple[str, int, int]] = []
    out = tmp_path / "s.vrmesh"
    assert write_vrmesh(out, frames, faces_per_voxel=300, preview_faces=77,
                        progress=lambda *a: seen.append(a)) == summary
    assert out.read_bytes() == data and summary["bytes"] == len(data)
    per_frame = [len(f.geometry_voxels) for f in read_vrmesh(out).frames]
    assert sum(per_frame) == summary["voxels"] and min(per_frame) > 1
    expected = []
    for fi, n in enumerate(per_frame):
        expected += [("voxels", k, n) for k in range(1, n + 1)] + [("preview", fi + 1, 2)]
    assert seen == expected


def _relisted(data: bytes, times: int) -> bytes:
    """The file with a new lookup table listing its first voxel ``times`` times (one frame)."""
    from vrtools.vray.vrmesh import format as fmt
    _, version, table = fmt.HEADER.unpack_from(data, 0)
    entry = data[table + 4:table + 4 + fmt.VOXEL_ENTRY.size]
    new_table = len(data)
    out = bytearray(data) + fmt.U32.pack(times) + entry * times + fmt.U32.pack(0)
    fmt.HEADER.pack_into(out, 0, fmt.MAGIC, version, new_table)
    return bytes(out)


def test_a_voxel_listed_many_times_is_decoded_once() -> None:
    data = encode_vrmesh([grid_mesh(60)])[0]
    vf = parse_vrmesh(_relisted(data, 40))
    voxels = vf.frames[0].voxels
    assert len(voxels) == 40 and all(v.channels is voxels[0].channels for v in voxels)


def test_the_inflate_budget_counts_every_channel_of_a_file() -> None:
    from vrtools.vray.vrmesh.reader import InflateBudget
    budget = InflateBudget(100)
    budget.take(60, "at byte 1: a", "f.vrmesh")
    with pytest.raises(MeshError, match="at byte 2: b: the file's channels would inflate to more than 100 bytes"):
        budget.take(41, "at byte 2: b", "f.vrmesh")
    budget.take(40, "at byte 3: c", "f.vrmesh")        # exactly what is left
    assert budget.remaining == 0
