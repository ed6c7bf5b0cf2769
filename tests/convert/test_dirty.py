"""Dirty input, for every reader, from small generated files: what has one obvious repair is
repaired with a VRC15 note naming the file, line (where there is one) and count, and is an error
under --strict; what has no honest repair is an error in both modes."""

from __future__ import annotations

import base64
import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.codes import REPAIRED, Notes
from vrtools.convert.pipeline import ConvertOptions, read_meshes
from vrtools.vray.mesh import MeshError

from ..runner import run_vrtool

SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def write(tmp_path: Path, name: str, data: str | bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def read(path: Path, strict: bool = False):
    """(meshes of frame 0, notes) through the pipeline, as ``vrtool convert`` reads."""
    notes = Notes(strict=strict)
    return read_meshes(str(path), ConvertOptions(strict=strict), notes=notes)[0], notes


def repairs(notes: Notes) -> list:
    return [d for d in notes if d.code == REPAIRED.code]


def assert_repaired(path: Path, *words: str, line: int | None = None, count: int = 1):
    """Read ``path``: the repairs are noted (file, line, words), and --strict refuses it."""
    meshes, notes = read(path)
    got = repairs(notes)
    assert len(got) == count, notes.messages
    assert notes.repairs == count
    d = got[0]
    assert d.loc is not None and d.loc.path == str(path)
    if line is not None:
        assert d.loc.line == line, d
    for w in words:
        assert w in d.message, d.message
    with pytest.raises(MeshError, match="--strict") as err:
        read(path, strict=True)
    assert err.value.path == str(path)
    if line is not None:
        assert err.value.line == line
    return meshes[0], notes


# ---- OBJ ---------------------------------------------------------------------------------------

def test_obj_faces_referring_to_missing_uvs_and_normals(tmp_path: Path) -> None:
    path = write(tmp_path, "a.obj", SQUARE + "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    mesh, notes = assert_repaired(path, "texture coordinate", "UVs dropped", line=5, count=2)
    assert mesh.channels == [] and mesh.normals is None and mesh.face_count == 2
    assert "normals dropped" in repairs(notes)[1].message


def test_obj_face_with_two_corners_is_dropped(tmp_path: Path) -> None:
    path = write(tmp_path, "b.obj", SQUARE + "f 1 2 3\nf 1// 2//\nf 1 3 4\n")
    mesh, _ = assert_repaired(path, "2 corners", "dropped", line=6)
    assert mesh.face_count == 2


def test_obj_nan_vertex_colour_and_uv_become_zero(tmp_path: Path) -> None:
    path = write(tmp_path, "c.obj", "v 0 0 0 nan 1 1\nv 1 0 0 1 1 1\nv 1 1 0 1 1 1\n"
                 "vt 0 0\nvt nan 1\nvt 1 1\nf 1/1 2/2 3/3\n")
    meshes, notes = read(path)
    assert notes.repairs == 2
    col = next(c for c in meshes[0].channels if c.kind == "color")
    uv = next(c for c in meshes[0].channels if c.kind == "uv")
    assert col.values[0].tolist() == [0, 1, 1] and uv.values[1, 0] == 0
    lines = sorted(d.loc.line for d in repairs(notes))
    assert lines == [1, 5]
    with pytest.raises(MeshError, match="--strict"):
        read(path, strict=True)


@pytest.mark.parametrize("strict", [False, True])
def test_obj_no_honest_repair_is_an_error_in_both_modes(tmp_path: Path, strict: bool) -> None:
    nan = write(tmp_path, "n.obj", "v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match="vertex 3 has a NaN or infinite coordinate") as err:
        read(nan, strict)
    assert err.value.line == 3 and err.value.path == str(nan)
    past = write(tmp_path, "p.obj", SQUARE + "f 1 2 9\n")
    with pytest.raises(MeshError, match="refers to vertex 9") as err:
        read(past, strict)
    assert err.value.line == 5


def test_obj_unused_nan_vertex_is_set_to_zero(tmp_path: Path) -> None:
    path = write(tmp_path, "u.obj", SQUARE + "v nan 0 0\nf 1 2 3\n")
    mesh, _ = assert_repaired(path, "unused vertex", line=5)
    assert np.isfinite(mesh.positions).all()


# ---- PLY ---------------------------------------------------------------------------------------

PLY_HEAD = ("ply\nformat ascii 1.0\ncomment VCGLIB generated\nelement vertex 4\nproperty float x\n"
            "property float y\nproperty float z\n{extra}element face 2\nproperty list uchar int vertex_indices\n"
            "end_header\n")


def test_ply_vcglib_face_records_with_undeclared_texcoords_and_colour(tmp_path: Path) -> None:
    body = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 6 0 0 1 0 1 1 255 0 0 255\n3 0 2 3 6 0 0 1 1 0 1 255 0 0 255\n"
    path = write(tmp_path, "v.ply", PLY_HEAD.format(extra="") + body)
    mesh, _ = assert_repaired(path, "2 record(s) with values beyond", "ignored", line=15)
    assert mesh.corners.tolist() == [0, 1, 2, 0, 2, 3]


def test_ply_nan_colour_becomes_zero_and_short_face_is_dropped(tmp_path: Path) -> None:
    extra = "property float red\nproperty float green\nproperty float blue\n"
    body = "0 0 0 nan 1 1\n1 0 0 1 1 1\n1 1 0 1 1 1\n0 1 0 1 1 1\n3 0 1 2\n2 0 2\n"
    path = write(tmp_path, "c.ply", PLY_HEAD.format(extra=extra) + body)
    meshes, notes = read(path)
    assert notes.repairs == 2 and meshes[0].face_count == 1
    assert meshes[0].channels[0].values[0].tolist() == [0, 1, 1]
    with pytest.raises(MeshError, match="--strict"):
        read(path, strict=True)


@pytest.mark.parametrize("strict", [False, True])
def test_ply_truncated_binary_and_index_past_the_vertices_are_errors(tmp_path: Path, strict: bool) -> None:
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n").encode()
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes()
    face = struct.pack("<Biii", 3, 0, 1, 2)
    with pytest.raises(MeshError, match="ends inside element 'face'"):
        read(write(tmp_path, "t.ply", head + verts + face[:-2]), strict)
    with pytest.raises(MeshError, match="refers to vertex 7"):
        read(write(tmp_path, "i.ply", head + verts + struct.pack("<Biii", 3, 0, 1, 7)), strict)


# ---- glTF --------------------------------------------------------------------------------------

def gltf(tmp_path: Path, positions, indices, uvs=None, normals=None, name: str = "m.gltf") -> Path:
    """A .gltf with one triangle primitive, its buffer as a data: URI."""
    blob = b""
    views, accessors, attrs = [], [], {}

    def add(arr: np.ndarray, kind: str, component: int) -> int:
        nonlocal blob
        data = arr.tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob += data + b"\0" * (-len(data) % 4)
        accessors.append({"bufferView": len(views) - 1, "componentType": component, "count": len(arr),
                          "type": kind})
        return len(accessors) - 1

    attrs["POSITION"] = add(np.asarray(positions, "<f4"), "VEC3", 5126)
    if uvs is not None:
        attrs["TEXCOORD_0"] = add(np.asarray(uvs, "<f4"), "VEC2", 5126)
    if normals is not None:
        attrs["NORMAL"] = add(np.asarray(normals, "<f4"), "VEC3", 5126)
    prim = {"attributes": attrs, "indices": add(np.asarray(indices, "<u4"), "SCALAR", 5125)}
    doc = {"asset": {"version": "2.0"}, "meshes": [{"primitives": [prim]}], "accessors": accessors,
           "bufferViews": views,
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]}
    return write(tmp_path, name, json.dumps(doc))


TRI = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def test_gltf_nan_uvs_become_zero_and_nan_normals_are_dropped(tmp_path: Path) -> None:
    path = gltf(tmp_path, TRI, [0, 1, 2], uvs=[[0, 0], [np.nan, 1], [1, 1]])
    mesh, _ = assert_repaired(path, "TEXCOORD_0", "set to 0")
    assert np.isfinite(mesh.channels[0].values).all()
    path = gltf(tmp_path, TRI, [0, 1, 2], normals=[[0, 0, 1], [0, 0, np.nan], [0, 0, 1]], name="n.gltf")
    mesh, _ = assert_repaired(path, "normals dropped")
    assert mesh.normals is None


@pytest.mark.parametrize("strict", [False, True])
def test_gltf_index_past_the_vertices_is_an_error(tmp_path: Path, strict: bool) -> None:
    with pytest.raises(MeshError, match="index 5 at position 2 is past"):
        read(gltf(tmp_path, TRI, [0, 1, 5]), strict)


# ---- USD, Alembic, Houdini ---------------------------------------------------------------------

def test_usd_nan_st_and_short_face(tmp_path: Path) -> None:
    pytest.importorskip("pxr")
    from pxr import Sdf, Usd, UsdGeom, Vt
    path = tmp_path / "m.usda"
    stage = Usd.Stage.CreateNew(str(path))
    mesh = UsdGeom.Mesh.Define(stage, "/m")
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.array(TRI + [[1, 1, 0]], np.float32)))
    mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray([3, 2]))
    mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray([0, 1, 2, 1, 3]))
    pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray,
                                                  UsdGeom.Tokens.vertex)
    pv.Set(Vt.Vec2fArray([(0, 0), (float("nan"), 0), (0, 1), (1, 1)]))
    stage.Save()
    meshes, notes = read(path)
    assert notes.repairs == 2 and meshes[0].face_count == 1
    assert np.isfinite(meshes[0].channels[0].values).all()
    assert all(d.loc.path == str(path) for d in repairs(notes))
    with pytest.raises(MeshError, match="--strict"):
        read(path, strict=True)


