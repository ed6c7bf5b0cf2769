"""Combine several MeshData into one, and bake an object transform into its arrays.

Readers that find several meshes (glTF nodes and primitives, USD prims) return a list; callers
that want one object merge them here. Merging concatenates vertices and offsets every index,
unions map channels and material names by name, and fills what one part lacks (a missing UV set
points at one zero coordinate, a missing colour set at white, missing normals become flat face
normals, which is what glTF requires of a reader anyway; missing smoothing groups are 0, hidden
flags False, edge visibility 7 and velocities zero).

``MeshData.transform`` is taken as a 4x4 matrix for column vectors (``p_world = T @ p``, the
translation in ``T[:3, 3]``), as glTF and V-Ray's Transform(matrix, offset) have it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from ..vray.mesh import MapChannel, MeshError
from .mesh import MeshData

_EYE = np.eye(4)


def corner_faces(face_sizes: np.ndarray) -> np.ndarray:
    """The face each corner belongs to (int64, one per corner)."""
    return np.repeat(np.arange(face_sizes.shape[0], dtype=np.int64), face_sizes)


def winding_permutation(face_sizes: np.ndarray) -> np.ndarray:
    """Corner order that reverses every polygon while keeping its first corner:
    (a, b, c, d) -> (a, d, c, b). Apply it to every per-corner array."""
    sizes = face_sizes.astype(np.int64)
    starts = np.zeros(sizes.shape[0], dtype=np.int64)
    np.cumsum(sizes[:-1], out=starts[1:])
    face = corner_faces(sizes)
    first, size = starts[face], sizes[face]
    k = np.arange(face.shape[0], dtype=np.int64) - first
    return first + (size - k) % size


def reverse_winding(mesh: MeshData) -> MeshData:
    """The same mesh with every polygon's corners in the opposite order (front and back swap);
    triangle edge-visibility bits follow their edges."""
    perm = winding_permutation(mesh.face_sizes)
    vis = mesh.edge_visibility
    if vis is not None:      # (a, b, c) -> (a, c, b): edge a-c was v2-v0, c-b was v1-v2, b-a was v0-v1
        v = vis.astype(np.int32)
        vis = ((v >> 2) & 1) | (v & 2) | ((v & 1) << 2) | (v & ~7)
    return replace(
        mesh,
        corners=mesh.corners[perm],
        normal_corners=None if mesh.normal_corners is None else mesh.normal_corners[perm],
        channels=[replace(ch, corners=ch.corners[perm]) for ch in mesh.channels],
        edge_visibility=vis,
    )


def newell_normals(positions: np.ndarray, face_sizes: np.ndarray, corners: np.ndarray,
                   faces: np.ndarray | None = None) -> np.ndarray:
    """Unit normals of polygons by Newell's method (a sensible average for non-planar ones),
    float64 (F, 3), or one per index of ``faces`` when given; zero for a polygon without area.
    Each polygon is first moved to its first corner, so meshes far from the origin keep their
    precision. The one face-normal routine of the converter (readers, merge, smoothing)."""
    sizes = face_sizes.astype(np.int64)
    starts = np.zeros(sizes.shape[0], dtype=np.int64)
    np.cumsum(sizes[:-1], out=starts[1:])
    if faces is not None:
        starts, sizes = starts[faces], sizes[faces]
    if sizes.size == 0:
        return np.zeros((0, 3))
    group = np.zeros(sizes.shape[0], dtype=np.int64)            # each polygon's first row below
    np.cumsum(sizes[:-1], out=group[1:])
    face = np.repeat(np.arange(sizes.shape[0], dtype=np.int64), sizes)
    slot = np.arange(face.shape[0], dtype=np.int64) - group[face]
    this = starts[face] + slot
    nxt = starts[face] + (slot + 1) % sizes[face]
    origin = positions[corners[starts]].astype(np.float64)[face]
    p = positions[corners[this]].astype(np.float64) - origin
    q = positions[corners[nxt]].astype(np.float64) - origin
    n = np.add.reduceat(np.cross(p, q), group, axis=0)
    length = np.linalg.norm(n, axis=1)
    ok = length > 0
    n[ok] /= length[ok, None]
    n[~ok] = 0.0
    return n


def flat_normals(positions: np.ndarray, face_sizes: np.ndarray, corners: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """One unit normal per face (:func:`newell_normals`) as float32 and the per-corner indices
    into them. Degenerate faces get (0, 0, 1)."""
    n = newell_normals(positions, face_sizes, corners)
    n[~n.any(axis=1)] = (0.0, 0.0, 1.0)
    return n.astype(np.float32), corner_faces(face_sizes).astype(np.int32)


def bake_transform(mesh: MeshData) -> MeshData:
    """Positions (and normals, velocities) moved to world space by ``mesh.transform``; the result's
    transform is the identity. Normals go through the inverse transpose and are renormalised; a
    mirroring transform (negative determinant) also reverses the winding so fronts stay fronts."""
    m = np.asarray(mesh.transform, dtype=np.float64)
    if m.shape != (4, 4):
        raise MeshError(f"transform must be 4x4, got {m.shape}", mesh.source)
    if np.array_equal(m, _EYE):
        return mesh
    if not np.isfinite(m).all():
        raise MeshError("the object transform has a NaN or infinite entry", mesh.source)
    lin, offset = m[:3, :3], m[:3, 3]
    positions = (mesh.positions.astype(np.float64) @ lin.T + offset).astype(np.float32)
    normals = mesh.normals
    if normals is not None:
        det = np.linalg.det(lin)
        if det == 0:
            raise MeshError("the object transform is singular: normals cannot follow it", mesh.source)
        n = normals.astype(np.float64) @ np.linalg.inv(lin)   # row vectors: (inv(L).T @ n.T).T
        length = np.linalg.norm(n, axis=1)
        ok = length > 0
        n[ok] /= length[ok, None]
        normals = n.astype(np.float32)
    velocities = mesh.velocities
    if velocities is not None:
        velocities = (velocities.astype(np.float64) @ lin.T).astype(np.float32)
    out = replace(mesh, positions=positions, normals=normals, velocities=velocities, transform=np.eye(4))
    if np.linalg.det(lin) < 0:
        out = reverse_winding(out)
    return out


def _agree(values: list, what: str, where: str | None):
    known = {v for v in values if v is not None}
    if len(known) > 1:
        raise MeshError(f"cannot merge meshes with different {what}: {sorted(map(str, known))}", where)
    return known.pop() if known else None


def merge_meshes(meshes: Sequence[MeshData], *, name: str | None = None) -> MeshData:
    """One MeshData holding all of ``meshes``, in order (mesh i's faces follow mesh i-1's).

    Channels are matched by name (first appearance fixes the order), material names likewise, so
    material ids are renumbered into the union. If the parts' transforms differ they are baked
    first (result transform = identity); equal transforms are kept. Units and up axis must agree
    where known. A single mesh is returned unchanged (renamed if ``name`` is given).
    """
    if not meshes:
        raise MeshError("there are no meshes to merge")
    meshes = list(meshes)
    where = meshes[0].source
    if len(meshes) == 1:
        return meshes[0] if name is None else replace(meshes[0], name=name)

    transform = np.asarray(meshes[0].transform, dtype=np.float64)
    if not all(np.array_equal(m.transform, transform) for m in meshes[1:]):
        meshes = [bake_transform(m) for m in meshes]
        transform = np.eye(4)
    mpu = _agree([m.meters_per_unit for m in meshes], "units (meters per unit)", where)
    up = _agree([m.up_axis for m in meshes], "up axes", where)

    vert_off = np.cumsum([0] + [len(m.positions) for m in meshes])
    positions = np.concatenate([m.positions.astype(np.float32, copy=False) for m in meshes])
    face_sizes = np.concatenate([m.face_sizes.astype(np.int32, copy=False) for m in meshes])
    corners = np.concatenate([m.corners.astype(np.int64) + vert_off[i] for i, m in enumerate(meshes)])
    if int(corners.max(initial=0)) > np.iinfo(np.int32).max:
        raise MeshError(f"the merged mesh has {len(positions)} vertices: too many for 32-bit indices", where)

    # Normals: the parts' own, else flat normals (glTF's rule for primitives without NORMAL).
    normals = normal_corners = None
    if any(m.normals is not None for m in meshes):
        vals, idx, off = [], [], 0
        for m in meshes:
            if m.normals is not None and m.normal_corners is not None:
                nv, nc = m.normals.astype(np.float32, copy=False), m.normal_corners.astype(np.int64)
            else:
                nv, nc = flat_normals(m.positions, m.face_sizes, m.corners)
                nc = nc.astype(np.int64)
            vals.append(nv)
            idx.append(nc + off)
            off += len(nv)
        normals, normal_corners = np.concatenate(vals), np.concatenate(idx).astype(np.int32)

    # Map channels: union by name.
    order: dict[str, str] = {}
    for m in meshes:
        for ch in m.channels:
            order.setdefault(ch.name, ch.kind)
    channels = []
    for ch_name, kind in order.items():
        vals, idx, off = [], [], 0
        for m in meshes:
            ch = next((c for c in m.channels if c.name == ch_name), None)
            if ch is None:
                fill = np.ones((1, 3), np.float32) if kind == "color" else np.zeros((1, 3), np.float32)
                vals.append(fill)
                idx.append(np.full(len(m.corners), off, dtype=np.int64))
                off += 1
            else:
                vals.append(ch.values.astype(np.float32, copy=False))
                idx.append(ch.corners.astype(np.int64) + off)
                off += len(ch.values)
        channels.append(MapChannel(ch_name, np.concatenate(vals), np.concatenate(idx).astype(np.int32), kind))

    material_ids, material_names = _merge_materials(meshes, where)

    def per_face(attr: str, dtype, fill):
        if all(getattr(m, attr) is None for m in meshes):
            return None
        return np.concatenate([getattr(m, attr).astype(dtype, copy=False) if getattr(m, attr) is not None
                               else np.full(m.face_count, fill, dtype=dtype) for m in meshes])

    velocities = None
    if any(m.velocities is not None for m in meshes):
        velocities = np.concatenate([m.velocities.astype(np.float32, copy=False) if m.velocities is not None
                                     else np.zeros((len(m.positions), 3), np.float32) for m in meshes])

    return MeshData(
        positions=positions, face_sizes=face_sizes, corners=corners.astype(np.int32),
        normals=normals, normal_corners=normal_corners, channels=channels,
        material_ids=material_ids, material_names=material_names,
        smoothing_groups=per_face("smoothing_groups", np.int32, 0),
        velocities=velocities, face_hidden=per_face("face_hidden", bool, False),
        edge_visibility=per_face("edge_visibility", np.int32, 7),
        transform=transform.copy(), meters_per_unit=mpu, up_axis=up,
        name=name if name is not None else meshes[0].name, source=where,
    )


def _merge_materials(meshes: list[MeshData], where: str | None) -> tuple[np.ndarray | None, list[str]]:
    """Material ids renumbered into the union of the parts' material names.

    Without any names anywhere the ids are concatenated as they are (missing ones are 0). With
    names, a part without ids uses its first name, a part with neither is called "default", and
    an id past a part's names is called "material_<id>".
    """
    if all(m.material_ids is None and not m.material_names for m in meshes):
        return None, []
    for m in meshes:
        if m.material_ids is not None and m.material_ids.size and int(m.material_ids.min()) < 0:
            raise MeshError(f"mesh '{m.name}' has a negative material id", where)
    if not any(m.material_names for m in meshes):
        return np.concatenate([m.material_ids.astype(np.int32, copy=False) if m.material_ids is not None
                               else np.zeros(m.face_count, np.int32) for m in meshes]), []
    names: list[str] = []
    index: dict[str, int] = {}
    parts = []
    for m in meshes:
        local = list(m.material_names) or ["default"]
        ids = m.material_ids.astype(np.int64) if m.material_ids is not None else np.zeros(m.face_count, np.int64)
        top = int(ids.max(initial=-1))
        local += [f"material_{i}" for i in range(len(local), top + 1)]
        lut = np.empty(len(local), dtype=np.int32)
        for i, n in enumerate(local):
            if n not in index:
                index[n] = len(names)
                names.append(n)
            lut[i] = index[n]
        parts.append(lut[ids])
    return np.concatenate(parts), names
