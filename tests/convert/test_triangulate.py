"""Triangulation: concave polygons, collinear points, tiny and huge coordinates, winding, edges."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vrtools.convert.mesh import MeshData
from vrtools.convert.triangulate import triangulate, triangulate_polygon
from vrtools.vray.mesh import MapChannel, MeshError

from ..conftest import CORPUS


def polygon_mesh(points: np.ndarray, order: np.ndarray | None = None) -> MeshData:
    n = len(points)
    corners = np.arange(n, dtype=np.int32) if order is None else order.astype(np.int32)
    return MeshData(points.astype(np.float32), np.array([n], np.int32), corners)


def signed_areas(pos: np.ndarray, faces: np.ndarray, normal: np.ndarray) -> np.ndarray:
    p = pos[faces].astype(np.float64)
    return 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) @ normal


def polygon_area(points: np.ndarray) -> float:
    x, y = points[:, 0].astype(np.float64), points[:, 1].astype(np.float64)
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


L_HEXAGON = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], np.float32)


@pytest.mark.parametrize("start", range(6))
def test_concave_hexagon_from_every_start_corner(start: int) -> None:
    tri, report = triangulate(polygon_mesh(L_HEXAGON, np.roll(np.arange(6), -start)))
    areas = signed_areas(tri.positions, tri.faces, np.array([0, 0, 1.0]))
    assert report.triangles == 4 and report.degenerate == 0
    assert (areas > 0).all()                      # nothing flipped: counter-clockwise kept
    assert areas.sum() == pytest.approx(3.0)      # covers the polygon exactly: no overlap
    assert tri.edge_visibility.tolist().count(0) == 0  # every triangle keeps at least one own edge
    assert sum(bin(v).count("1") for v in tri.edge_visibility) == 6  # the six polygon edges


def test_corpus_concave2_is_not_fan_split() -> None:
    path = CORPUS / "vrmesh" / "concave2.obj"
    if not path.is_file():
        pytest.skip("../shared/corpus is absent")
    lines = path.read_text().splitlines()
    pts = np.array([[float(x) for x in ln.split()[1:4]] for ln in lines if ln.startswith("v ")], np.float32)
    face = [int(x) - 1 for ln in lines if ln.startswith("f ") for x in ln.split()[1:]]
    tri, _ = triangulate(polygon_mesh(pts, np.array(face)))
    areas = signed_areas(tri.positions, tri.faces, np.array([0, 0, 1.0]))
    assert (areas > 0).all() and areas.sum() == pytest.approx(polygon_area(pts[face]))
    # the fan from the first corner, as ply2vrmesh 2014 writes it, would flip a triangle:
    fan = np.array([[face[0], face[i], face[i + 1]] for i in range(1, len(face) - 1)])
    assert (signed_areas(pts, fan, np.array([0, 0, 1.0])) < 0).any()


@pytest.mark.parametrize("start", range(4))
def test_concave_quad_uses_the_inside_diagonal(start: int) -> None:
    dart = np.array([[0, 0, 0], [2, 0, 0], [0.5, 0.5, 0], [0, 2, 0]], np.float32)
    tri, _ = triangulate(polygon_mesh(dart, np.roll(np.arange(4), -start)))
    areas = signed_areas(tri.positions, tri.faces, np.array([0, 0, 1.0]))
    assert (areas > 0).all() and areas.sum() == pytest.approx(polygon_area(dart))
    assert sorted(tri.edge_visibility.tolist()) in ([3, 5], [3, 6])


def test_convex_quad_splits_along_the_shorter_diagonal() -> None:
    quad = np.array([[0, 0, 0], [4, 0, 0], [4.5, 1, 0], [0, 1, 0]], np.float32)  # 1-3 is shorter
    tri, _ = triangulate(polygon_mesh(quad))
    assert {tuple(sorted(f)) for f in tri.faces.tolist()} == {(0, 1, 3), (1, 2, 3)}
    assert tri.edge_visibility.tolist() == [5, 3]


def test_ply2vrmesh_quad_edge_bits() -> None:
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    tri, _ = triangulate(polygon_mesh(square))
    assert tri.faces.tolist() == [[0, 1, 2], [0, 2, 3]] and tri.edge_visibility.tolist() == [3, 6]


def test_collinear_points_on_an_edge() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [3, 1, 0], [0, 1, 0]], np.float32)
    tri, report = triangulate(polygon_mesh(pts))
    areas = signed_areas(tri.positions, tri.faces, np.array([0, 0, 1.0]))
    assert report.degenerate == 0 and (areas > 0).all() and areas.sum() == pytest.approx(3.0)


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_tiny_and_huge_coordinates_in_a_tilted_plane(scale: float) -> None:
    rot = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    if np.linalg.det(rot) < 0:
        rot[:, 0] *= -1
    pts = (L_HEXAGON.astype(np.float64) * scale) @ rot.T + 1e3 * scale
    tri, _ = triangulate(polygon_mesh(pts))
    normal = rot @ np.array([0, 0, 1.0])
    areas = signed_areas(tri.positions, tri.faces, normal)
    assert (areas > 0).all()
    assert areas.sum() == pytest.approx(3.0 * scale * scale, rel=1e-3)


def test_degenerate_polygons_are_dropped_and_counted() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 2, 0], [3, 3, 0], [4, 4, 0]], np.float32)
    mesh = MeshData(pts, np.array([3, 3], np.int32), np.array([0, 1, 2, 3, 4, 5], np.int32))
    tri, report = triangulate(mesh)
    assert tri.faces.tolist() == [[0, 1, 2]] and report.degenerate == 1


def test_all_degenerate_is_an_error() -> None:
    pts = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2]], np.float32)
    with pytest.raises(MeshError, match="no triangles left"):
        triangulate(MeshData(pts, np.array([3], np.int32), np.arange(3, dtype=np.int32)))


def test_attributes_follow_the_triangles() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], np.float32)
    corners = np.array([0, 1, 2, 3, 1, 4, 5], np.int32)        # a quad and a triangle
    uv = MapChannel("uv", np.arange(21, dtype=np.float32).reshape(7, 3), np.arange(7, dtype=np.int32))
    mesh = MeshData(pts, np.array([4, 3], np.int32), corners, channels=[uv],
                    normals=np.eye(3, dtype=np.float32), normal_corners=np.array([0, 0, 0, 0, 1, 1, 2], np.int32),
                    material_ids=np.array([5, 7], np.int32), smoothing_groups=np.array([1, 0], np.int32),
                    material_names=["a", "b"])
    tri, _ = triangulate(mesh)
    assert tri.faces.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 5]]
    assert tri.channels[0].corners.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6]]
    assert tri.normal_faces.tolist() == [[0, 0, 0], [0, 0, 0], [1, 1, 2]]
    assert tri.material_ids.tolist() == [5, 5, 7] and tri.smoothing_groups.tolist() == [1, 1, 0]
    assert tri.source_faces.tolist() == [0, 0, 1] and tri.edge_visibility.tolist() == [3, 6, 7]


def test_triangles_pass_through_without_copies_and_drop_degenerate_ones() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 2, 0]], np.float32)
    corners = np.array([0, 1, 2, 1, 3, 2, 0, 3, 4], np.int32)  # the last one is collinear
    uv = MapChannel("uv", np.zeros((9, 3), np.float32), np.arange(9, dtype=np.int32))
    mesh = MeshData(pts, np.full(3, 3, np.int32), corners, channels=[uv],
                    normals=np.eye(3, dtype=np.float32), normal_corners=np.array([0, 0, 0, 1, 1, 1, 2, 2, 2], np.int32),
                    material_ids=np.array([4, 5, 6], np.int32), edge_visibility=np.array([7, 3, 12], np.int32))
    tri, report = triangulate(MeshData(pts, np.full(2, 3, np.int32), corners[:6], channels=[
        MapChannel("uv", uv.values, uv.corners[:6])], normals=mesh.normals, normal_corners=mesh.normal_corners[:6]))
    assert report.degenerate == 0 and tri.faces.tolist() == [[0, 1, 2], [1, 3, 2]]
    assert np.shares_memory(tri.faces, corners) and tri.positions is pts     # views, no copies
    assert tri.normals is mesh.normals and tri.source_faces.tolist() == [0, 1]
    tri, report = triangulate(mesh)
    assert report.degenerate == 1 and report.triangles == 2 and tri.faces.tolist() == [[0, 1, 2], [1, 3, 2]]
    assert tri.channels[0].corners.tolist() == [[0, 1, 2], [3, 4, 5]]
    assert tri.normal_faces.tolist() == [[0, 0, 0], [1, 1, 1]] and tri.material_ids.tolist() == [4, 5]
    assert tri.edge_visibility.tolist() == [7, 3] and tri.source_faces.tolist() == [0, 1]


def test_hidden_faces_are_left_out() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    mesh = MeshData(pts, np.array([3, 3], np.int32), np.array([0, 1, 2, 1, 3, 2], np.int32),
                    face_hidden=np.array([False, True]))
    tri, report = triangulate(mesh)
    assert tri.faces.tolist() == [[0, 1, 2]] and report.hidden == 1


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.floats(0.2, 1.0), min_size=5, max_size=24), st.floats(0, 6.28))
def test_random_star_polygons_cover_their_area_without_flips(radii: list[float], phase: float) -> None:
    n = len(radii)
    ang = phase + np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = np.stack([np.cos(ang) * radii, np.sin(ang) * radii, np.zeros(n)], axis=1)
    tri, report = triangulate(polygon_mesh(pts))
    areas = signed_areas(tri.positions, tri.faces, np.array([0, 0, 1.0]))
    assert (areas > -1e-9).all()
    assert areas.sum() == pytest.approx(polygon_area(pts.astype(np.float32)), rel=1e-4, abs=1e-6)
    assert report.triangles + 0 == tri.triangle_count


@pytest.mark.parametrize("hole_winding", [1, -1])
def test_polygon_with_a_hole(hole_winding: int) -> None:
    outer = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0]], float)
    hole = np.array([[1, 1, 0], [3, 1, 0], [3, 3, 0], [1, 3, 0]], float)[::hole_winding]
    tris = triangulate_polygon(outer, [hole])
    pts = np.concatenate([outer, hole])
    areas = signed_areas(pts, tris, np.array([0, 0, 1.0]))
    assert (areas > 0).all() and areas.sum() == pytest.approx(16 - 4)
    centroids = pts[tris].mean(axis=1)
    inside_hole = (centroids[:, 0] > 1) & (centroids[:, 0] < 3) & (centroids[:, 1] > 1) & (centroids[:, 1] < 3)
    assert not inside_hole.any()


def _ring(n: int, wobble: float = 0.0, lobes: int = 0):
    """A ring of n corners: a circle, a star of ``lobes`` lobes, or (lobes -1) a random radius
    in [1, 1 + wobble] at every corner (each corner a spike or a notch)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + wobble * (np.random.default_rng(0).random(n) if lobes == -1 else np.sin(lobes * t))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def _area2(flat, tris):
    a, b, c = flat[tris[:, 0]], flat[tris[:, 1]], flat[tris[:, 2]]
    return ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


