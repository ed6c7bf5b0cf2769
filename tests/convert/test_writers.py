"""OBJ/PLY/GLB outputs keep what they read (materials by face with their names, normals, UVs),
and .vrmesh -> OBJ/PLY/GLB welds what voxels duplicate: round trips through .vrmesh on a
real-world-shaped mesh (several materials, UV seams, quads and n-gons, split normals)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.pipeline import ConvertOptions, convert
from vrtools.convert.readers.gltf import read_gltf
from vrtools.convert.readers.obj import load_obj, read_obj
from vrtools.convert.readers.ply import read_ply
from vrtools.convert.triangulate import triangulate
from vrtools.convert.writers import write_glb


def real_world_obj(tmp_path: Path) -> Path:
    """A 6x4 grid of cells, each a quad, a pentagon (a corner split) or a hexagon; three
    materials in groups; UVs with a seam down the middle (corners left and right of x = 3 use
    their own vt); a normal per corner, split along the seam."""
    lines = ["mtllib grid.mtl", "o grid"]
    nx, ny = 6, 4
    vid = {}
    for j in range(ny + 1):
        for i in range(nx + 1):
            vid[(i, j)] = len(vid) + 1
            z = 0.1 * math.sin(i) * math.cos(j)
            lines.append(f"v {i} {j} {z:.6f}")
    mids, sides = {}, {}
    for j in range(ny):
        for i in range(nx):
            if (i + j) % 3:
                mids[(i, j)] = len(vid) + len(mids) + len(sides) + 1
                lines.append(f"v {i + 0.5} {j} 0.05")
            if (i + j) % 3 == 2:
                sides[(i, j)] = len(vid) + len(mids) + len(sides) + 1
                lines.append(f"v {i + 1} {j + 0.5} 0.02")
    vt = {}
    for side in (0, 1):
        for j in range(ny + 1):
            for i in range(nx + 1):
                vt[(side, i, j)] = len(vt) + 1
                lines.append(f"vt {i / nx:.6f} {j / ny + 0.5 * side:.6f}")
    mid_vt = len(vt) + 1
    lines.append("vt 0.5 0.5")
    lines += ["vn 0 0 1", "vn 0.1 0 0.995", "vn -0.1 0 0.995"]
    for j in range(ny):
        lines.append(f"usemtl {['Wood Oak', 'metal', 'glass'][j % 3]}")
        for i in range(nx):
            side = 0 if i < 3 else 1
            normal = 2 if i == 2 else 3 if i == 3 else 1
            ring = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            corners = [f"{vid[c]}/{vt[(side, *c)]}/{normal}" for c in ring]
            if (i, j) in sides:                       # a hexagon: a corner on the right edge too
                corners.insert(2, f"{sides[(i, j)]}/{mid_vt}/1")
            if (i, j) in mids:                        # a pentagon: a corner on the bottom edge
                corners.insert(1, f"{mids[(i, j)]}/{mid_vt}/1")
            lines.append("f " + " ".join(corners))
    (tmp_path / "grid.mtl").write_text("newmtl Wood Oak\nKd 0.6 0.4 0.2\nnewmtl metal\nKd 0.9 0.9 0.9\n"
                                       "newmtl glass\nKd 0.1 0.2 0.3\n")
    path = tmp_path / "grid.obj"
    path.write_text("\n".join(lines) + "\n")
    return path


def corner_table(tri) -> dict:
    """Each triangle by its (rounded) corner positions: material name and each corner's UV and
    normal, so that two meshes compare whatever their face and vertex order."""
    names = tri.material_names
    uv = next((c for c in tri.channels if c.kind == "uv"), None)
    out = {}
    for t in range(tri.triangle_count):
        corners = []
        for k in range(3):
            p = tuple(np.round(tri.positions[tri.faces[t, k]].astype(np.float64), 5))
            u = tuple(np.round(uv.values[uv.corners[t, k], :2].astype(np.float64), 5)) if uv is not None else None
            n = None
            if tri.normals is not None:
                v = tri.normals[tri.normal_faces[t, k]].astype(np.float64)
                n = tuple(np.round(v / np.linalg.norm(v), 4))
            corners.append((p, u, n))
        start = min(range(3), key=lambda k: corners[k])
        key = tuple(corners[(start + k) % 3] for k in range(3))
        mat = names[tri.material_ids[t]] if tri.material_ids is not None else None
        assert key not in out
        out[key] = mat
    return out


def area(tri) -> float:
    p = tri.positions.astype(np.float64)[tri.faces]
    return float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum() / 2)


def test_obj_to_vrmesh_to_obj_keeps_everything(tmp_path: Path) -> None:
    src = real_world_obj(tmp_path)
    source = load_obj(src)
    assert (source.mesh.face_sizes > 4).any() and (source.mesh.face_sizes == 4).any()
    want, _ = triangulate(read_obj(src))
    vrmesh = tmp_path / "grid.vrmesh"
    convert([str(src)], str(vrmesh), ConvertOptions(faces_per_voxel=8))      # several voxels
    out = tmp_path / "back" / "grid.obj"
    out.parent.mkdir()
    result = convert([str(vrmesh)], str(out))
    assert sorted(result.files) == sorted([str(out), str(out.with_suffix(".mtl"))])
    back = load_obj(out)
    assert back.mtllibs == [str(out.with_suffix(".mtl"))] and Path(back.mtllibs[0]).is_file()
    assert {m.name for m in back.materials} == {"Wood Oak", "metal", "glass"}
    got, _ = triangulate(back.mesh)
    assert got.triangle_count == want.triangle_count
    assert area(got) == pytest.approx(area(want), rel=1e-6)
    assert corner_table(got) == corner_table(want)
    assert len(back.mesh.positions) == len(source.mesh.positions)     # the voxels' duplicates welded
    text = out.read_text()
    assert text.count("usemtl ") >= 3 and "\nvn " in text and "\nvt " in text


def test_glb_to_vrmesh_to_glb_keeps_everything(tmp_path: Path) -> None:
    src_obj = real_world_obj(tmp_path)
    want, _ = triangulate(read_obj(src_obj))
    src = tmp_path / "grid.glb"
    write_glb(str(src), want)
    first = read_gltf(src)[0]
    got0, _ = triangulate(first)
    assert corner_table(got0) == corner_table(want)             # the writer and reader agree
    vrmesh = tmp_path / "grid.vrmesh"
    convert([str(src)], str(vrmesh), ConvertOptions(faces_per_voxel=8))
    out = tmp_path / "back.glb"
    convert([str(vrmesh)], str(out))
    back = read_gltf(out)[0]
    got, _ = triangulate(back)
    assert got.triangle_count == want.triangle_count
    assert area(got) == pytest.approx(area(want), rel=1e-6)
    assert corner_table(got) == corner_table(want)
    assert len(back.positions) == len(first.positions)          # one vertex per distinct corner, as before
    import json
    import struct
    data = out.read_bytes()
    (n,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + n])
    assert len(doc["meshes"][0]["primitives"]) == 3
    assert sorted(m["name"] for m in doc["materials"]) == ["Wood Oak", "glass", "metal"]


def test_ply_out_keeps_materials_normals_and_uvs(tmp_path: Path) -> None:
    src = real_world_obj(tmp_path)
    want, _ = triangulate(read_obj(src))
    out = tmp_path / "grid.ply"
    convert([str(src)], str(out))
    header = out.read_bytes()[:2000].split(b"end_header")[0].decode()
    for prop in ("property float nx", "property float s", "property float t", "property int material_index",
                 "comment material 0 Wood Oak"):
        assert prop in header
    got, _ = triangulate(read_ply(out))
    assert corner_table(got) == corner_table(want)
