"""Mesh processing between reading and writing: winding, axes and units, normals, welding, UV
unwrapping. Everything is vectorised; every operation keeps per-corner data consistent."""

from __future__ import annotations

import numpy as np

from ..vray.mesh import MapChannel, MeshError, TriMesh
from .mesh import MeshData

#: ply2vrmesh's axis flips: name -> 3x3 matrix applied to column vectors.
AXIS_FLIPS: dict[str, np.ndarray] = {
    "flipYZ": np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float),     # (x, y, z) -> (x, z, -y)
    "flipYPosZ": np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]], float),   # (x, y, z) -> (x, z, y)
    "flipXPosZ": np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], float),   # (x, y, z) -> (z, y, x)
}
#: Rotations between up axes (V-Ray's default up is +Z; OBJ, glTF and most DCCs use +Y).
Y_UP_TO_Z_UP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)    # (x, y, z) -> (x, -z, y)


def reverse_winding(mesh: MeshData) -> None:
    """In place: reverse every polygon (per-corner normals, UVs and edge bits follow), so front
    and back swap. The work is :func:`vrtools.convert.merge.reverse_winding`'s."""
    from .merge import reverse_winding as reversed_mesh
    r = reversed_mesh(mesh)
    mesh.corners, mesh.normal_corners, mesh.channels = r.corners, r.normal_corners, r.channels
    mesh.edge_visibility = r.edge_visibility


def flip_vertex_normals(mesh: MeshData) -> bool:
    """In place: negate the stored normals only (ply2vrmesh ``-flipVertexNormals``); the winding,
    and so the geometric front, stays. Returns whether the mesh had normals to flip."""
    if mesh.normals is None:
        return False
    mesh.normals = -mesh.normals
    return True


def flip_normals(mesh: MeshData) -> None:
    """Turn the mesh inside out consistently: reverse the winding and negate stored normals
    (``-flipNormals``: ``-flipFaceNormals`` (:func:`reverse_winding`) plus
    :func:`flip_vertex_normals`)."""
    reverse_winding(mesh)
    flip_vertex_normals(mesh)


def apply_linear(mesh: MeshData, matrix: np.ndarray) -> None:
    """Apply a 3x3 linear map to positions, normals and velocities; a mirror (det < 0) also
    reverses the winding, so front faces stay counter-clockwise (ply2vrmesh's flips do not)."""
    m = np.asarray(matrix, dtype=np.float64)
    mesh.positions = (mesh.positions.astype(np.float64) @ m.T).astype(np.float32)
    if mesh.velocities is not None:
        mesh.velocities = (mesh.velocities.astype(np.float64) @ m.T).astype(np.float32)
    if mesh.normals is not None:
        n = mesh.normals.astype(np.float64) @ np.linalg.inv(m)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        mesh.normals = (n / np.where(length > 0, length, 1)).astype(np.float32)
    if np.linalg.det(m) < 0:
        reverse_winding(mesh)


def set_up_axis(mesh: MeshData, target: str, source: str | None = None) -> bool:
    """Rotate from the source's up axis (``source`` or what the file said) to ``target`` (y|z).
    Returns whether anything was rotated."""
    src = (source or mesh.up_axis or "").upper()
    dst = target.upper()
    if dst not in ("Y", "Z"):
        raise MeshError(f"up axis '{target}': expected y or z", mesh.source)
    if not src or src == dst:
        mesh.up_axis = dst if src else mesh.up_axis
        return False
    apply_linear(mesh, Y_UP_TO_Z_UP if (src, dst) == ("Y", "Z") else Y_UP_TO_Z_UP.T)
    mesh.up_axis = dst
    return True


def scale_mesh(mesh: MeshData, factor: float) -> None:
    if not np.isfinite(factor) or factor == 0:
        raise MeshError(f"scale {factor}: expected a finite, non-zero number", mesh.source)
    apply_linear(mesh, np.eye(3) * factor)


def convert_units(mesh: MeshData, meters_per_unit: float) -> bool:
    """Scale a mesh whose file declares its units (USD, glTF, .vrscene) to ``meters_per_unit``."""
    if mesh.meters_per_unit is None or mesh.meters_per_unit == meters_per_unit:
        return False
    scale_mesh(mesh, mesh.meters_per_unit / meters_per_unit)
    mesh.meters_per_unit = meters_per_unit
    return True


def face_normals(mesh: MeshData) -> np.ndarray:
    """Unit Newell normals of every polygon (zero for degenerate ones), float64 (F, 3): the
    mesh's :func:`vrtools.convert.merge.newell_normals`."""
    from .merge import newell_normals
    return newell_normals(mesh.positions, mesh.face_sizes, mesh.corners)