def test_alembic_nan_uvs_become_zero(tmp_path: Path) -> None:
    from . import abc_writer as W
    from .test_abc import CUBE_COUNTS, CUBE_IDX, CUBE_P
    uv = np.zeros((8, 2), np.float32)
    uv[3, 1] = np.nan
    obj = W.polymesh("m", CUBE_P, CUBE_IDX, CUBE_COUNTS, uv=W.geom_param("uv", uv, "vtx"))
    path = W.write_archive(tmp_path / "m.abc", [obj])
    mesh, _ = assert_repaired(path, "map channel 'uv'", "set to 0")
    assert np.isfinite(mesh.channels[0].values).all()


def test_houdini_short_polygon_and_nan_uv(tmp_path: Path) -> None:
    from .test_houdini import attr, doc, poly_run
    d = doc(TRI + [[1, 1, 0]], [poly_run([3, 2])], [0, 1, 2, 1, 3],
            point=[attr("uv", [[0, 0, 0], [np.nan, 0, 0], [0, 1, 0], [1, 1, 0]])])
    path = write(tmp_path, "m.geo", json.dumps(d).replace("NaN", "NaN"))
    meshes, notes = read(path)
    assert notes.repairs == 2 and meshes[0].face_count == 1
    assert np.isfinite(meshes[0].channels[0].values).all()
    with pytest.raises(MeshError, match="--strict"):
        read(path, strict=True)


