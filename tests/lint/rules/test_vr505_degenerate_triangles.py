"""VR505 degenerate-triangles: zero-area triangles, relative to the mesh's size."""

from __future__ import annotations

import numpy as np
import pytest

from vrtools.diagnostics import Severity
from vrtools.lint import LintConfig, lint_text
from vrtools.lint.rules.vr505_degenerate_triangles import degenerate
from vrtools.parse.writer import format_value

from ..helpers import lint, where
from ..helpers import static_mesh as mesh

# a unit square (0-3), a point on its bottom edge (4) and one a hair above it (5)
VERTS = ("ListVector(Vector(0,0,0),Vector(1,0,0),Vector(0,1,0),Vector(1,1,0),Vector(0.5,0,0),"
         "Vector(0.5,0.001,0))")


def test_repeated_vertices_and_collinear_points() -> None:
    text = mesh(vertices=VERTS, faces="ListInt(0,1,2, 2,1,3, 0,4,1, 3,3,2, 0,1,5)")
    d = lint(text, "VR505")
    assert where(d) == [("VR505", 3, 9)]
    assert d[0].message == ("2 of 5 triangles have zero area (a repeated vertex or collinear points), "
                            "the first is triangle 2 (vertices 0, 4, 1)")
    assert d[0].severity is Severity.WARNING and d[0].pointer == "GeomStaticMesh@m/faces"


def test_thin_but_real_triangles_pass_and_the_option_scales() -> None:
    text = mesh(vertices=VERTS, faces="ListInt(0,1,2, 0,1,5)")  # area 5e-4 of a diagonal^2 of 2
    assert lint(text, "VR505") == []
    config = LintConfig(select=["VR505"], options={"VR505": {"area_epsilon": 1e-3}})
    d = lint_text(text, config, "t.vrscene").diagnostics
    assert [x.message for x in d] == ["1 of 2 triangles has zero area (a repeated vertex or collinear points), "
                                      "the first is triangle 1 (vertices 0, 1, 5)"]


def test_the_tolerance_is_relative_to_the_mesh_size() -> None:
    tiny = "ListVector(Vector(0,0,0),Vector(1e-6,0,0),Vector(0,1e-6,0))"
    assert lint(mesh(vertices=tiny, faces="ListInt(0,1,2)"), "VR505") == []


def test_out_of_range_and_non_finite_triangles_are_left_to_other_rules() -> None:
    text = mesh(vertices='ListVectorHex("0000C07F00000000000000000000803F00000000000000000000000000000000")',
                faces="ListInt(0,0,1, 1,2,7, 1,2)")
    assert lint(text, "VR505") == []


def test_zipc_payload_and_animation() -> None:
    rng = np.random.default_rng(1)
    verts = rng.random((70, 3)).astype(np.float32)
    faces = np.arange(90, dtype=np.int32) % 70
    faces[30:33] = (5, 6, 5)
    text = mesh(vertices=format_value(verts),
                faces=f"interpolate((1, ListInt(0,1,2)), (2, {format_value(faces)}))")
    assert text.count("ZIPC") == 2
    d = lint(text, "VR505")
    assert where(d) == [("VR505", 3, 9)]
    assert d[0].message == ("1 of 30 triangles at frame 2 has zero area (a repeated vertex or collinear points), "
                            "the first is triangle 10 (vertices 5, 6, 5)")


def test_vectorised_on_a_large_mesh() -> None:
    n = 300_000
    grid = np.stack(np.meshgrid(np.arange(n // 100 + 1), np.arange(101), indexing="ij"), -1).reshape(-1, 2)
    verts = np.column_stack([grid, np.zeros(len(grid))]).astype(np.float32)
    tris = np.column_stack([np.arange(n), np.arange(n) + 1, np.arange(n) + 101]).astype(np.int32)
    tris[[7, n - 1]] = (3, 3, 4)
    count, first, total = degenerate(verts, tris.reshape(-1), 1e-12)
    assert (count, first, total) == (2, 7, n)


def _reference(vertices: np.ndarray, faces: np.ndarray, epsilon: float) -> tuple[int, int, int]:
    """The rule's definition, one triangle at a time."""
    tris = faces[: len(faces) // 3 * 3].reshape(-1, 3)
    v = vertices.astype(np.float64)
    finite = np.isfinite(v).all(axis=1)
    if not finite.any():
        return 0, -1, len(tris)
    lo, hi = v[finite].min(axis=0), v[finite].max(axis=0)
    limit = 2.0 * epsilon * float(np.dot(hi - lo, hi - lo))
    bad = []
    for k, (i, j, l) in enumerate(tris.tolist()):
        if min(i, j, l) < 0 or max(i, j, l) >= len(v) or not finite[[i, j, l]].all():
            continue
        if len({i, j, l}) < 3 or np.linalg.norm(np.cross(v[j] - v[i], v[l] - v[i])) <= limit:
            bad.append(k)
    return len(bad), bad[0] if bad else -1, len(tris)


@pytest.mark.parametrize("seed", range(6))
def test_the_vectorised_check_is_the_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    verts = rng.random((40, 3)).astype(np.float32)
    verts[5] = verts[3] + 0.5 * (verts[4] - verts[3])          # collinear with 3 and 4
    faces = rng.integers(0, 40, 300).astype(np.int32)
    faces[:6] = (3, 4, 5, 7, 7, 8)
    if seed % 2:
        verts[rng.integers(0, 40, 3)] = np.nan                  # the masked paths
        faces[rng.integers(0, 300, 4)] = rng.choice([-1, 40, 99], 4)
    assert degenerate(verts, faces, 1e-12) == _reference(verts, faces, 1e-12)
