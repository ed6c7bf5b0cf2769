"""Polygons to triangles, right for concave polygons (not a fan from the first vertex).

Triangles pass through; quads are split vectorised along the shorter diagonal that lies inside
the quad (a concave quad has one valid diagonal); larger polygons are projected onto their
best-fit plane (Newell normal) and ear-clipped with mapbox-earcut, then each triangle is oriented
to agree with the polygon's normal, so the source's counter-clockwise winding is kept.
Degenerate polygons (zero area, fewer than three distinct corners) are dropped and counted.
Edge visibility marks the polygon's own edges (bit 0 v0-v1, bit 1 v1-v2, bit 2 v2-v0), not the
diagonals: a quad gives 3 and 6, as ply2vrmesh writes.

Memory: a mesh of visible triangles only passes through without copies (the TriMesh's index
arrays are reshaped views of the input's); otherwise the (T, 3) corner table is the one large
temporary. Areas are checked in float64 a block at a time, never as a float64 copy of the mesh.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..vray.mesh import MapChannel, MeshError, TriMesh
from .mesh import MeshData


_CHUNK = 1 << 16  # triangles per block when checking areas (its float64 temporaries stay ~5 MB)


@dataclass
class TriangulationReport:
    triangles: int = 0
    polygons: int = 0
    ngons: int = 0
    degenerate: int = 0
    hidden: int = 0


def _newell(points: np.ndarray) -> np.ndarray:
    """Newell normals of polygons given as (F, n, 3) corner positions (area-weighted, unnormalised)."""
    nxt = np.roll(points, -1, axis=1)
    return 0.5 * np.cross(points, nxt).sum(axis=1)


def _tri_normal(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    return 0.5 * np.cross(b - a, c - a)


def _split_quads(pos: np.ndarray, quads: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Q, 4) corner slots -> local triangle corner slots (2Q, 3), validity mask (Q,), and visibility.

    Works on corner *slots* 0..3 so that per-corner attributes follow the same split.
    """
    p = pos[quads].astype(np.float64)  # (Q, 4, 3); pos may be float32
    normal = _newell(p)
    # diagonal 0-2: triangles (0,1,2), (0,2,3); diagonal 1-3: (0,1,3), (1,2,3)
    n012 = _tri_normal(p[:, 0], p[:, 1], p[:, 2])
    n023 = _tri_normal(p[:, 0], p[:, 2], p[:, 3])
    n013 = _tri_normal(p[:, 0], p[:, 1], p[:, 3])
    n123 = _tri_normal(p[:, 1], p[:, 2], p[:, 3])
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)
    ok02 = (dot(n012, normal) > 0) & (dot(n023, normal) > 0)
    ok13 = (dot(n013, normal) > 0) & (dot(n123, normal) > 0)
    d02 = np.einsum("ij,ij->i", p[:, 2] - p[:, 0], p[:, 2] - p[:, 0])
    d13 = np.einsum("ij,ij->i", p[:, 3] - p[:, 1], p[:, 3] - p[:, 1])
    use13 = (ok13 & ~ok02) | (ok13 & ok02 & (d13 < d02))
    slots = np.where(use13[:, None, None],
                     np.array([[0, 1, 3], [1, 2, 3]]), np.array([[0, 1, 2], [0, 2, 3]]))
    vis = np.where(use13[:, None], np.array([5, 3]), np.array([3, 6]))  # 013: 0-1,3-0 ; 123: 1-2,2-3
    valid = ok02 | ok13
    return slots.reshape(-1, 3), valid, vis.reshape(-1)


