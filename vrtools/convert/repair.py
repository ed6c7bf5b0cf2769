"""Dirty input, repaired where one obvious repair exists, each repair a VRC15 note (an error under
``--strict``): the one pass every reader runs on its MeshData before ``validate``.

What is repaired (the reader that knows a line says it in its own notes first; what reaches
this pass gets the file without a line):

- faces with fewer than 3 corners are dropped (with their per-corner and per-face data);
- normals whose indices are out of range, or that hold NaN/inf, are dropped (V-Ray computes its
  own); a map channel whose indices are out of range is dropped;
- non-finite UVs, colours and velocities become 0; velocities of the wrong length are dropped;
- a vertex with a non-finite coordinate that no face uses is set to 0.

What is not (no honest repair; :class:`MeshError` in both modes): a face using a vertex with a
non-finite coordinate, and vertex indices past the vertex count (``validate`` says which).
"""

from __future__ import annotations

import numpy as np

from ..vray.mesh import MapChannel, MeshError
from .codes import Notes
from .mesh import MeshData

__all__ = ["drop_faces", "repair_mesh"]


def drop_faces(mesh: MeshData, keep: np.ndarray) -> None:
    """Keep only the faces where ``keep`` (F,) is true, in place, with every per-corner and
    per-face array."""
    sizes = mesh.face_sizes
    keep_corner = np.repeat(keep, np.maximum(sizes, 0))
    mesh.face_sizes = sizes[keep]
    mesh.corners = mesh.corners[keep_corner]
    if mesh.normal_corners is not None and mesh.normal_corners.shape[0] == keep_corner.shape[0]:
        mesh.normal_corners = mesh.normal_corners[keep_corner]
    mesh.channels = [MapChannel(c.name, c.values, c.corners[keep_corner] if c.corners.shape[0] == keep_corner.shape[0]
                                else c.corners, c.kind, c.index) for c in mesh.channels]
    for attr in ("material_ids", "smoothing_groups", "face_hidden", "edge_visibility"):
        arr = getattr(mesh, attr)
        if arr is not None and arr.shape[0] == keep.shape[0]:
            setattr(mesh, attr, arr[keep])


def _out_of_range(idx: np.ndarray, count: int) -> int:
    if idx.size == 0:
        return 0
    return int(np.count_nonzero((idx < 0) | (idx >= count)))


def repair_mesh(mesh: MeshData, notes: Notes, who: str = "") -> MeshData:
    """Repair ``mesh`` in place (see the module docstring) and return it. ``who`` prefixes the
    messages (``"mesh 0 primitive 1: "``)."""
    if mesh.positions.ndim != 2 or mesh.positions.shape[1] != 3 or int(mesh.face_sizes.sum()) != mesh.corners.shape[0]:
        return mesh                                  # structurally wrong: validate names it
    short = mesh.face_sizes < 3
    if short.any():
        k = int(short.sum())
        first = int(np.argmax(short))
        notes.repair(f"{who}face {first} has {int(mesh.face_sizes[first])} corners ({k} face(s) with fewer than 3)",
                     "dropped")
        drop_faces(mesh, ~short)
    n_corners = mesh.corners.shape[0]
    if mesh.normals is not None or mesh.normal_corners is not None:
        why = None
        if mesh.normals is None or mesh.normal_corners is None:
            why = "normals without their indices"
        elif mesh.normal_corners.shape[0] != n_corners:
            why = f"{mesh.normal_corners.shape[0]} normal indices for {n_corners} corners"
        elif (bad := _out_of_range(mesh.normal_corners, len(mesh.normals))):
            why = f"{bad} normal index(es) out of range (there are {len(mesh.normals)} normals)"
        elif not np.isfinite(mesh.normals).all():
            bad = int((~np.isfinite(mesh.normals)).any(axis=1).sum())
            why = f"{bad} normal(s) with a NaN or infinite component"
        if why is not None:
            notes.repair(f"{who}{why}", "normals dropped")
            mesh.normals = mesh.normal_corners = None
    kept: list[MapChannel] = []
    for ch in mesh.channels:
        if ch.corners.shape[0] != n_corners:
            notes.repair(f"{who}map channel '{ch.name}': {ch.corners.shape[0]} indices for {n_corners} corners",
                         "channel dropped")
            continue
        bad = _out_of_range(ch.corners, len(ch.values))
        if bad:
            notes.repair(f"{who}map channel '{ch.name}': {bad} index(es) out of range (there are {len(ch.values)} "
                         "values)", "channel dropped")
            continue
        finite = np.isfinite(ch.values)
        if not finite.all():
            what = "colour" if ch.kind == "color" else "UV"
            notes.repair(f"{who}map channel '{ch.name}': {int((~finite).any(axis=1).sum())} {what} value(s) with "
                         "NaN or infinite components", "set to 0")
            ch = MapChannel(ch.name, np.where(finite, ch.values, 0).astype(np.float32), ch.corners, ch.kind, ch.index)
        kept.append(ch)
    mesh.channels = kept
    if mesh.velocities is not None:
        if mesh.velocities.shape != mesh.positions.shape:
            notes.repair(f"{who}{len(mesh.velocities)} velocities for {len(mesh.positions)} vertices",
                         "velocities dropped")
            mesh.velocities = None
        elif not np.isfinite(mesh.velocities).all():
            finite = np.isfinite(mesh.velocities)
            notes.repair(f"{who}{int((~finite).any(axis=1).sum())} velocity(ies) with NaN or infinite components",
                         "set to 0")
            mesh.velocities = np.where(finite, mesh.velocities, 0).astype(np.float32)
    finite = np.isfinite(mesh.positions).all(axis=1)
    if not finite.all():
        used = np.zeros(len(mesh.positions), bool)
        inside = mesh.corners[(mesh.corners >= 0) & (mesh.corners < len(used))]
        used[inside] = True
        bad_used = ~finite & used
        if bad_used.any():
            v = int(np.argmax(bad_used))
            corner = int(np.argmax(mesh.corners == v))
            face = int(np.searchsorted(np.cumsum(mesh.face_sizes), corner, side="right"))
            raise MeshError(f"{who}vertex {v} has a NaN or infinite coordinate and face {face} uses it "
                            f"({int(bad_used.sum())} such vertices): no honest repair", mesh.source)
        notes.repair(f"{who}{int((~finite).sum())} unused vertex(es) with NaN or infinite coordinates", "set to 0")
        mesh.positions = np.where(finite[:, None], mesh.positions, 0).astype(mesh.positions.dtype)
    return mesh
