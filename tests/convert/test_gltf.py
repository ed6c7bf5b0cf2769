"""glTF/GLB reader: files written by trimesh and hand-built JSON + binary files for the features
trimesh does not write (strips, fans, sparse accessors, normalised attributes, strides, Draco)."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers.gltf import read_gltf, read_gltf_image, read_gltf_materials

trimesh = pytest.importorskip("trimesh")

F32 = np.float32
_CT = {np.dtype("int8"): 5120, np.dtype("uint8"): 5121, np.dtype("int16"): 5122,
       np.dtype("uint16"): 5123, np.dtype("uint32"): 5125, np.dtype("float32"): 5126}
_TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}


class Gltf:
    """A tiny glTF writer for tests: one binary buffer, accessors from NumPy arrays."""

    def __init__(self) -> None:
        self.bin = bytearray()
        self.doc: dict = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": [],
                          "meshes": [], "nodes": [], "scenes": [{"nodes": []}], "scene": 0}

    def view(self, data: bytes, stride: int | None = None) -> int:
        self.bin += b"\0" * (-len(self.bin) % 4)
        bv = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride:
            bv["byteStride"] = stride
        self.bin += data
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, arr, *, normalized: bool = False, view: int | None = None, offset: int = 0,
                 count: int | None = None, type_: str | None = None, ct: int | None = None, **extra) -> int:
        arr = np.asarray(arr)
        if arr.ndim == 1:
            arr = arr[:, None]
        if view is None and arr.size:
            view = self.view(np.ascontiguousarray(arr).tobytes())
        acc = {"componentType": ct or _CT[arr.dtype], "count": arr.shape[0] if count is None else count,
               "type": type_ or _TYPE[arr.shape[1]], **extra}
        if view is not None:
            acc["bufferView"] = view
        if offset:
            acc["byteOffset"] = offset
        if normalized:
            acc["normalized"] = True
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def mesh(self, *primitives: dict, name: str | None = None) -> int:
        m: dict = {"primitives": list(primitives)}
        if name:
            m["name"] = name
        self.doc["meshes"].append(m)
        return len(self.doc["meshes"]) - 1

    def node(self, root: bool = True, **node) -> int:
        self.doc["nodes"].append(node)
        i = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(i)
        return i

    def simple(self, positions, indices=None, mode: int | None = None, **attributes) -> dict:
        prim: dict = {"attributes": {"POSITION": self.accessor(np.asarray(positions, F32)), **attributes}}
        if indices is not None:
            prim["indices"] = self.accessor(np.asarray(indices, np.uint16))
        if mode is not None:
            prim["mode"] = mode
        return prim

    def write(self, path: Path, how: str = "glb") -> Path:
        doc = json.loads(json.dumps(self.doc))
        data = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        if how == "glb":
            doc["buffers"] = [{"byteLength": len(data)}]
            js = json.dumps(doc).encode()
            js += b" " * (-len(js) % 4)
            out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(data))
            out += struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(data), 0x004E4942) + data
            path.write_bytes(out)
        elif how == "data":
            uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
            doc["buffers"] = [{"byteLength": len(data), "uri": uri}]
            path.write_text(json.dumps(doc))
        else:   # external .bin, with a space to exercise URI decoding
            (path.parent / "my data.bin").write_bytes(data)
            doc["buffers"] = [{"byteLength": len(data), "uri": "my%20data.bin"}]
            path.write_text(json.dumps(doc))
        return path


QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], F32)


def one_mesh(g: Gltf, prim: dict, **node) -> None:
    g.node(mesh=g.mesh(prim), **node)


def tri_normal(p: np.ndarray, corners: np.ndarray) -> np.ndarray:
    t = p[corners.reshape(-1, 3)]
    return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])


# -- files written by trimesh -----------------------------------------------------------------------


def textured_box() -> "trimesh.Trimesh":
    box = trimesh.creation.box()
    uv = (np.arange(len(box.vertices) * 2).reshape(-1, 2) % 5) / 4.0     # exact in float32
    mat = trimesh.visual.material.PBRMaterial(name="red", baseColorFactor=[255, 0, 0, 255],
                                              roughnessFactor=0.25, metallicFactor=0.5)
    box.visual = trimesh.visual.TextureVisuals(uv=uv, material=mat)
    return box


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_trimesh_mesh_round_trip(tmp_path, ext):
    box = textured_box()
    path = tmp_path / f"box{ext}"
    box.export(path)
    notes = Notes()
    [mesh] = read_gltf(path, notes=notes)
    mesh.validate()
    assert notes.messages == []
    np.testing.assert_array_equal(mesh.positions, box.vertices.astype(F32))
    np.testing.assert_array_equal(mesh.face_sizes, np.full(len(box.faces), 3))
    np.testing.assert_array_equal(mesh.corners, box.faces.reshape(-1))
    [uv] = mesh.channels
    assert (uv.name, uv.kind) == ("TEXCOORD_0", "uv")
    # trimesh stores OBJ-style UVs and writes 1 - v into the glTF; the reader flips it back.
    np.testing.assert_array_equal(uv.values[:, :2], box.visual.uv.astype(F32))
    np.testing.assert_array_equal(uv.values[:, 2], 0)
    np.testing.assert_array_equal(uv.corners, mesh.corners)
    assert mesh.material_names == ["red"]
    np.testing.assert_array_equal(mesh.material_ids, np.zeros(len(box.faces)))
    assert (mesh.meters_per_unit, mesh.up_axis) == (1.0, "Y")
    if mesh.normals is not None:
        np.testing.assert_array_equal(mesh.normals, box.vertex_normals.astype(F32))
        np.testing.assert_array_equal(mesh.normal_corners, mesh.corners)


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_trimesh_materials(tmp_path, ext):
    path = tmp_path / f"box{ext}"
    textured_box().export(path)
    [mat] = read_gltf_materials(path)
    assert mat.name == "red" and mat.index == 0
    assert mat.base_color_factor == (1.0, 0.0, 0.0, 1.0)
    assert mat.roughness_factor == 0.25 and mat.metallic_factor == 0.5


def two_box_scene() -> tuple["trimesh.Scene", np.ndarray, np.ndarray]:
    box = trimesh.creation.box()
    small = trimesh.creation.box(extents=(1, 2, 3))
    scene = trimesh.Scene()
    parent = np.array([[1, 0, 0, 10], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float)
    child = np.array([[0, -1, 0, 0], [1, 0, 0, 5], [0, 0, 1, 0], [0, 0, 0, 1]], float)   # 90 deg about Z
    scene.add_geometry(box, node_name="parent", geom_name="box", transform=parent)
    scene.add_geometry(small, node_name="child", geom_name="small", parent_node_name="parent", transform=child)
    return scene, parent, parent @ child


def world_triangles(vertices: np.ndarray, faces: np.ndarray, m: np.ndarray) -> np.ndarray:
    p = (vertices.astype(F32).astype(np.float64) @ m[:3, :3].T + m[:3, 3]).astype(F32)
    return p[faces]


def sorted_rows(tris: np.ndarray) -> np.ndarray:
    flat = tris.reshape(len(tris), -1)
    return flat[np.lexsort(flat.T[::-1])]


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_trimesh_scene_nodes_merged_in_world_space(tmp_path, ext):
    scene, parent, child_world = two_box_scene()
    path = tmp_path / f"scene{ext}"
    scene.export(path)
    [mesh] = read_gltf(path)
    mesh.validate()
    got = mesh.positions[mesh.corners.reshape(-1, 3)]
    box, small = scene.geometry["box"], scene.geometry["small"]
    want = np.concatenate([world_triangles(box.vertices, box.faces, parent),
                           world_triangles(small.vertices, small.faces, child_world)])
    np.testing.assert_array_equal(sorted_rows(got), sorted_rows(want))
    assert mesh.face_count == len(box.faces) + len(small.faces)
    np.testing.assert_array_equal(mesh.transform, np.eye(4))


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_trimesh_scene_per_node(tmp_path, ext):
    scene, parent, child_world = two_box_scene()
    path = tmp_path / f"scene{ext}"
    scene.export(path)
    meshes = {m.name: m for m in read_gltf(path, per_node=True)}
    assert set(meshes) == {"parent", "child"}
    np.testing.assert_allclose(meshes["parent"].transform, parent, atol=1e-12)
    np.testing.assert_allclose(meshes["child"].transform, child_world, atol=1e-12)
    small = scene.geometry["small"]
    np.testing.assert_array_equal(meshes["child"].positions, small.vertices.astype(F32))
    np.testing.assert_array_equal(meshes["child"].corners, small.faces.reshape(-1))


# -- hand-built files: containers and buffers -------------------------------------------------------


@pytest.mark.parametrize("how", ["glb", "data", "file"])
def test_containers(tmp_path, how):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2, 0, 2, 3]))
    [mesh] = read_gltf(g.write(tmp_path / ("q.glb" if how == "glb" else "q.gltf"), how))
    np.testing.assert_array_equal(mesh.positions, QUAD)
    np.testing.assert_array_equal(mesh.corners, [0, 1, 2, 0, 2, 3])
    assert mesh.normals is None and mesh.channels == []
    assert mesh.material_names == ["default"]
    np.testing.assert_array_equal(mesh.material_ids, [0, 0])


def test_non_indexed_triangles(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD[[0, 1, 2, 0, 2, 3]]))
    [mesh] = read_gltf(g.write(tmp_path / "q.glb"))
    np.testing.assert_array_equal(mesh.corners, np.arange(6))


def test_byte_stride_interleaved(tmp_path):
    g = Gltf()
    nrm = np.tile(np.array([0, 0, 1], F32), (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], F32)
    inter = np.concatenate([QUAD, nrm, uv], axis=1)            # 8 floats = 32 bytes per vertex
    view = g.view(inter.tobytes(), stride=32)
    pos = g.accessor(QUAD, view=view)
    nor = g.accessor(nrm, view=view, offset=12)
    tex = g.accessor(uv, view=view, offset=24)
    prim = {"attributes": {"POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex},
            "indices": g.accessor(np.array([0, 1, 2, 0, 2, 3], np.uint8))}
    one_mesh(g, prim)
    [mesh] = read_gltf(g.write(tmp_path / "s.glb"))
    np.testing.assert_array_equal(mesh.positions, QUAD)
    np.testing.assert_array_equal(mesh.normals, nrm)
    np.testing.assert_array_equal(mesh.normal_corners, mesh.corners)
    np.testing.assert_array_equal(mesh.channels[0].values[:, :2], np.stack([uv[:, 0], 1 - uv[:, 1]], 1))


def test_truncated_glb(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    path = g.write(tmp_path / "t.glb")
    path.write_bytes(path.read_bytes()[:-8])
    with pytest.raises(MeshError, match="truncated"):
        read_gltf(path)


def test_missing_external_buffer(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    path = g.write(tmp_path / "t.gltf", "file")
    (tmp_path / "my data.bin").unlink()
    with pytest.raises(MeshError, match="buffer 0: cannot read 'my%20data.bin'"):
        read_gltf(path)


def test_malformed_json_names_the_line(tmp_path):
    path = tmp_path / "bad.gltf"
    path.write_text('{\n "asset": {"version": "2.0"},\n "meshes": [,]\n}')
    with pytest.raises(MeshError) as err:
        read_gltf(path)
    assert err.value.line == 3 and "malformed" in err.value.message


def test_gltf_1_refused(tmp_path):
    path = tmp_path / "old.gltf"
    path.write_text(json.dumps({"asset": {"version": "1.0"}}))
    with pytest.raises(MeshError, match="glTF version 1.0"):
        read_gltf(path)


# -- primitive modes ----------------------------------------------------------------------------------

STRIP = np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [2, 0, 0], [2, 1, 0]], F32)


def test_triangle_strip_alternating_winding(tmp_path):
    g = Gltf()
    # triangle i = (v_i, v_{i+1+i%2}, v_{i+2-i%2}); the zig-zag bottom, top, bottom, ... faces -Z
    # (stored in reverse to check the indices are followed, not the vertex order)
    one_mesh(g, g.simple(STRIP[::-1], [5, 4, 3, 2, 1, 0], mode=5))
    [mesh] = read_gltf(g.write(tmp_path / "strip.glb"))
    np.testing.assert_array_equal(mesh.corners.reshape(-1, 3), [[5, 4, 3], [4, 2, 3], [3, 2, 1], [2, 0, 1]])
    n = tri_normal(mesh.positions, mesh.corners)
    np.testing.assert_array_equal(n[:, 2], [-1, -1, -1, -1])    # every triangle faces the same way


def test_triangle_strip_without_indices_and_degenerates_dropped(tmp_path):
    g = Gltf()
    # vertices 0..5 as a strip, then a stitch (5, 5) repeated: degenerate triangles disappear
    pos = np.concatenate([STRIP, STRIP[5:6]])
    one_mesh(g, g.simple(pos, [0, 1, 2, 3, 3, 6], mode=5))
    [mesh] = read_gltf(g.write(tmp_path / "strip.glb"))
    np.testing.assert_array_equal(mesh.corners.reshape(-1, 3), [[0, 1, 2], [1, 3, 2]])
    g = Gltf()
    one_mesh(g, g.simple(STRIP[:4], mode=5))
    [mesh] = read_gltf(g.write(tmp_path / "strip2.glb"))
    np.testing.assert_array_equal(mesh.corners.reshape(-1, 3), [[0, 1, 2], [1, 3, 2]])


def test_triangle_fan(tmp_path):
    g = Gltf()
    fan = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 1, 0]], F32)
    one_mesh(g, g.simple(fan, [0, 1, 2, 3, 4], mode=6))
    [mesh] = read_gltf(g.write(tmp_path / "fan.glb"))
    np.testing.assert_array_equal(mesh.corners.reshape(-1, 3), [[1, 2, 0], [2, 3, 0], [3, 4, 0]])
    assert (tri_normal(mesh.positions, mesh.corners)[:, 2] > 0).all()   # counter-clockwise: +Z


def test_points_and_lines_skipped_with_a_note(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, mode=0))
    g.mesh(g.simple(QUAD, [0, 1, 1, 2], mode=1))
    g.node(mesh=1)
    g.mesh(g.simple(QUAD, [0, 1, 2]))
    g.node(mesh=2)
    notes = Notes()
    [mesh] = read_gltf(g.write(tmp_path / "mix.glb"), notes=notes)
    assert mesh.face_count == 1
    assert any("POINTS primitive skipped" in n for n in notes.messages)
    assert any("LINES primitive skipped" in n for n in notes.messages)


def test_only_lines_is_an_error(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 1, 2], mode=1))
    with pytest.raises(MeshError, match="no triangle meshes"):
        read_gltf(g.write(tmp_path / "lines.glb"))


def test_triangles_count_not_multiple_of_three(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2, 3]))
    with pytest.raises(MeshError, match="mesh 0 primitive 0: TRIANGLES with 4 indices"):
        read_gltf(g.write(tmp_path / "t.glb"))


# -- accessors ------------------------------------------------------------------------------------------


def test_sparse_accessor_over_a_buffer_view(tmp_path):
    g = Gltf()
    idx = g.view(np.array([1, 3], np.uint16).tobytes())
    val = g.view(np.array([[5, 6, 7], [8, 9, 10]], F32).tobytes())
    pos = g.accessor(QUAD, sparse={"count": 2, "indices": {"bufferView": idx, "componentType": 5123},
                                   "values": {"bufferView": val}})
    one_mesh(g, {"attributes": {"POSITION": pos}, "indices": g.accessor(np.array([0, 1, 2, 0, 2, 3], np.uint8))})
    [mesh] = read_gltf(g.write(tmp_path / "sp.glb"))
    want = QUAD.copy()
    want[1], want[3] = (5, 6, 7), (8, 9, 10)
    np.testing.assert_array_equal(mesh.positions, want)


def test_sparse_accessor_without_buffer_view_starts_from_zeros(tmp_path):
    g = Gltf()
    idx = g.view(np.array([2], np.uint8).tobytes())
    val = g.view(np.array([[1, 1, 0]], F32).tobytes())
    pos = g.accessor(np.zeros((0, 3), F32), count=3, type_="VEC3", ct=5126,
                     sparse={"count": 1, "indices": {"bufferView": idx, "componentType": 5121},
                             "values": {"bufferView": val}})
    one_mesh(g, {"attributes": {"POSITION": pos}})
    [mesh] = read_gltf(g.write(tmp_path / "sp.glb"))
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [0, 0, 0], [1, 1, 0]])


def test_sparse_index_out_of_range(tmp_path):
    g = Gltf()
    idx = g.view(np.array([4], np.uint8).tobytes())
    val = g.view(np.array([[1, 1, 0]], F32).tobytes())
    pos = g.accessor(QUAD, name="P", sparse={"count": 1, "indices": {"bufferView": idx, "componentType": 5121},
                                             "values": {"bufferView": val}})
    one_mesh(g, {"attributes": {"POSITION": pos}, "indices": g.accessor(np.array([0, 1, 2], np.uint8))})
    with pytest.raises(MeshError, match="accessor 0 'P' .*sparse index 4 is past its 4 elements"):
        read_gltf(g.write(tmp_path / "sp.glb"))


def test_normalized_texcoords_colors_and_normals(tmp_path):
    g = Gltf()
    uv16 = np.array([[0, 65535], [65535, 0], [32768, 16384], [0, 0]], np.uint16)
    uv8 = np.array([[0, 255], [255, 0], [51, 102], [0, 0]], np.uint8)
    col8 = np.array([[255, 0, 0, 255], [0, 255, 0, 128], [0, 0, 255, 0], [51, 51, 51, 51]], np.uint8)
    nrm8 = np.array([[0, 0, 127], [0, 0, -128], [127, 0, 0], [0, -127, 0]], np.int8)
    prim = g.simple(QUAD, [0, 1, 2, 0, 2, 3],
                    TEXCOORD_0=g.accessor(uv16, normalized=True),
                    TEXCOORD_1=g.accessor(uv8, normalized=True),
                    COLOR_0=g.accessor(col8, normalized=True),
                    NORMAL=g.accessor(nrm8, normalized=True))
    one_mesh(g, prim)
    [mesh] = read_gltf(g.write(tmp_path / "n.glb"))
    ch = {c.name: c for c in mesh.channels}
    assert list(ch) == ["TEXCOORD_0", "TEXCOORD_1", "COLOR_0"]
    u16 = uv16.astype(F32) / F32(65535)
    np.testing.assert_array_equal(ch["TEXCOORD_0"].values[:, 0], u16[:, 0])
    np.testing.assert_array_equal(ch["TEXCOORD_0"].values[:, 1], F32(1) - u16[:, 1])
    u8 = uv8.astype(F32) / F32(255)
    np.testing.assert_array_equal(ch["TEXCOORD_1"].values[:, :2], np.stack([u8[:, 0], F32(1) - u8[:, 1]], 1))
    assert ch["COLOR_0"].kind == "color"
    np.testing.assert_array_equal(ch["COLOR_0"].values, col8[:, :3].astype(F32) / F32(255))
    np.testing.assert_array_equal(mesh.normals[:2], [[0, 0, 1], [0, 0, -1]])    # -128 clamps to -1


def test_color_vec3_float(tmp_path):
    g = Gltf()
    col = np.array([[0.5, 0.25, 1], [0, 0, 0], [1, 1, 1], [0.125, 0.5, 0.75]], F32)
    one_mesh(g, g.simple(QUAD, [0, 1, 2], COLOR_0=g.accessor(col)))
    [mesh] = read_gltf(g.write(tmp_path / "c.glb"))
    [c] = mesh.channels
    assert (c.name, c.kind) == ("COLOR_0", "color")
    np.testing.assert_array_equal(c.values, col)
    np.testing.assert_array_equal(c.corners, [0, 1, 2])


def test_bad_buffer_view_index_names_the_accessor(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["accessors"][0]["bufferView"] = 9
    g.doc["accessors"][0]["name"] = "positions"
    with pytest.raises(MeshError, match=r"accessor 0 'positions' \(mesh 0 primitive 0 POSITION\) refers to "
                                        r"bufferView 9, but the file has 2"):
        read_gltf(g.write(tmp_path / "b.glb"))


def test_count_past_the_buffer_names_the_accessor(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["accessors"][0]["count"] = 5
    with pytest.raises(MeshError, match=r"accessor 0 \(mesh 0 primitive 0 POSITION\): 5 elements of 12 bytes"
                                        r".*need 60 bytes, but bufferView 0 has 48"):
        read_gltf(g.write(tmp_path / "b.glb"))


def test_buffer_view_past_the_buffer(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["bufferViews"][1]["byteLength"] = 4096
    with pytest.raises(MeshError, match=r"bufferView 1 \(bytes 48\.\.4144\) runs past the end of buffer 0"):
        read_gltf(g.write(tmp_path / "b.glb"))


def test_index_past_the_vertices(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 7]))
    with pytest.raises(MeshError, match=r"accessor 1 \(mesh 0 primitive 0 indices\): index 7 at position 2"):
        read_gltf(g.write(tmp_path / "b.glb"))


def test_attribute_count_mismatch(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2], NORMAL=g.accessor(np.zeros((3, 3), F32))))
    with pytest.raises(MeshError, match="NORMAL.* has 3 elements, but POSITION has 4"):
        read_gltf(g.write(tmp_path / "b.glb"))


def test_wrong_accessor_type(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2], TEXCOORD_0=g.accessor(np.zeros((4, 3), F32))))
    with pytest.raises(MeshError, match="TEXCOORD_0.* has type VEC3: expected VEC2"):
        read_gltf(g.write(tmp_path / "b.glb"))


# -- compression ------------------------------------------------------------------------------------------


def test_draco_required_is_refused(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    with pytest.raises(MeshError, match=r"Draco-compressed \(KHR_draco_mesh_compression\).*gltf-transform"):
        read_gltf(g.write(tmp_path / "d.glb"))
    with pytest.raises(MeshError, match="Draco-compressed"):
        read_gltf_materials(tmp_path / "d.glb")


def test_draco_on_a_primitive_is_refused(tmp_path):
    g = Gltf()
    prim = g.simple(QUAD, [0, 1, 2])
    prim["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    one_mesh(g, prim)
    g.doc["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    with pytest.raises(MeshError, match="Draco-compressed"):
        read_gltf(g.write(tmp_path / "d.glb"))


def test_meshopt_is_refused(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["bufferViews"][0]["extensions"] = {"EXT_meshopt_compression": {"buffer": 0, "byteLength": 48,
                                                                         "byteStride": 12, "count": 4,
                                                                         "mode": "ATTRIBUTES"}}
    g.doc["extensionsUsed"] = ["EXT_meshopt_compression"]
    with pytest.raises(MeshError, match=r"meshopt-compressed \(EXT_meshopt_compression\).*decompress"):
        read_gltf(g.write(tmp_path / "m.glb"))
    g.doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    with pytest.raises(MeshError, match="meshopt-compressed"):
        read_gltf(g.write(tmp_path / "m2.glb"))


# -- nodes and scenes ---------------------------------------------------------------------------------------


def test_node_hierarchy_trs_and_matrix(tmp_path):
    g = Gltf()
    m = g.mesh(g.simple(QUAD, [0, 1, 2, 0, 2, 3], NORMAL=g.accessor(np.tile(np.array([1, 1, 0], F32)
                                                                             / np.sqrt(F32(2)), (4, 1)))))
    s = np.sqrt(0.5)
    # grandchild: column-major matrix = translate (0, 0, 5)
    gc = g.node(root=False, mesh=m, name="gc", matrix=[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1])
    # child: 90 degrees about Z, then scale x by 2 (scale applies first)
    ch = g.node(root=False, mesh=m, name="child", rotation=[0, 0, s, s], scale=[2, 1, 1], children=[gc])
    g.node(name="root", translation=[10, 0, 0], children=[ch])
    path = g.write(tmp_path / "h.glb")

    rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float)
    child = np.eye(4)
    child[:3, :3] = rz @ np.diag([2, 1, 1])
    child[:3, 3] = (10, 0, 0)
    grand = child.copy()
    grand[:3, 3] = child[:3, :3] @ (0, 0, 5) + child[:3, 3]

    nodes = read_gltf(path, per_node=True)
    assert [n.name for n in nodes] == ["child", "gc"]
    np.testing.assert_allclose(nodes[0].transform, child, atol=1e-12)
    np.testing.assert_allclose(nodes[1].transform, grand, atol=1e-12)
    np.testing.assert_array_equal(nodes[0].positions, QUAD)        # local positions
    assert nodes[0].positions is nodes[1].positions                 # one mesh, read once

    [world] = read_gltf(path)
    # x -> 2x, then rotate: (x, y) -> (-y, 2x); then + (10, 0, 0) and + (0, 0, 5) for gc
    want_child = np.stack([10 - QUAD[:, 1], 2 * QUAD[:, 0], QUAD[:, 2]], 1).astype(F32)
    want_gc = want_child + np.array([0, 0, 5], F32)
    np.testing.assert_allclose(world.positions, np.concatenate([want_child, want_gc]), atol=1e-6)
    # normal (1, 1, 0)/sqrt2 through inverse transpose: scale x by 1/2 -> (0.5, 1, 0), rotate -> (-1, 0.5, 0)
    n = np.array([-1, 0.5, 0]) / np.linalg.norm([-1, 0.5, 0])
    np.testing.assert_allclose(world.normals, np.tile(n, (8, 1)), atol=1e-6)
    np.testing.assert_array_equal(world.corners, [0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7])
    assert world.name == "h"


def test_world_positions_float32_exact(tmp_path):
    g = Gltf()
    pts = np.array([[0.1, 0.2, 0.3], [1.5, -2.25, 3], [7, 8, 9]], F32)
    g.node(mesh=g.mesh(g.simple(pts)), translation=[0.5, -1, 2], scale=[2, 2, 2])
    [mesh] = read_gltf(g.write(tmp_path / "x.glb"))
    np.testing.assert_array_equal(mesh.positions, (pts.astype(np.float64) * 2 + [0.5, -1, 2]).astype(F32))


def test_mirroring_transform_reverses_winding(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(g.simple(QUAD, [0, 1, 2])), scale=[-1, 1, 1])
    path = g.write(tmp_path / "mirror.glb")
    [mesh] = read_gltf(path)
    np.testing.assert_array_equal(mesh.positions[:3], [[0, 0, 0], [-1, 0, 0], [-1, 1, 0]])
    np.testing.assert_array_equal(mesh.corners, [0, 2, 1])
    assert tri_normal(mesh.positions, mesh.corners)[0, 2] > 0       # still faces +Z, as in the file
    [local] = read_gltf(path, per_node=True)
    np.testing.assert_array_equal(local.corners, [0, 1, 2])


def test_default_scene_is_used(tmp_path):
    g = Gltf()
    a = g.mesh(g.simple(QUAD, [0, 1, 2]), name="a")
    b = g.mesh(g.simple(QUAD + 5, [0, 1, 2, 0, 2, 3]), name="b")
    g.node(mesh=a)
    g.doc["nodes"].append({"mesh": b})
    g.doc["scenes"].append({"nodes": [1]})
    g.doc["scene"] = 1
    [mesh] = read_gltf(g.write(tmp_path / "sc.glb"), per_node=True)
    assert mesh.name == "b" and mesh.face_count == 2
    del g.doc["scene"]
    [mesh] = read_gltf(g.write(tmp_path / "sc0.glb"), per_node=True)
    assert mesh.name == "a"


def test_no_scenes_reads_every_mesh(tmp_path):
    g = Gltf()
    g.mesh(g.simple(QUAD, [0, 1, 2]), name="a")
    g.mesh(g.simple(QUAD, [0, 2, 3]), name="b")
    del g.doc["scenes"], g.doc["scene"]
    meshes = read_gltf(g.write(tmp_path / "ns.glb"), per_node=True)
    assert [m.name for m in meshes] == ["a", "b"]
    np.testing.assert_array_equal(meshes[1].transform, np.eye(4))


def test_node_cycle_is_an_error(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(g.simple(QUAD, [0, 1, 2])), children=[0])
    with pytest.raises(MeshError, match="node 0 is reached twice"):
        read_gltf(g.write(tmp_path / "cyc.glb"))


# -- materials -------------------------------------------------------------------------------------------------


def test_material_names_and_ids(tmp_path):
    g = Gltf()
    g.doc["materials"] = [{"name": "red"}, {}, {"name": "red"}]
    prims = [g.simple(QUAD, [0, 1, 2]), g.simple(QUAD, [0, 2, 3]), g.simple(QUAD, [0, 1, 3]),
             g.simple(QUAD, [1, 2, 3])]
    prims[0]["material"], prims[1]["material"], prims[2]["material"] = 1, 0, 2
    g.node(mesh=g.mesh(*prims))
    [mesh] = read_gltf(g.write(tmp_path / "m.glb"))
    assert mesh.material_names == ["red", "material_1", "red_2", "default"]
    np.testing.assert_array_equal(mesh.material_ids, [1, 0, 2, 3])
    mats = read_gltf_materials(tmp_path / "m.glb")
    assert [m.name for m in mats] == ["red", "material_1", "red_2"]


def test_material_out_of_range(tmp_path):
    g = Gltf()
    prim = g.simple(QUAD, [0, 1, 2])
    prim["material"] = 3
    one_mesh(g, prim)
    with pytest.raises(MeshError, match="mesh 0 primitive 0 refers to material 3, but the file has 0"):
        read_gltf(g.write(tmp_path / "m.glb"))


def test_pbr_parameters_and_textures(tmp_path):
    g = Gltf()
    png = b"\x89PNG\r\n\x1a\nnot really"
    g.doc["images"] = [{"uri": "tex%20dir/albedo.png"}, {"bufferView": g.view(png), "mimeType": "image/png"}]
    g.doc["textures"] = [{"source": 0}, {"source": 1}]
    g.doc["materials"] = [{
        "name": "paint",
        "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 0.75],
                                 "baseColorTexture": {"index": 0, "texCoord": 1,
                                                      "extensions": {"KHR_texture_transform": {"scale": [2, 2]}}},
                                 "metallicFactor": 0.125, "roughnessFactor": 0.625,
                                 "metallicRoughnessTexture": {"index": 1}},
        "emissiveFactor": [1, 0.5, 0], "alphaMode": "MASK", "alphaCutoff": 0.25, "doubleSided": True,
    }, {}]
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    path = g.write(tmp_path / "pbr.glb")
    paint, plain = read_gltf_materials(path)
    assert paint.base_color_factor == (0.5, 0.25, 1.0, 0.75)
    assert (paint.metallic_factor, paint.roughness_factor) == (0.125, 0.625)
    assert paint.base_color_texture.uri == "tex%20dir/albedo.png"
    assert paint.base_color_texture.path == (tmp_path / "tex dir" / "albedo.png").resolve()
    assert paint.base_color_texture.texcoord == 1
    assert paint.base_color_texture.transform == {"scale": [2, 2]}
    mr = paint.metallic_roughness_texture
    assert (mr.image, mr.uri, mr.path, mr.mime_type) == (1, None, None, "image/png")
    assert read_gltf_image(path, 1) == (png, "image/png")
    assert paint.emissive_factor == (1.0, 0.5, 0.0)
    assert (paint.alpha_mode, paint.alpha_cutoff, paint.double_sided) == ("MASK", 0.25, True)
    assert plain.name == "material_1"
    assert (plain.base_color_factor, plain.metallic_factor, plain.roughness_factor) == ((1, 1, 1, 1), 1.0, 1.0)
    assert plain.base_color_texture is None


def test_data_uri_image(tmp_path):
    g = Gltf()
    g.doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(b"abc").decode()}]
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    assert read_gltf_image(g.write(tmp_path / "i.glb"), 0) == (b"abc", "image/png")


def test_mixed_normals_get_flat_normals_where_missing(tmp_path):
    g = Gltf()
    with_n = g.simple(QUAD, [0, 1, 2], NORMAL=g.accessor(np.tile(np.array([0, 0, 1], F32), (4, 1))))
    flipped = g.simple(QUAD, [0, 2, 1])
    g.node(mesh=g.mesh(with_n, flipped))
    [mesh] = read_gltf(g.write(tmp_path / "n.glb"))
    np.testing.assert_array_equal(mesh.normals[mesh.normal_corners], [[0, 0, 1]] * 3 + [[0, 0, -1]] * 3)


def test_bad_material_factor(tmp_path):
    g = Gltf()
    g.doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0, "red"]}}]
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    with pytest.raises(MeshError, match=r"material 0 baseColorFactor: expected 4 numbers, got \[1, 0, 'red'\]"):
        read_gltf_materials(g.write(tmp_path / "m.glb"))


def test_unapplied_required_extension_is_noted(tmp_path):
    g = Gltf()
    one_mesh(g, g.simple(QUAD, [0, 1, 2]))
    g.doc["extensionsRequired"] = ["KHR_mesh_quantization", "KHR_texture_transform"]
    notes = Notes()
    read_gltf(g.write(tmp_path / "e.glb"), notes=notes)
    assert notes.messages == ["required extension KHR_texture_transform is not applied (material extensions are passed "
                     "on as written in GltfMaterial.extensions)"]


def _paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


def test_every_malformed_field_gives_a_mesh_error(tmp_path):
    """Replace each JSON value of a full-featured file by values of the wrong kind: the reader
    either still reads it or raises MeshError, never another exception. (Run without the
    catch-all wrapper, so each case must be handled where it occurs.)"""
    g = Gltf()
    g.doc["materials"] = [{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    g.doc["textures"], g.doc["images"] = [{"source": 0}], [{"uri": "a.png"}]
    idx = g.view(np.array([1], np.uint8).tobytes())
    val = g.view(np.array([[5, 6, 7]], F32).tobytes())
    prim = g.simple(QUAD, [0, 1, 2, 0, 2, 3], TEXCOORD_0=g.accessor(np.zeros((4, 2), F32)),
                    NORMAL=g.accessor(np.tile(np.array([0, 0, 1], F32), (4, 1))))
    prim["material"] = 0
    g.doc["accessors"][prim["attributes"]["POSITION"]]["sparse"] = {
        "count": 1, "indices": {"bufferView": idx, "componentType": 5121}, "values": {"bufferView": val}}
    g.node(mesh=g.mesh(prim), rotation=[0, 0, 0, 1], children=[])
    base = json.loads(json.dumps(g.doc))
    checked = 0
    for path in list(_paths(base)):
        for bad in ("x", None, -1, [], {}, 1.5, True):
            g.doc = json.loads(json.dumps(base))
            parent = g.doc
            for k in path[:-1]:
                parent = parent[k]
            parent[path[-1]] = bad
            file = g.write(tmp_path / "f.glb")
            for fn in (read_gltf.__wrapped__, read_gltf_materials.__wrapped__):
                try:
                    fn(file)
                except MeshError:
                    pass
            checked += 1
    assert checked > 500
