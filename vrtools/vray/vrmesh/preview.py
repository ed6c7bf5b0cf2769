"""The low-poly preview stored in a .vrmesh's preview voxel: which triangles, with which vertices.

V-Ray draws the preview voxel in viewports instead of loading the whole proxy, so it only needs
positions and triangles. ``face_sampling`` (ply2vrmesh's default) keeps evenly spaced source
triangles with unshared vertices; ``edge_collapse`` simplifies the surface with PyMeshLab's quadric
edge collapse, which keeps the silhouette of a mesh far better at the same face count;
``clustering`` merges the vertices in each cell of a grid whose size is searched so that about
``target`` triangles are left (fast, NumPy only, coarse); ``combined`` clusters down to a few times
``target`` and then edge-collapses to ``target`` (for very large meshes, where edge collapse
alone is slow).
"""

from __future__ import annotations

import numpy as np

from ..mesh import MeshError

PREVIEW_TYPES = ("face_sampling", "edge_collapse", "clustering", "combined")


def preview_triangles(positions: np.ndarray, faces: np.ndarray, target: int, preview_type: str = "face_sampling",
                      *, where: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(positions (k, 3) float32, triangles (m, 3) int32)`` of a preview of about ``target`` faces.

    Deterministic: the same input always gives the same preview."""
    if preview_type == "face_sampling":
        return face_sampling(positions, faces, target)
    if preview_type == "edge_collapse":
        return edge_collapse(positions, faces, target, where=where)
    if preview_type == "clustering":
        return clustering(positions, faces, target)
    if preview_type == "combined":
        pos, tris = clustering(positions, faces, 4 * target)
        return edge_collapse(pos, tris, target, where=where)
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


def _cluster(positions: np.ndarray, faces: np.ndarray, lo: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices merged per grid cell (their mean), triangles that kept three cells, duplicates once."""
    keys = np.floor((positions - lo) / cell).astype(np.int64)
    _, cell_of = np.unique(keys, axis=0, return_inverse=True)
    cell_of = cell_of.reshape(-1)
    tris = cell_of[faces]
    alive = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    tris = tris[alive]
    if tris.shape[0]:
        turn = np.argmin(tris, axis=1)                     # rotate the smallest first: same triangle, same key
        rows = np.arange(tris.shape[0])[:, None]
        tris = tris[rows, (turn[:, None] + np.arange(3)) % 3]
        tris = np.unique(tris, axis=0)
    n_cells = int(cell_of.max()) + 1 if cell_of.size else 0
    sums = np.zeros((n_cells, 3))
    np.add.at(sums, cell_of, positions)
    counts = np.bincount(cell_of, minlength=n_cells)[:, None]
    centres = sums / np.maximum(counts, 1)
    used, inverse = np.unique(tris.reshape(-1), return_inverse=True)
    return centres[used].astype(np.float32), inverse.reshape(-1, 3).astype(np.int32)


def clustering(positions: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering on a uniform grid: the finest cell size (searched by bisection, at most a
    dozen tries) that leaves at most ``target`` triangles. Deterministic."""
    pos = np.asarray(positions, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if faces.shape[0] <= target:
        used, inverse = np.unique(faces.reshape(-1), return_inverse=True)
        return np.ascontiguousarray(pos[used], dtype=np.float32), inverse.reshape(-1, 3).astype(np.int32)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    size = float((hi - lo).max()) or 1.0
    small, big = size / 4096.0, size              # the cell sizes that give too many / few enough
    best = _cluster(pos, faces, lo, big * 1.0001)
    for _ in range(12):
        mid = (small * big) ** 0.5
        got = _cluster(pos, faces, lo, mid)
        if got[1].shape[0] <= target:
            big, best = mid, got
        else:
            small = mid
        if big / small < 1.05:
            break
    if best[1].shape[0] == 0:                      # everything collapsed: fall back to sampling
        return face_sampling(positions, faces, target)
    return best