def smooth_normals(mesh: MeshData, angle_deg: float, *, only_if_missing: bool = True) -> bool:
    """Per-corner normals: a corner averages the (area-weighted) normals of the faces around its
    vertex that lie within ``angle_deg`` of its own face. Smoothing groups, when present and
    nonzero, must also match. Returns whether normals were computed."""
    if only_if_missing and mesh.normals is not None:
        return False
    fn = face_normals(mesh)
    owner = np.repeat(np.arange(mesh.face_count), mesh.face_sizes)
    corner_n = fn[owner]
    vert = mesh.corners.astype(np.int64)
    order = np.argsort(vert, kind="stable")
    sv = vert[order]
    group_start = np.flatnonzero(np.r_[True, sv[1:] != sv[:-1]])
    group_size = np.diff(np.r_[group_start, sv.size])
    # all ordered corner pairs (i, j) sharing a vertex, built from the groups (valence^2 per vertex)
    rep = np.repeat(group_size, group_size)
    first = np.repeat(group_start, group_size)
    i_sorted = np.arange(sv.size)
    ii = np.repeat(i_sorted, rep)
    offs = np.arange(ii.size) - np.repeat(np.cumsum(rep) - rep, rep)
    jj = np.repeat(first, rep) + offs
    a, b = order[ii], order[jj]
    cos_limit = np.cos(np.radians(float(angle_deg)))
    ok = np.einsum("ij,ij->i", corner_n[a], corner_n[b]) >= cos_limit - 1e-9
    if mesh.smoothing_groups is not None:
        sg = mesh.smoothing_groups[owner]
        ok &= (sg[a] == sg[b]) & (sg[a] != 0) | (a == b)
    acc = np.zeros((mesh.corners.shape[0], 3))
    np.add.at(acc, a[ok], corner_n[b[ok]])
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    normals = np.where(length > 0, acc / np.where(length > 0, length, 1), corner_n)
    uniq, inverse = np.unique(np.round(normals, 6), axis=0, return_inverse=True)
    mesh.normals = uniq.astype(np.float32)
    mesh.normal_corners = inverse.reshape(-1).astype(np.int32)
    return True


def weld(mesh: MeshData, epsilon: float = 0.0) -> int:
    """Merge vertices closer than ``epsilon`` (exact duplicates for 0); returns how many went.
    Per-corner normals and UVs keep their own topology, so seams stay."""
    pos = mesh.positions.astype(np.float64)
    key = np.round(pos / epsilon) if epsilon > 0 else pos
    uniq, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    removed = len(pos) - len(uniq)
    if removed:
        mesh.positions = mesh.positions[first]
        mesh.corners = inverse.reshape(-1)[mesh.corners].astype(np.int32)
        if mesh.velocities is not None:
            mesh.velocities = mesh.velocities[first]
    return removed


def unwrap(tri: TriMesh, *, max_faces: int = 2_000_000, name: str = "unwrap") -> MapChannel:
    """A new UV channel from xatlas (charts packed in [0, 1]); appended to ``tri.channels``."""
    if tri.triangle_count > max_faces:
        raise MeshError(f"unwrapping {tri.triangle_count} triangles is above the face budget of {max_faces} "
                        "(raise --unwrap-max-faces to force it)", tri.name)
    try:
        import xatlas
    except ImportError:  # pragma: no cover - the convert extra installs it
        raise MeshError("UV unwrapping needs xatlas: pip install 'vrtools[convert]'", tri.name) from None
    vmap, indices, uvs = xatlas.parametrize(tri.positions.astype(np.float32), tri.faces.astype(np.uint32))
    del vmap
    values = np.zeros((len(uvs), 3), np.float32)
    values[:, :2] = uvs
    channel = MapChannel(name, values, indices.astype(np.int32).reshape(-1, 3))
    tri.channels.append(channel)
    return channel


def remove_duplicate_faces(tri: TriMesh) -> int:
    """Drop triangles that repeat another's three vertices (in any rotation, same winding);
    returns how many went. Per-triangle and per-corner data follow."""
    f = tri.faces.astype(np.int64)
    roll = np.argmin(f, axis=1)
    canon = np.take_along_axis(f, (roll[:, None] + np.arange(3)) % 3, axis=1)
    _, first = np.unique(canon, axis=0, return_index=True)
    keep = np.zeros(len(f), dtype=bool)
    keep[first] = True
    removed = int((~keep).sum())
    if removed:
        tri.faces = tri.faces[keep]
        for name in ("normal_faces", "material_ids", "smoothing_groups", "edge_visibility", "source_faces"):
            value = getattr(tri, name)
            if value is not None:
                setattr(tri, name, value[keep])
        for ch in tri.channels:
            ch.corners = ch.corners[keep]
    return removed
