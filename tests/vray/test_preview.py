"""The .vrmesh preview types: each gives about the asked number of triangles, valid indices, points
on or inside the source's bounds, the same output for the same input, and a shape close to the
source's (surface area) where the type keeps the surface (all but face sampling, which keeps a
sample of the source's own triangles)."""

from __future__ import annotations

import numpy as np
import pytest

from vrtools.vray.mesh import MeshError
from vrtools.vray.vrmesh.preview import PREVIEW_TYPES, preview_triangles

trimesh = pytest.importorskip("trimesh")


def _area(pos: np.ndarray, tris: np.ndarray) -> float:
    p = np.asarray(pos, np.float64)
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


@pytest.fixture(scope="module")
def sphere() -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions=5, radius=2.0)      # 20480 triangles
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


@pytest.mark.parametrize("kind", PREVIEW_TYPES)
def test_every_preview_type_is_a_valid_small_mesh_of_the_source(kind: str, sphere) -> None:
    if kind in ("edge_collapse", "combined"):
        pytest.importorskip("pymeshlab")
    pos, faces = sphere
    target = 500
    got_pos, got_tris = preview_triangles(pos, faces, target, kind)
    assert got_pos.dtype == np.float32 and got_tris.dtype == np.int32
    assert got_tris.ndim == 2 and got_tris.shape[1] == 3
    assert 0.5 * target <= got_tris.shape[0] <= target * 1.02      # about the asked count, not more
    assert got_tris.min() >= 0 and got_tris.max() < got_pos.shape[0]
    lo, hi = pos.min(axis=0) - 1e-5, pos.max(axis=0) + 1e-5
    assert np.all(got_pos >= lo) and np.all(got_pos <= hi)         # never outside the geometry's box
    again = preview_triangles(pos, faces, target, kind)
    assert np.array_equal(again[0], got_pos) and np.array_equal(again[1], got_tris)


@pytest.mark.parametrize("kind", ["edge_collapse", "clustering", "combined"])
def test_surface_keeping_previews_keep_the_area(kind: str, sphere) -> None:
    if kind != "clustering":
        pytest.importorskip("pymeshlab")
    pos, faces = sphere
    got_pos, got_tris = preview_triangles(pos, faces, 500, kind)
    assert _area(got_pos, got_tris) == pytest.approx(_area(pos, faces), rel=0.1)


def test_face_sampling_keeps_source_triangles(sphere) -> None:
    pos, faces = sphere
    got_pos, got_tris = preview_triangles(pos, faces, 100, "face_sampling")
    assert got_tris.shape == (100, 3) and got_pos.shape == (300, 3)
    source = {tuple(np.round(pos[f], 5).ravel()) for f in faces}
    picked = got_pos.reshape(-1, 9).astype(np.float64)
    assert all(tuple(np.round(row, 5)) in source for row in picked)


def test_combined_is_clustering_then_edge_collapse(sphere) -> None:
    pytest.importorskip("pymeshlab")
    pos, faces = sphere
    clustered_pos, clustered = preview_triangles(pos, faces, 4 * 200, "clustering")
    want = preview_triangles(clustered_pos, clustered, 200, "edge_collapse")
    got = preview_triangles(pos, faces, 200, "combined")
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_a_small_mesh_is_its_own_preview(sphere) -> None:
    pos, faces = sphere
    for kind in ("clustering", "edge_collapse", "combined"):
        got_pos, got_tris = preview_triangles(pos, faces[:50], 500, kind)
        assert got_tris.shape[0] == 50
        assert np.allclose(got_pos[got_tris], pos[faces[:50]], atol=1e-6)


def test_an_unknown_preview_type_is_refused(sphere) -> None:
    pos, faces = sphere
    with pytest.raises(MeshError, match="unknown preview type 'voxels'"):
        preview_triangles(pos, faces, 10, "voxels")
