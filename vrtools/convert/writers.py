"""OBJ (+ .mtl), PLY and GLB writers for a :class:`~vrtools.vray.mesh.TriMesh` that keep what it
has: per-face materials with their names, normals, the first UV channel and a per-vertex colour
channel. Own code on NumPy (no trimesh: it welds, drops materials and splits UVs lossily).

- OBJ: ``v`` (with ``r g b`` when the colour channel is per vertex), ``vt``, ``vn`` and ``f
  v/vt/vn`` corners indexed separately, as the TriMesh stores them (nothing is split or welded);
  ``usemtl`` for every run of faces of one material, in face order; the ``.mtl`` beside it (same
  stem) names every material, ``mtllib`` names it. Both files are written as one transaction.
- PLY (binary little-endian): one vertex per distinct (position, normal, UV, colour) corner, with
  ``nx ny nz``, ``s t`` and ``red green blue`` (uchar) properties when present; faces carry an
  ``int material_index`` named by ``comment material <index> <name>`` header lines (what the PLY
  reader reads back).
- GLB (glTF 2.0 binary): one vertex per distinct corner as for PLY, shared by one primitive per
  material (each with its material, named); ``TEXCOORD_0`` with glTF's V flipped back
  (``1 - v``), unit ``NORMAL``s, ``COLOR_0``.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from .._fsutil import atomic_write_bytes, write_files
from ..vray.mesh import MapChannel, TriMesh

__all__ = ["write_glb", "write_mesh_file", "write_obj", "write_ply"]


def _uv(tri: TriMesh) -> MapChannel | None:
    return next((c for c in tri.channels if c.kind == "uv"), None)


def _color(tri: TriMesh) -> MapChannel | None:
    return next((c for c in tri.channels if c.kind == "color"), None)


def _material_names(tri: TriMesh) -> list[str]:
    """One name per material id (ids past the names get ``material_<id>``)."""
    if tri.material_ids is None:
        return list(tri.material_names[:1])
    top = int(tri.material_ids.max()) + 1 if tri.material_ids.size else 0
    names = list(tri.material_names) + [f"material_{i}" for i in range(len(tri.material_names), top)]
    seen: set[str] = set()
    out = []
    for i, n in enumerate(names):                 # unique and non-empty, so a reader maps them back
        n = (n or f"material_{i}").replace("\n", " ").strip() or f"material_{i}"
        while n in seen:
            n += "_"
        seen.add(n)
        out.append(n)
    return out


def _rows(fmt: str, arr: np.ndarray) -> str:
    """Lines of ``fmt % row`` for each row (a C-speed join)."""
    if arr.shape[0] == 0:
        return ""
    return "\n".join(map(fmt.__mod__, map(tuple, arr.tolist()))) + "\n"


def write_obj(path: str, tri: TriMesh, *, diffuse: dict[str, tuple[float, float, float]] | None = None) -> list[str]:
    """Write ``tri`` as OBJ (and its .mtl when it has materials); returns the files written."""
    out = Path(path)
    names = _material_names(tri)
    mtl = out.with_suffix(".mtl") if names else None
    head = ["# written by vrtool convert"]
    if mtl is not None:
        head.append(f"mtllib {mtl.name}")
    head.append(f"o {tri.name or out.stem}")
    parts = ["\n".join(head) + "\n"]
    col = _color(tri)
    if col is not None and col.corners.shape == tri.faces.shape and np.array_equal(col.corners, tri.faces) \
            and len(col.values) == len(tri.positions):
        parts.append(_rows("v %.9g %.9g %.9g %.6g %.6g %.6g", np.hstack([tri.positions, col.values])))
    else:
        parts.append(_rows("v %.9g %.9g %.9g", tri.positions))
    uv = _uv(tri)
    if uv is not None:
        parts.append(_rows("vt %.9g %.9g", uv.values[:, :2]))
    has_n = tri.normals is not None and tri.normal_faces is not None
    if has_n:
        parts.append(_rows("vn %.9g %.9g %.9g", tri.normals))   # type: ignore[arg-type]
    cols = [tri.faces + 1]
    if uv is not None:
        cols.append(uv.corners + 1)
    if has_n:
        cols.append(tri.normal_faces + 1)                         # type: ignore[operator]
    corner = np.stack(cols, axis=2).reshape(tri.triangle_count, -1)
    fmt = {1: "%d", 2: "%d/%d", 3: "%d/%d/%d"}[len(cols)] if uv is not None or not has_n else "%d//%d"
    face_fmt = "f " + " ".join([fmt] * 3)
    if tri.material_ids is None or not names:
        if names:
            parts.append(f"usemtl {names[0]}\n")
        parts.append(_rows(face_fmt, corner))
    else:
        ids = tri.material_ids
        starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
        ends = np.r_[starts[1:], len(ids)]
        for s, e in zip(starts.tolist(), ends.tolist()):
            parts.append(f"usemtl {names[int(ids[s])]}\n")
            parts.append(_rows(face_fmt, corner[s:e]))
    files = [(str(out), "".join(parts).encode("utf-8"))]
    if mtl is not None:
        lines = ["# written by vrtool convert"]
        for n in names:
            kd = (diffuse or {}).get(n, (0.8, 0.8, 0.8))
            lines += ["", f"newmtl {n}", f"Kd {kd[0]:.6g} {kd[1]:.6g} {kd[2]:.6g}"]
        files.append((str(mtl), ("\n".join(lines) + "\n").encode("utf-8")))
    write_files(files)
    return [f for f, _ in files]


def _split_vertices(tri: TriMesh, flip_v: bool = False) -> dict[str, np.ndarray]:
    """One vertex per distinct (position, normal, UV, colour) index combination of the corners:
    the per-vertex arrays and (T, 3) faces into them."""
    keys = [tri.faces.reshape(-1)]
    has_n = tri.normals is not None and tri.normal_faces is not None
    uv, col = _uv(tri), _color(tri)
    if has_n:
        keys.append(tri.normal_faces.reshape(-1))                 # type: ignore[union-attr]
    if uv is not None:
        keys.append(uv.corners.reshape(-1))
    if col is not None:
        keys.append(col.corners.reshape(-1))
    if len(keys) == 1:
        used, inverse = np.unique(keys[0], return_inverse=True)
        table = used[:, None]
    else:
        table, inverse = np.unique(np.stack(keys, axis=1), axis=0, return_inverse=True)
    out = {"faces": inverse.reshape(-1, 3).astype(np.uint32), "position": tri.positions[table[:, 0]]}
    k = 1
    if has_n:
        n = tri.normals[table[:, k]].astype(np.float64)            # type: ignore[index]
        length = np.linalg.norm(n, axis=1)
        n[length > 0] /= length[length > 0, None]
        n[~(length > 0)] = (0.0, 0.0, 1.0)
        out["normal"] = n.astype(np.float32)
        k += 1
    if uv is not None:
        t = uv.values[table[:, k], :2].astype(np.float32)
        if flip_v:
            t[:, 1] = np.float32(1.0) - t[:, 1]
        out["uv"] = t
        k += 1
    if col is not None:
        out["color"] = np.clip(col.values[table[:, k]], 0.0, 1.0).astype(np.float32)
    return out


def write_ply(path: str, tri: TriMesh) -> list[str]:
    """Write ``tri`` as a binary little-endian PLY (see the module docstring)."""
    v = _split_vertices(tri)
    n_vert = len(v["position"])
    names = _material_names(tri) if tri.material_ids is not None else []
    head = ["ply", "format binary_little_endian 1.0", "comment written by vrtool convert"]
    head += [f"comment material {i} {n}" for i, n in enumerate(names)]
    head += [f"element vertex {n_vert}", "property float x", "property float y", "property float z"]
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if "normal" in v:
        head += ["property float nx", "property float ny", "property float nz"]
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    if "uv" in v:
        head += ["property float s", "property float t"]
        fields += [("s", "<f4"), ("t", "<f4")]
    if "color" in v:
        head += ["property uchar red", "property uchar green", "property uchar blue"]
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    verts = np.zeros(n_vert, np.dtype(fields))
    for i, a in enumerate("xyz"):
        verts[a] = v["position"][:, i]
    if "normal" in v:
        for i, a in enumerate(("nx", "ny", "nz")):
            verts[a] = v["normal"][:, i]
    if "uv" in v:
        verts["s"], verts["t"] = v["uv"][:, 0], v["uv"][:, 1]
    if "color" in v:
        c = np.rint(v["color"] * 255).astype(np.uint8)
        verts["red"], verts["green"], verts["blue"] = c[:, 0], c[:, 1], c[:, 2]
    t = tri.triangle_count
    head += [f"element face {t}", "property list uchar int vertex_indices"]
    ffields = [("n", "u1"), ("v", "<i4", (3,))]
    if names:
        head.append("property int material_index")
        ffields.append(("m", "<i4"))
    faces = np.zeros(t, np.dtype(ffields))
    faces["n"] = 3
    faces["v"] = v["faces"]
    if names:
        faces["m"] = tri.material_ids
    head.append("end_header")
    atomic_write_bytes(path, ("\n".join(head) + "\n").encode("latin-1", "replace") + verts.tobytes() + faces.tobytes())
    return [path]


def write_glb(path: str, tri: TriMesh) -> list[str]:
    """Write ``tri`` as a binary glTF (see the module docstring)."""
    v = _split_vertices(tri, flip_v=True)
    blob = bytearray()
    views: list[dict] = []
    accessors: list[dict] = []

    def add(arr: np.ndarray, target: int, kind: str, component: int, minmax: bool = False) -> int:
        while len(blob) % 4:
            blob.append(0)
        data = np.ascontiguousarray(arr).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        acc: dict = {"bufferView": len(views) - 1, "componentType": component, "count": int(arr.shape[0]),
                     "type": kind}
        if minmax:
            acc["min"] = [float(x) for x in arr.min(axis=0)]
            acc["max"] = [float(x) for x in arr.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    attributes = {"POSITION": add(v["position"].astype(np.float32), 34962, "VEC3", 5126, True)}
    if "normal" in v:
        attributes["NORMAL"] = add(v["normal"], 34962, "VEC3", 5126)
    if "uv" in v:
        attributes["TEXCOORD_0"] = add(v["uv"], 34962, "VEC2", 5126)
    if "color" in v:
        attributes["COLOR_0"] = add(v["color"], 34962, "VEC3", 5126)
    faces = v["faces"]
    primitives = []
    materials = []
    if tri.material_ids is None:
        primitives.append({"attributes": attributes, "indices": add(faces.reshape(-1), 34963, "SCALAR", 5125),
                           "mode": 4})
        if tri.material_names:
            materials.append({"name": tri.material_names[0]})
            primitives[0]["material"] = 0
    else:
        names = _material_names(tri)
        materials = [{"name": n, "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.5}}
                     for n in names]
        ids = tri.material_ids
        for m in np.unique(ids).tolist():
            sel = faces[ids == m].reshape(-1)
            primitives.append({"attributes": attributes, "indices": add(sel, 34963, "SCALAR", 5125),
                               "material": int(m), "mode": 4})
    doc: dict = {"asset": {"version": "2.0", "generator": "vrtool convert"}, "scene": 0,
                 "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": tri.name or Path(path).stem}],
                 "meshes": [{"name": tri.name or Path(path).stem, "primitives": primitives}],
                 "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(blob)}]}
    if materials:
        doc["materials"] = materials
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    while len(blob) % 4:
        blob.append(0)
    total = 12 + 8 + len(text) + 8 + len(blob)
    data = (struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(text), 0x4E4F534A) + text
            + struct.pack("<II", len(blob), 0x004E4942) + bytes(blob))
    atomic_write_bytes(path, data)
    return [path]


def write_mesh_file(path: str, tri: TriMesh, *, diffuse: dict[str, tuple[float, float, float]] | None = None
                    ) -> list[str]:
    """OBJ, PLY or GLB by ``path``'s extension; the files written."""
    ext = Path(path).suffix.lower()
    if ext == ".obj":
        return write_obj(path, tri, diffuse=diffuse)
    if ext == ".ply":
        return write_ply(path, tri)
    if ext == ".glb":
        return write_glb(path, tri)
    raise ValueError(f"no writer for '{ext}'")