# ---- the CLI -----------------------------------------------------------------------------------

def test_cli_repairs_counted_and_strict_writes_nothing(tmp_path: Path) -> None:
    src = write(tmp_path, "d.obj", SQUARE + "f 1/1 2/2 3/3\nf 1 3 4\nf 1 2\n")
    code, out, err = run_vrtool("convert", src, tmp_path / "d.vrmesh")
    assert code == 0, err
    assert "2 repairs of dirty input" in out and "note: face 'f 1/1 2/2 3/3' refers to texture coordinate 1" in out
    code, out, err = run_vrtool("convert", src, tmp_path / "s.vrmesh", "--strict")
    assert code == 2 and f"{src}:5: " in err and "--strict" in err
    assert not (tmp_path / "s.vrmesh").exists()
    code, out, _ = run_vrtool("convert", src, tmp_path / "j.vrmesh", "--output-format", "json")
    data = json.loads(out)
    assert data["results"][0]["repairs"] == 2
    assert {n["line"] for n in data["results"][0]["notes"] if n["code"] == "VRC15"} == {5, 7}


def test_cli_batch_treats_a_bad_file_the_same_with_one_or_two_jobs(tmp_path: Path) -> None:
    folder = tmp_path / "in"
    folder.mkdir()
    write(folder, "a.obj", SQUARE + "f 1 2 3\n")
    write(folder, "b.obj", SQUARE + "f 1 2 9\n")
    write(folder, "c.obj", SQUARE + "f 1 3 4\n")
    got = []
    for jobs in ("1", "2"):
        out = tmp_path / f"out{jobs}"                       # does not exist yet: created
        code, stdout, err = run_vrtool("convert", str(folder / "*.obj"), out, "--jobs", jobs, "--format", "obj")
        assert code == 2
        assert f"{folder / 'b.obj'}:5: face 'f 1 2 9' refers to vertex 9" in err, err
        assert "<mesh>" not in err
        assert sorted(os.listdir(out)) == ["a.mtl", "a.obj", "c.mtl", "c.obj"] or \
            sorted(os.listdir(out)) == ["a.obj", "c.obj"]
        got.append((code, err.replace(str(out), "OUT")))
    assert got[0] == got[1]