def _earcut_rings(rings: list[np.ndarray]) -> np.ndarray | None:
    """Ear-clip a planar outer ring (and hole rings) on the outer ring's best-fit plane; returns
    (t, 3) indices into the concatenated rings, oriented like the outer ring's Newell normal, or
    None when the outer ring has no area."""
    import mapbox_earcut
    normal = _newell(rings[0][None])[0]
    length = np.linalg.norm(normal)
    if not length > 0 or not np.isfinite(length):
        return None
    normal /= length
    # an orthonormal basis of the polygon's plane, u x v = normal (keeps the orientation)
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(helper, normal)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    centred = np.concatenate(rings) - rings[0].mean(axis=0)
    flat = np.stack([centred @ u, centred @ v], axis=1)
    ends = np.cumsum([len(r) for r in rings]).astype(np.uint32)
    if len(rings) == 1 and len(flat) > LARGE_POLYGON:
        tris = split_triangulate(flat)
    else:
        tris = mapbox_earcut.triangulate_float64(flat, ends).reshape(-1, 3).astype(np.int64)
    a, b, c = flat[tris[:, 0]], flat[tris[:, 1]], flat[tris[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    flip = area < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return tris


#: Above this many corners a polygon is cut in two by a diagonal (recursively) before ear clipping:
#: mapbox-earcut is quadratic on big convex or cocircular rings (300k corners of a circle: 89 s).
LARGE_POLYGON = 256
_TRIES = 24                # candidate diagonals tried per cut before the piece is ear-clipped whole


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the signed area of (a, b, c) for (k, 2) arrays (a or b may be single points)."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _in_cone(p: np.ndarray, i: int, j: int) -> bool:
    """Whether the segment p[i] -> p[j] leaves p[i] into the interior of the counter-clockwise ring
    (O'Rourke's InCone)."""
    m = len(p)
    a, b, a0, a1 = p[i], p[j], p[i - 1], p[(i + 1) % m]
    area = lambda x, y, z: float((y[0] - x[0]) * (z[1] - x[1]) - (y[1] - x[1]) * (z[0] - x[0]))
    if area(a, a1, a0) >= 0:                               # a is convex (or flat)
        return area(a, b, a0) > 0 and area(b, a, a1) > 0
    return not (area(a, b, a1) >= 0 and area(b, a, a0) >= 0)


def _is_diagonal(p: np.ndarray, i: int, j: int) -> bool:
    """Whether p[i]-p[j] is a diagonal of the simple counter-clockwise ring ``p``: inside at both
    ends and touching no edge that does not end at i or j (conservatively: a touch or a collinear
    overlap counts as a crossing)."""
    if not (_in_cone(p, i, j) and _in_cone(p, j, i)):
        return False
    m = len(p)
    a, b = p[i], p[j]
    o = _orient(a, b, p)                                  # side of the line a-b of every corner
    o_next = np.roll(o, -1)                               # edge k: p[k] -> p[k+1]
    straddle = np.flatnonzero(o * o_next <= 0)            # only these edges can touch the segment
    c, d = p[straddle], p[(straddle + 1) % m]
    hit = np.zeros(m, bool)
    hit[straddle] = _orient(c, d, a[None]) * _orient(c, d, b[None]) <= 0
    for k in {i, (i - 1) % m, j, (j - 1) % m}:             # edges that end at i or j
        hit[k] = False
    return not hit.any()


def _candidates(p: np.ndarray, origin: np.ndarray | None = None):
    """Corner pairs to try as cuts, best bets first: about half the ring apart, then a third, a
    quarter, ... (a less even cut still shrinks the piece). Of each span, first the corners nearest
    the whole polygon's centre (``origin``) in two windows that far apart: they see the most of a
    star-shaped or jagged ring, and still do in its pieces, wedges whose own centre is off the
    star's kernel; then those nearest the piece's own centre, then the evenly spaced pair."""
    m = len(p)
    yield 0, m // 2                                   # a convex piece: the first try is right
    centres = ([np.asarray(origin, np.float64)] if origin is not None else []) + [p.mean(axis=0)]
    for n_centre, centre in enumerate(centres):
        dist = np.einsum("ij,ij->i", p - centre, p - centre)
        for span in (m // 2, m // 3, m // 4, m // 8, m // 16):
            w = max(2, span // 2)
            for k in range(_TRIES // 4):
                s = (k * m) // (_TRIES // 4)
                w1 = (s - w // 2 + np.arange(w)) % m
                w2 = (s + span - w // 2 + np.arange(w)) % m
                yield int(w1[np.argmin(dist[w1])]), int(w2[np.argmin(dist[w2])])
                if n_centre == len(centres) - 1:
                    yield s, (s + span) % m
    # the bottoms of the notches (the sharpest reflex corner of each run of reflex corners) see
    # each other across a star-shaped or comb-like piece whose centre lies outside it
    bottoms = _notch_bottoms(p)
    if bottoms.size >= 2:
        for span in (m // 2, m // 4, m // 8):
            for k in range(_TRIES // 6):
                i = int(bottoms[(k * bottoms.size) // (_TRIES // 6)])
                at = int(np.searchsorted(bottoms, (i + span) % m))
                yield i, int(bottoms[at % bottoms.size])


def _notch_bottoms(p: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the sharpest reflex corner of each run of consecutive reflex corners
    of the counter-clockwise ring ``p``: the bottoms of its notches."""
    prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
    a, b = p - prev, nxt - p
    norm = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
    turn = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / np.where(norm > 0, norm, 1.0)   # sine of the turn
    reflex = turn < 0
    if not reflex.any() or reflex.all():
        return np.zeros(0, np.int64)
    start = int(np.flatnonzero(~reflex)[0])                  # walk the ring from a convex corner
    order = (start + np.arange(len(p))) % len(p)
    r = reflex[order]
    run = np.cumsum(np.diff(np.concatenate([[0], r.astype(np.int8)])) == 1)  # run number of each corner
    ids, where = run[r], order[r]
    sharp = np.lexsort((turn[where], ids))                   # by run, sharpest first
    first = np.concatenate([[True], ids[sharp][1:] != ids[sharp][:-1]])
    return np.sort(where[sharp][first])


def split_triangulate(flat: np.ndarray, pieces: list[int] | None = None) -> np.ndarray:
    """Triangles (t, 3) of one big simple ring of (n, 2) points, in O(n log n) for the rings met in
    practice: the ring is cut by a diagonal between corners about half the ring apart (each cut
    tested in O(n) with NumPy), the halves likewise, until the pieces have at most
    :data:`LARGE_POLYGON` corners; each is ear-clipped with mapbox-earcut. A piece where no
    candidate diagonal is found is ear-clipped whole. ``pieces`` gets the size of every piece
    ear-clipped (to count the work)."""
    import mapbox_earcut
    flat = np.asarray(flat, dtype=np.float64)
    n = len(flat)
    origin = flat.mean(axis=0)          # the whole ring's centre: a reference for its pieces' cuts
    ring = np.arange(n, dtype=np.int64)
    if float(_orient(flat[0], flat[1:-1], flat[2:]).sum()) < 0:     # make it counter-clockwise
        ring = ring[::-1].copy()
    out: list[np.ndarray] = []
    stack = [ring]
    while stack:
        idx = stack.pop()
        m = len(idx)
        cut = None
        if m > LARGE_POLYGON:
            p = flat[idx]
            for i, j in _candidates(p, origin):
                i, j = min(i, j), max(i, j)
                if j - i < 2 or j - i > m - 2:
                    continue
                if _is_diagonal(p, i, j):
                    cut = (i, j)
                    break
        if cut is None:
            tris = mapbox_earcut.triangulate_float64(flat[idx], np.array([m], np.uint32)).reshape(-1, 3)
            out.append(idx[tris.astype(np.int64)])
            if pieces is not None:
                pieces.append(m)
            continue
        i, j = cut
        stack.append(idx[i:j + 1])
        stack.append(np.concatenate([idx[j:], idx[:i + 1]]))
    return np.concatenate(out) if out else np.zeros((0, 3), np.int64)


def _earcut(points3: np.ndarray) -> np.ndarray | None:
    """Ear-clip one polygon given its (n, 3) points; returns (t, 3) local corner slots or None."""
    tris = _earcut_rings([points3])
    return None if tris is None or tris.size == 0 else tris


def triangulate_polygon(outer: np.ndarray, holes: list[np.ndarray] | None = None) -> np.ndarray:
    """Triangles of one planar polygon with holes, as (t, 3) indices into ``outer`` followed by
    each hole's points; oriented like ``outer`` (its Newell normal). Holes may wind either way."""
    rings = [np.asarray(outer, np.float64)] + [np.asarray(h, np.float64) for h in (holes or [])]
    tris = _earcut_rings(rings)
    if tris is None:
        raise MeshError("the outer ring has no area")
    return tris


def _edge_visibility(local: np.ndarray, n: int) -> np.ndarray:
    """Bits for the polygon's own edges among each triangle's three edges (slots are 0..n-1)."""
    a, b, c = local[:, 0], local[:, 1], local[:, 2]
    own = lambda x, y: ((y - x) % n == 1) | ((x - y) % n == 1)
    return own(a, b).astype(np.int32) | (own(b, c).astype(np.int32) << 1) | (own(c, a).astype(np.int32) << 2)


def _corner_table(mesh: MeshData, keep: np.ndarray | None, report: TriangulationReport
                  ) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray]:
    """(global corner slot of each triangle corner (T, 3) int64, source polygon (T,), edge bits
    (T,) int32); the first two are None when every polygon is a visible triangle (the identity)."""
    sizes = mesh.face_sizes
    tri_only = keep is None and bool((sizes == 3).all())
    if tri_only:
        vis = (np.full(mesh.face_count, 7, np.int32) if mesh.edge_visibility is None
               else mesh.edge_visibility.astype(np.int32) & 7)
        return None, None, vis
    starts = mesh.face_starts
    visible = np.ones(mesh.face_count, bool) if keep is None else keep
    corner_rows: list[np.ndarray] = []   # (t, 3) indices into mesh.corners (global corner slots)
    face_rows: list[np.ndarray] = []     # (t,) source polygon
    vis_rows: list[np.ndarray] = []

    tri_faces = np.flatnonzero(visible & (sizes == 3))
    if tri_faces.size:
        corner_rows.append(starts[tri_faces][:, None] + np.arange(3))
        face_rows.append(tri_faces)
        if mesh.edge_visibility is not None:   # a triangle source keeps its own edge flags
            vis_rows.append(mesh.edge_visibility[tri_faces].astype(np.int32) & 7)
        else:
            vis_rows.append(np.full(tri_faces.size, 7, dtype=np.int32))

    quad_faces = np.flatnonzero(visible & (sizes == 4))
    if quad_faces.size:
        qc = starts[quad_faces][:, None] + np.arange(4)          # global corner slots (Q, 4)
        local, valid, vis = _split_quads(mesh.positions, mesh.corners[qc])
        owner = np.repeat(np.arange(quad_faces.size), 2)
        good = np.repeat(valid, 2)
        corner_rows.append(qc[owner[good], :][np.arange(good.sum())[:, None], local[good]])
        face_rows.append(quad_faces[owner[good]])
        vis_rows.append(vis[good].astype(np.int32))
        report.degenerate += int((~valid).sum())

    big = np.flatnonzero(visible & (sizes > 4))
    report.ngons = int(big.size)
    for f in big.tolist():
        s, n = int(starts[f]), int(sizes[f])
        slots = np.arange(s, s + n)
        local = _earcut(mesh.positions[mesh.corners[slots]].astype(np.float64))
        if local is None:
            report.degenerate += 1
            continue
        corner_rows.append(slots[local])
        face_rows.append(np.full(local.shape[0], f, dtype=np.int64))
        vis_rows.append(_edge_visibility(local, n))

    if not corner_rows:
        raise MeshError("no triangles left after triangulation (every face is hidden or degenerate)", mesh.source)
    gc = np.concatenate(corner_rows).astype(np.int64, copy=False)
    del corner_rows
    src = np.concatenate(face_rows).astype(np.int64, copy=False)
    vis = np.concatenate(vis_rows).astype(np.int32, copy=False)
    if len(face_rows) > 1:                                        # keep the source's face order
        order = np.argsort(src, kind="stable")
        gc, src, vis = gc[order], src[order], vis[order]
    return gc, src, vis


def _alive(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Triangles that did not collapse: three distinct vertices and a height above 1e-12 of their
    longest edge (in float64, a block at a time so the (T, 3, 3) temporaries stay small). Relative
    to the triangle itself, not the bbox: a small real triangle (the slivers of a finely divided
    circle, a tiny detail of a big scene) stays; collinear corners' rounding noise goes."""
    alive = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    for lo_ in range(0, faces.shape[0], _CHUNK):
        p = pos[faces[lo_:lo_ + _CHUNK]].astype(np.float64)
        e1, e2, e3 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 2] - p[:, 1]
        area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
        longest = np.maximum(np.maximum(np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2)),
                             np.einsum("ij,ij->i", e3, e3))
        alive[lo_:lo_ + _CHUNK] &= area2 > 1e-12 * longest
    return alive


def triangulate(mesh: MeshData) -> tuple[TriMesh, TriangulationReport]:
    """Triangulate every visible polygon; per-corner and per-face data follow the triangles.

    A mesh that is all visible triangles passes through without copies: the result's index
    arrays are then views of the input's (reshaped to (T, 3)), its positions, normals and map
    values the input's own arrays."""
    mesh.validate()
    report = TriangulationReport(polygons=mesh.face_count)
    keep = None
    if mesh.face_hidden is not None and mesh.face_hidden.any():
        keep = ~mesh.face_hidden
        report.hidden = int(mesh.face_hidden.sum())
    gc, src, vis = _corner_table(mesh, keep, report)

    def per_corner(arr: np.ndarray) -> np.ndarray:
        """A per-corner array as (T, 3) int32 triangle corners."""
        if gc is None:
            return arr.reshape(-1, 3).astype(np.int32, copy=False)
        return arr[gc].astype(np.int32, copy=False)

    pos = np.asarray(mesh.positions, dtype=np.float32)
    faces = per_corner(mesh.corners)
    alive = _alive(pos, faces)
    if not alive.all():
        dead = ~alive
        if src is None:
            report.degenerate += int(dead.sum())          # each triangle is its own polygon
        else:
            dead_polys = np.setdiff1d(np.unique(src[dead]), np.unique(src[alive]))
            report.degenerate += int(dead_polys.size)
        if gc is None:                                    # from here on, gc selects what is left
            gc = np.arange(mesh.corners.shape[0], dtype=np.int64).reshape(-1, 3)
            src = np.arange(mesh.face_count, dtype=np.int64)
        gc, src, vis, faces = gc[alive], src[alive], vis[alive], faces[alive]
    del alive
    if faces.shape[0] == 0:
        raise MeshError("no triangles left after triangulation (every face is degenerate)", mesh.source)

    def per_face(arr: np.ndarray | None) -> np.ndarray | None:
        if arr is None:
            return None
        return (arr if src is None else arr[src]).astype(np.int32, copy=False)

    channels = [MapChannel(ch.name, ch.values, per_corner(ch.corners), ch.kind) for ch in mesh.channels]
    tri = TriMesh(
        positions=pos,
        faces=faces,
        normals=None if mesh.normals is None else np.asarray(mesh.normals, dtype=np.float32),
        normal_faces=None if mesh.normal_corners is None else per_corner(mesh.normal_corners),
        channels=channels,
        material_ids=per_face(mesh.material_ids),
        material_names=list(mesh.material_names),
        smoothing_groups=per_face(mesh.smoothing_groups),
        edge_visibility=vis,
        velocities=None if mesh.velocities is None else np.asarray(mesh.velocities, dtype=np.float32),
        source_faces=(np.arange(faces.shape[0], dtype=np.int32) if src is None else src.astype(np.int32)),
        name=mesh.name,
    )
    report.triangles = tri.triangle_count
    return tri, report