@pytest.mark.parametrize("wobble, lobes", [(0.0, 0), (0.3, 7), (0.5, 50), (0.6, 200), (0.5, -1)])
def test_a_big_polygon_is_cut_into_small_pieces_before_ear_clipping(wobble, lobes):
    """The work is counted, not timed: ear clipping is quadratic in a piece's corners, and the
    pieces' squares add up to O(n * LARGE_POLYGON), not O(n^2) (bench/convert.py --polygon times it)."""
    from vrtools.convert.triangulate import LARGE_POLYGON, split_triangulate
    flat = _ring(20_000, wobble, lobes)
    pieces: list[int] = []
    tris = split_triangulate(flat, pieces)
    assert sum(p * p for p in pieces) <= 4 * LARGE_POLYGON * len(flat)
    assert sum(pieces) < 2 * len(flat) * 1.1
    assert len(tris) == len(flat) - 2
    x, y = flat[:, 0], flat[:, 1]
    polygon = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert (_area2(flat, tris) > 0).all()                      # counter-clockwise, none flipped
    assert 0.5 * _area2(flat, tris).sum() == pytest.approx(polygon, rel=1e-9)


def test_one_big_polygon_through_triangulate():
    flat = _ring(5000, 0.2, 9)
    n = len(flat)
    mesh = MeshData(np.hstack([flat, np.zeros((n, 1))]).astype(np.float32), np.array([n], np.int32),
                    np.arange(n, dtype=np.int32))
    tri, report = triangulate(mesh)
    assert tri.triangle_count == n - 2 and report.ngons == 1 and report.degenerate == 0