def test_cli_special_files_are_refused_before_reading(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.obj"
    os.mkfifo(fifo)
    code, _, err = run_vrtool("convert", fifo, tmp_path / "x.vrmesh")
    assert code == 2 and "is a FIFO" in err and str(fifo) in err
    code, _, err = run_vrtool("convert", "/dev/zero", tmp_path / "x.vrmesh")
    assert code == 2 and "device" in err


def test_gltf_buffer_uri_leaving_the_folder_is_refused(tmp_path: Path) -> None:
    for uri in ("../../../../dev/zero", "/dev/zero", "file:///dev/zero"):
        doc = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": uri}],
               "bufferViews": [{"buffer": 0, "byteLength": 36}],
               "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
               "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}
        path = write(tmp_path, "esc.gltf", json.dumps(doc))
        code, _, err = run_vrtool("convert", path, tmp_path / "x.vrmesh")
        assert code == 2 and "leaves the asset's folder" in err and str(path) in err, (uri, err)
    fifo = tmp_path / "buf.bin"
    os.mkfifo(fifo)
    doc["buffers"][0]["uri"] = "buf.bin"
    path = write(tmp_path, "fifo.gltf", json.dumps(doc))
    code, _, err = run_vrtool("convert", path, tmp_path / "x.vrmesh")
    assert code == 2 and "FIFO" in err


def test_glb_nested_100000_deep_is_exit_2(tmp_path: Path) -> None:
    text = ('{"asset": {"version": "2.0"}, "extras": ' + "[" * 100_000 + "]" * 100_000 + "}").encode()
    text += b" " * (-len(text) % 4)
    data = struct.pack("<III", 0x46546C67, 2, 20 + len(text)) + struct.pack("<II", len(text), 0x4E4F534A) + text
    path = write(tmp_path, "deep.glb", data)
    code, _, err = run_vrtool("convert", path, tmp_path / "x.vrmesh")
    assert code == 2 and "nests too deeply" in err and str(path) in err
