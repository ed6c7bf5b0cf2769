"""The low-poly preview stored in a .vrmesh's preview voxel: which triangles, with which vertices.

V-Ray draws the preview voxel in viewports instead of loading the whole proxy, so it only needs
positions and triangles. ``face_sampling`` (ply2vrmesh's default) keeps evenly spaced source
triangles with unshared vertices; ``edge_collapse`` simplifies the surface with PyMeshLab's quadric
edge collapse, which keeps the silhouette of a mesh far better at the same face count.
"""

from __future__ import annotations

import numpy as np

from ..mesh import MeshError

PREVIEW_TYPES = ("face_sampling", "edge_collapse")


def preview_triangles(positions: np.ndarray, faces: np.ndarray, target: int, preview_type: str = "face_sampling",
                      *, where: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(positions (k, 3) float32, triangles (m, 3) int32)`` of a preview of about ``target`` faces.

    Deterministic: the same input always gives the same preview."""
    if preview_type == "face_sampling":
        return face_sampling(positions, faces, target)
    if preview_type == "edge_collapse":
        return edge_collapse(positions, faces, target, where=where)
    raise MeshError(f"unknown preview type {preview_type!r}: expected one of {', '.join(PREVIEW_TYPES)}", where)


def sample_faces(face_count: int, target: int) -> np.ndarray:
    """Indices of ``min(target, face_count)`` evenly spaced faces, in ascending order."""
    if face_count <= target:
        return np.arange(face_count, dtype=np.int64)
    return (np.arange(target, dtype=np.int64) * face_count) // target


def face_sampling(positions: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Evenly spaced source triangles with three unshared vertices each, as ply2vrmesh writes them."""
    picked = faces[sample_faces(faces.shape[0], target)]
    pos = np.ascontiguousarray(positions[picked.reshape(-1)], dtype=np.float32)
    tris = np.arange(pos.shape[0], dtype=np.int32).reshape(-1, 3)
    return pos, tris


def edge_collapse(positions: np.ndarray, faces: np.ndarray, target: int,
                  *, where: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Quadric edge-collapse simplification to ``target`` faces (shared vertices, unused ones dropped)."""
    if faces.shape[0] <= target:
        used, inverse = np.unique(faces.reshape(-1), return_inverse=True)
        return (np.ascontiguousarray(positions[used], dtype=np.float32),
                inverse.reshape(-1, 3).astype(np.int32))
    try:
        import pymeshlab  # optional: part of the `convert` extra
    except ImportError as exc:
        raise MeshError("preview type 'edge_collapse' needs pymeshlab: install vrtools with the `convert` extra "
                        "(pip install 'vrtools[convert]')", where) from exc
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(positions, dtype=np.float64),
                               face_matrix=np.asarray(faces, dtype=np.int32)))
    # optimalplacement=False keeps every vertex on an input vertex, so the preview stays inside the
    # geometry voxels' bbox; boundaries are kept so that open meshes keep their outline
    ms.meshing_decimation_quadric_edge_collapse(targetfacenum=int(target), preservenormal=True,
                                                preserveboundary=True, optimalplacement=False)
    simplified = ms.current_mesh()
    verts = np.asarray(simplified.vertex_matrix(), dtype=np.float64)
    tris = np.asarray(simplified.face_matrix(), dtype=np.int64)
    if tris.shape[0] == 0:
        raise MeshError("edge-collapse preview came out empty", where)
    used, inverse = np.unique(tris.reshape(-1), return_inverse=True)
    return np.ascontiguousarray(verts[used], dtype=np.float32), inverse.reshape(-1, 3).astype(np.int32)
