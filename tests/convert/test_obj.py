"""OBJ reader: small inline files for every statement and corner form (exact arrays), errors with
their line numbers, files written by trimesh, the corpus OBJs and a generated 200k-face file."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.diagnostics import Severity, SourceLoc
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers.obj import MaterialInfo, load_obj, read_mtl, read_obj, read_obj_materials

from ..conftest import CORPUS

VRMESH = CORPUS / "vrmesh"
F32 = np.float32


def write(tmp_path: Path, text: str | bytes, name: str = "m.obj") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def test_positions_polygons_and_defaults(tmp_path: Path) -> None:
    m = read_obj(write(tmp_path, SQUARE + "v 2 0.5 -1.25\nf 1 2 3 4\nf 2 5 3\n", "plain.obj"))
    assert m.positions.dtype == F32
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, -1.25]]
    assert m.face_sizes.tolist() == [4, 3] and m.face_sizes.dtype == np.int32
    assert m.corners.tolist() == [0, 1, 2, 3, 1, 4, 2] and m.corners.dtype == np.int32
    assert m.normals is None and m.normal_corners is None and m.channels == []
    assert m.material_ids is None and m.material_names == [] and m.smoothing_groups is None
    assert m.name == "plain" and m.source == str(tmp_path / "plain.obj")


def test_ngons_are_kept(tmp_path: Path) -> None:
    text = SQUARE + "v 2 0 0\nv 2 1 0\nf 1 2 5 6 3 4\nf 1 2 3 4 1\n"
    m = read_obj(write(tmp_path, text))
    assert m.face_sizes.tolist() == [6, 5]
    assert m.corners.tolist() == [0, 1, 4, 5, 2, 3, 0, 1, 2, 3, 0]


@pytest.mark.parametrize("form, has_uv, has_normal", [
    ("{v}", False, False), ("{v}/{t}", True, False), ("{v}//{n}", False, True), ("{v}/{t}/{n}", True, True)])
def test_each_corner_form(tmp_path: Path, form: str, has_uv: bool, has_normal: bool) -> None:
    text = SQUARE + "vt 0.25 0.5\nvt 0.75 0.5 0.125\nvn 0 0 1\nvn 0 0 -1\n"
    corners = [(1, 2, 1), (2, 1, 2), (3, 2, 1), (4, 1, 2)]
    text += "f " + " ".join(form.format(v=v, t=t, n=n) for v, t, n in corners) + "\n"
    text += "f " + " ".join(form.format(v=v, t=t, n=n) for v, t, n in corners[:3]) + "\n"
    m = read_obj(write(tmp_path, text))
    assert m.corners.tolist() == [0, 1, 2, 3, 0, 1, 2]
    if has_uv:
        (uv,) = m.channels
        assert (uv.name, uv.kind) == ("uv", "uv")
        assert uv.values.tolist() == [[0.25, 0.5, 0], [0.75, 0.5, 0.125]] and uv.values.dtype == F32
        assert uv.corners.tolist() == [1, 0, 1, 0, 1, 0, 1]
    else:
        assert m.channels == []
    if has_normal:
        assert m.normals.tolist() == [[0, 0, 1], [0, 0, -1]]
        assert m.normal_corners.tolist() == [0, 1, 0, 1, 0, 1, 0]
    else:
        assert m.normals is None


def test_mixed_forms_fill_missing_uvs_and_normals(tmp_path: Path) -> None:
    text = SQUARE + "vt 0.5 0.5\nvn 1 0 0\n"
    text += "f 1/1/1 2/1/1 3/1/1\n"          # all three
    text += "f 1 3 4\n"                      # nothing: uv (0,0,0) appended, flat normal +z
    text += "f 1//1 2/1 4\n"                 # mixed within one face
    notes = Notes()
    f = load_obj(write(tmp_path, text), notes=notes)
    m = f.mesh
    (uv,) = m.channels
    assert uv.values.tolist() == [[0.5, 0.5, 0], [0, 0, 0]]
    assert uv.corners.tolist() == [0, 0, 0, 1, 1, 1, 1, 0, 1]
    # normals: vn 1 0 0, then one flat normal per face lacking some vn (faces 1 and 2, both +z)
    assert m.normals.tolist() == [[1, 0, 0], [0, 0, 1], [0, 0, 1]]
    assert m.normal_corners.tolist() == [0, 0, 0, 1, 1, 1, 0, 2, 2]
    assert any("no texture coordinate" in n for n in notes.messages) and any("no normal" in n for n in notes.messages)
    assert f.notes == notes.diagnostics


def test_flat_normal_of_a_tilted_quad(tmp_path: Path) -> None:
    # a quad in the plane x + z = 1, counter-clockwise seen from +x+z: normal (1, 0, 1) / sqrt 2
    text = "v 1 0 0\nv 1 1 0\nv 0 1 1\nv 0 0 1\nvn 0 1 0\nf 1 2 3 4\nf 1//1 2//1 3//1\n"
    m = read_obj(write(tmp_path, text))
    np.testing.assert_allclose(m.normals[1], [np.sqrt(0.5), 0, np.sqrt(0.5)], atol=1e-6)
    assert m.normal_corners.tolist() == [1, 1, 1, 1, 0, 0, 0]


def test_negative_indices_count_back_from_the_current_line(tmp_path: Path) -> None:
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
            "f -3/-3/-1 -2/-2/-1 -1/-1/-1\n"
            "v 0 1 0\nvt 0 1\n"
            "f -4/-4 -2/-2 -1/-1\n"        # v: 4-4=0, 4-2=2, 4-1=3
            "f 1 -3 4\n")                   # mixed absolute and relative
    m = read_obj(write(tmp_path, text))
    assert m.corners.tolist() == [0, 1, 2, 0, 2, 3, 0, 1, 3]
    assert m.channels[0].corners.tolist() == [0, 1, 2, 0, 2, 3, 4, 4, 4]   # last face: no vt -> extra
    assert m.normal_corners[:3].tolist() == [0, 0, 0]


def test_materials_in_order_of_first_appearance(tmp_path: Path) -> None:
    text = SQUARE + ("f 1 2 3\nusemtl wood\nf 1 2 3\nusemtl  metal \nf 1 3 4\nusemtl wood\nf 2 3 4\n"
                     "usemtl default\nf 1 2 4\n")
    m = read_obj(write(tmp_path, text))
    assert m.material_names == ["default", "wood", "metal"]
    assert m.material_ids.tolist() == [0, 1, 2, 1, 0] and m.material_ids.dtype == np.int32


def test_materials_without_faces_before_the_first_usemtl(tmp_path: Path) -> None:
    m = read_obj(write(tmp_path, SQUARE + "usemtl b\nf 1 2 3\nusemtl a\nf 1 3 4\n"))
    assert m.material_names == ["b", "a"] and m.material_ids.tolist() == [0, 1]


def test_smoothing_groups(tmp_path: Path) -> None:
    text = SQUARE + "f 1 2 3\ns 3\nf 1 2 3\ns off\nf 1 3 4\ns 12\nf 2 3 4\ns 0\nf 1 2 4\ns OFF\nf 1 2 4\n"
    m = read_obj(write(tmp_path, text))
    assert m.smoothing_groups.tolist() == [0, 3, 0, 12, 0, 0] and m.smoothing_groups.dtype == np.int32


def test_objects_and_groups(tmp_path: Path) -> None:
    text = SQUARE + ("f 1 2 3\no first\ng a b\nf 1 2 3\ng c\nf 1 3 4\no second\nf 2 3 4\ng a b\nf 1 2 4\n"
                     "g\nf 1 2 4\n")
    f = load_obj(write(tmp_path, text))
    assert f.object_names == ["first", "second"] and f.object_ids.tolist() == [-1, 0, 0, 1, 1, 1]
    assert f.group_names == ["a b", "c", "default"] and f.group_ids.tolist() == [-1, 0, 1, 1, 0, 2]
    assert f.mesh.name == "first"
    assert f.face_lines.tolist() == [5, 8, 10, 12, 14, 16]


def test_name_falls_back_to_the_first_group(tmp_path: Path) -> None:
    assert read_obj(write(tmp_path, SQUARE + "g body\nf 1 2 3\n")).name == "body"


def test_vertex_colours(tmp_path: Path) -> None:
    text = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 0.5\nf 1 2 3\n"
    m = read_obj(write(tmp_path, text))
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    (col,) = m.channels
    assert (col.name, col.kind) == ("color", "color")
    assert col.values.tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 0.5]]
    assert col.corners.tolist() == [0, 1, 2]


def test_partial_colours_alpha_and_w(tmp_path: Path) -> None:
    text = "v 0 0 0 1 0 0 0.5\nv 1 0 0\nv 1 1 0 2\nf 1 2 3\n"   # rgba, none, x y z w
    notes = Notes()
    m = read_obj(write(tmp_path, text), notes=notes)
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    assert m.channels[0].values.tolist() == [[1, 0, 0], [1, 1, 1], [1, 1, 1]]
    assert any("no colour" in n for n in notes.messages)


def test_continuations_comments_crlf_bom_and_whitespace(tmp_path: Path) -> None:
    text = ("\ufeff# header comment\r\n"
            "v 0 0 0 # trailing comment\r\n"
            "\tv\t1 0 0\r\n"
            "   v 1 1 \\\r\n"
            "     0\r\n"
            "\r\n"
            "v 0 1 0\r\n"
            "f 1 2 \\\n3 \\\n 4\r\n"
            "  # indented comment\r\n"
            "f 1 3 4 #f 9 9 9\r\n")
    f = load_obj(write(tmp_path, text))
    m = f.mesh
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    assert m.face_sizes.tolist() == [4, 3] and m.corners.tolist() == [0, 1, 2, 3, 0, 2, 3]
    assert f.face_lines.tolist() == [8, 12]


def test_old_mac_line_ends(tmp_path: Path) -> None:
    m = read_obj(write(tmp_path, SQUARE.replace("\n", "\r") + "f 1 2 3\rf 1 3 4\r"))
    assert m.positions.shape == (4, 3) and m.corners.tolist() == [0, 1, 2, 0, 2, 3]
    with pytest.raises(MeshError) as exc:
        read_obj(write(tmp_path, SQUARE.replace("\n", "\r") + "f 1 2 3\rf 1 9 3\r"))
    assert exc.value.line == 6


def test_skipped_statements_are_noted(tmp_path: Path) -> None:
    text = SQUARE + "l 1 2\np 3\nvp 0.5\nf 1 2 3\nfrobnicate 7\n"
    notes = Notes()
    m = read_obj(write(tmp_path, text), notes=notes)
    assert m.face_count == 1
    assert any("l, p, vp" in n for n in notes.messages)
    assert any("frobnicate" in n and "line 9" in n for n in notes.messages)
    freeform, unknown = notes.diagnostics                    # each a Diagnostic at its first line
    path = str(tmp_path / "m.obj")
    assert (freeform.code, freeform.name, freeform.severity) == ("VRC01", "skipped-geometry", Severity.WARNING)
    assert freeform.loc == SourceLoc(path, 5, 1)             # "l 1 2", the first skipped one
    assert (unknown.code, unknown.name, unknown.loc) == ("VRC02", "skipped-data", SourceLoc(path, 9, 1))


def test_mtllib_materials(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "mats.mtl").write_text(
        "# materials\nnewmtl red\nKd 1 0 0\nmap_Kd -s 1 1 1 -o 0.5 0.5 -clamp on tex dir/red.png\n"
        "Ns 96.5\nd 0.5\nillum 2\n\nnewmtl glass\r\nKd 0.2\r\nTr 0.25\r\nmap_Bump bump.png\r\n")
    text = "mtllib lib/mats.mtl\nmtllib missing.mtl\n" + SQUARE + "usemtl red\nf 1 2 3\nusemtl glass\nf 1 3 4\n"
    notes = Notes()
    f = load_obj(write(tmp_path, text), notes=notes)
    assert f.mtllibs == [str(tmp_path / "lib" / "mats.mtl"), str(tmp_path / "missing.mtl")]
    red, glass = f.materials
    assert red == MaterialInfo("red", (1.0, 0.0, 0.0), "tex dir/red.png", 96.5, 0.5,
                               str(tmp_path / "lib" / "mats.mtl"), 2, {"d": "0.5", "illum": "2"})
    assert red.diffuse_map_path == tmp_path / "lib" / "tex dir" / "red.png"
    assert glass.diffuse == (0.2, 0.2, 0.2) and glass.opacity == 0.75 and glass.line == 9
    assert glass.params == {"Tr": "0.25", "map_Bump": "bump.png"}
    assert f.material("glass") is glass and f.material("nope") is None
    assert f.mesh.material_names == ["red", "glass"]
    assert any("missing.mtl" in n for n in notes.messages)


def test_read_mtl_errors(tmp_path: Path) -> None:
    path = tmp_path / "bad.mtl"
    path.write_text("newmtl a\nKd 1 x 0\n")
    with pytest.raises(MeshError) as exc:
        read_mtl(path)
    assert exc.value.line == 2 and "Kd" in exc.value.message
    path.write_text("Kd 1 1 1\n")
    with pytest.raises(MeshError, match="before any newmtl"):
        read_mtl(path)


def test_broken_mtl_is_a_note_not_an_error(tmp_path: Path) -> None:
    (tmp_path / "bad.mtl").write_text("newmtl a\nNs many\n")
    notes = Notes()
    f = load_obj(write(tmp_path, "mtllib bad.mtl\n" + SQUARE + "usemtl a\nf 1 2 3\n"), notes=notes)
    assert f.materials == [] and any("Ns" in n for n in notes.messages)
    assert [(d.code, d.loc) for d in notes] == [("VRC09", SourceLoc(str(tmp_path / "bad.mtl"), 2, 1))]  # at the error
    assert f.mesh.material_names == ["a"]


# ---- errors ------------------------------------------------------------------------------------

def error_of(tmp_path: Path, text: str) -> MeshError:
    with pytest.raises(MeshError) as exc:
        read_obj(write(tmp_path, text), notes=Notes(strict=True))   # dirty data too: --strict refuses it
    return exc.value


@pytest.mark.parametrize("text, line, words", [
    (SQUARE + "f 1 2 3\nf 1 2 5\n", 6, ["vertex 5", "4 vertices"]),
    (SQUARE + "f 1 2 3\n\n# c\nf 0 1 2\n", 8, ["start at 1"]),
    (SQUARE + "f -5 1 2\n", 5, ["vertex -5", "only 4"]),
    (SQUARE + "vt 0 0\nf 1/1 2/2 3/1\n", 6, ["texture coordinate 2"]),
    (SQUARE + "vn 0 0 1\nf 1//1 2//1 3//2\n", 6, ["normal 2"]),
    (SQUARE + "f 1/1 2/1 3/1\n", 5, ["texture coordinate 1", "has 0"]),
    ("v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n", 3, ["malformed vertex", "1 x 0"]),
    ("v 0 0 0\nv 1 0 0\nv 1 1.5.2 0\nf 1 2 3\n", 3, ["malformed vertex"]),
    (SQUARE + "f 1 2 3\nf 1 2 3.5\n", 6, ["malformed face"]),
    (SQUARE + "f 1 2 3\nf 1 - 3\n", 6, ["malformed face"]),
    (SQUARE + "f 1/x/1 2 3\n", 5, ["malformed face"]),
    (SQUARE + "f 1 2\n", 5, ["2 corners", "fewer than 3"]),
    (SQUARE + "f 1 2 3\nf 1 /2 3\n", 6, ["'/' must follow"]),
    (SQUARE + "f 1///2 2 3\n", 5, ["'/' must follow"]),
    (SQUARE + "f 1 2 3 / 4\n", 5, ["'/' must follow"]),
    (SQUARE + "vt 0 0\nvn 0 0 1\nf 1/1/1/1 2 3\n", 7, ["more than"]),
    (SQUARE + "vt 0 0\nvn 0 0 1\nf 1//1/1 2 3\n", 7, ["more than"]),
    ("v 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", 1, ["2 numbers"]),
    (SQUARE + "vt 0 0 0 0\nf 1/1 2/1 3/1\n", 5, ["4 numbers"]),
    (SQUARE + "vn 0 1\nf 1//1 2//1 3//1\n", 5, ["2 numbers", "expected 3"]),
    (SQUARE + "s 1 2\nf 1 2 3\n", 5, ["smoothing"]),
    (SQUARE + "s on\nf 1 2 3\n", 5, ["smoothing"]),
    ("v 0 0 0\nv 1 \\\n0 0\nv 1 1 0\nv 1 1\nf 1 2 3\n", 5, ["2 numbers"]),
    ("v 0 0 0\nv 1 0 0\x01\nv 1 1 0\nf 1 2 3\n", 2, ["control character"]),
])
def test_errors_name_the_line(tmp_path: Path, text: str, line: int, words: list[str]) -> None:
    err = error_of(tmp_path, text)
    assert err.line == line, str(err)
    for w in words:
        assert w in err.message, str(err)
    assert str(err).startswith(f"{tmp_path / 'm.obj'}:{line}: ")


def test_no_faces_and_missing_file(tmp_path: Path) -> None:
    assert "no faces" in error_of(tmp_path, SQUARE).message
    with pytest.raises(MeshError, match="cannot read"):
        read_obj(tmp_path / "nope.obj")


def test_nan_coordinates_are_refused(tmp_path: Path) -> None:
    assert "NaN" in error_of(tmp_path, "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n").message


# ---- other writers, corpus, size ---------------------------------------------------------------

def test_file_written_by_trimesh(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(1, 2, 3))
    rng = np.random.default_rng(4)
    uv = rng.random((len(box.vertices), 2))
    normals = box.vertices / np.linalg.norm(box.vertices, axis=1, keepdims=True)
    material = trimesh.visual.material.SimpleMaterial(diffuse=[255, 0, 0, 255])
    tm = trimesh.Trimesh(box.vertices, box.faces, vertex_normals=normals, process=False,
                         visual=trimesh.visual.TextureVisuals(uv=uv, material=material))
    tm.export(tmp_path / "x.obj", include_normals=True)
    f = load_obj(tmp_path / "x.obj")
    m = f.mesh
    np.testing.assert_allclose(m.positions, tm.vertices, atol=1e-7)
    assert (m.face_sizes == 3).all()
    assert np.array_equal(m.corners.reshape(-1, 3), tm.faces)
    (ch,) = m.channels
    np.testing.assert_allclose(ch.values[:, :2], uv, atol=1e-7)
    assert np.array_equal(ch.corners, m.corners)
    np.testing.assert_allclose(m.normals, tm.vertex_normals, atol=1e-7)
    assert np.array_equal(m.normal_corners, m.corners)
    assert len(m.material_names) == 1 and f.materials[0].name == m.material_names[0]
    assert f.materials[0].diffuse == (1.0, 0.0, 0.0)


def test_vertex_colours_written_by_trimesh(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box()
    colors = np.random.default_rng(5).integers(0, 256, (8, 4), dtype=np.uint8)
    colors[:, 3] = 255
    tm = trimesh.Trimesh(box.vertices, box.faces, vertex_colors=colors, process=False)
    tm.export(tmp_path / "c.obj")
    m = read_obj(tmp_path / "c.obj")
    np.testing.assert_allclose(m.positions, tm.vertices, atol=1e-7)
    assert np.array_equal(m.corners.reshape(-1, 3), tm.faces)
    np.testing.assert_allclose(m.channels[0].values, colors[:, :3] / 255.0, atol=1e-6)


needs_vrmesh_corpus = pytest.mark.skipif(not VRMESH.is_dir(), reason="../shared/corpus/vrmesh is absent")


@needs_vrmesh_corpus
def test_corpus_cube() -> None:
    m = read_obj(VRMESH / "cube.obj")
    assert m.positions.shape == (8, 3) and m.face_sizes.tolist() == [4] * 6
    assert m.channels[0].values.shape == (4, 3) and m.normals.shape == (6, 3)
    assert m.material_names == ["red", "blue"] and m.material_ids.tolist() == [0, 0, 1, 1, 1, 1]
    assert m.corners[:4].tolist() == [0, 3, 2, 1] and m.normal_corners[:8].tolist() == [0] * 4 + [1] * 4


@needs_vrmesh_corpus
def test_corpus_concave_hexagon_stays_one_polygon() -> None:
    m = read_obj(VRMESH / "concave2.obj")
    assert m.face_sizes.tolist() == [6] and m.corners.tolist() == [2, 3, 4, 5, 0, 1]


@needs_vrmesh_corpus
def test_corpus_smoothing_groups() -> None:
    m = read_obj(VRMESH / "sg.obj")
    assert m.positions.shape == (6, 3) and m.face_count == 3
    assert m.smoothing_groups.tolist() == [3, 5, 0]
    assert m.material_names == ["m0"] and m.material_ids.tolist() == [0, 0, 0]


def grid_obj(n: int) -> tuple[str, np.ndarray]:
    """An n x n vertex grid: quads and triangle pairs alternating, with vt and vn."""
    ij = np.arange(n * n).reshape(n, n)
    xs, ys = np.meshgrid(np.arange(n, dtype=np.float64), np.arange(n, dtype=np.float64))
    pos = np.stack([xs.ravel() * 0.5, ys.ravel() * 0.25, np.sin(xs.ravel())], axis=1)
    lines = ["v %.6f %.6f %.6f" % tuple(p) for p in pos]
    lines += ["vt %.6f %.6f" % (p[0] / n, p[1] / n) for p in pos]
    lines += ["vn 0 0 1"]
    a, b, c, d = (ij[:-1, :-1].ravel() + 1, ij[:-1, 1:].ravel() + 1, ij[1:, 1:].ravel() + 1,
                  ij[1:, :-1].ravel() + 1)
    for k in range(a.size):
        w, x, y, z = a[k], b[k], c[k], d[k]
        if k % 2 == 0:
            lines.append(f"f {w}/{w}/1 {x}/{x}/1 {y}/{y}/1 {z}/{z}/1")
        else:
            lines.append(f"f {w}/{w}/1 {x}/{x}/1 {y}/{y}/1")
            lines.append(f"f {w}/{w}/1 {y}/{y}/1 {z}/{z}/1")
    return "\n".join(lines) + "\n", pos


def test_generated_200k_faces(tmp_path: Path) -> None:
    text, pos = grid_obj(366)                 # 365^2 cells: 66,613 quads + 2 x 66,612 triangles
    path = write(tmp_path, text, "grid.obj")
    m = read_obj(path)
    cells = 365 * 365
    assert m.face_count == (cells + 1) // 2 + 2 * (cells // 2) == 199_837
    assert m.positions.shape == (366 * 366, 3)
    np.testing.assert_allclose(m.positions[[0, 1, 366, 1000, -1]], pos[[0, 1, 366, 1000, -1]], atol=5e-7)
    # cell k = 0 is a quad, k = 1 two triangles, k = 2 a quad
    assert m.face_sizes[:4].tolist() == [4, 3, 3, 4]
    assert m.corners[:13].tolist() == [0, 1, 367, 366, 1, 2, 368, 1, 368, 367, 2, 3, 369]
    assert np.array_equal(m.channels[0].corners, m.corners)
    assert (m.normal_corners == 0).all() and m.normals.tolist() == [[0, 0, 1]]
    last = 365 * 365 - 1                      # cell 133224 (even): a quad of the last row and column
    assert m.face_sizes[-1] == 4 and m.corners[-4:].tolist() == [366 * 365 - 2, 366 * 365 - 1,
                                                                 366 * 366 - 1, 366 * 366 - 2]
    assert last % 2 == 0


@pytest.mark.parametrize("max_runs", [100_000, 3])
def test_interleaved_vertices_and_faces(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, max_runs: int) -> None:
    # one triangle after each vertex triple, with relative indices: many runs of lines (both the
    # slicing and the masked gathering of them)
    from vrtools.convert.readers import obj
    monkeypatch.setattr(obj, "_MAX_SLICED_RUNS", max_runs)
    rows = []
    for k in range(50):
        rows += [f"v {k} 0 0", f"v {k} 1 0", f"v {k} 0 1", "usemtl m%d" % (k % 3), f"s {k % 4}",
                 "f -3 -2 -1"]
    m = read_obj(write(tmp_path, "\n".join(rows) + "\n"))
    assert m.face_count == 50 and m.corners.tolist() == list(range(150))
    assert m.positions[::3, 0].tolist() == list(range(50))
    assert m.material_names == ["m0", "m1", "m2"] and m.material_ids.tolist() == [k % 3 for k in range(50)]
    assert m.smoothing_groups.tolist() == [k % 4 for k in range(50)]


def test_texture_coordinates_with_one_two_or_three_numbers(tmp_path: Path) -> None:
    text = SQUARE + "vt 0.5\nvt 0.25 0.75\nvt 1 1 0.5\nf 1/1 2/2 3/3\n"
    (uv,) = read_obj(write(tmp_path, text)).channels
    assert uv.values.tolist() == [[0.5, 0, 0], [0.25, 0.75, 0], [1, 1, 0.5]]


def test_utf8_names_and_windows_mtllib_path(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "m.mtl").write_text("newmtl Holz_ä\nKd 0.5 0.25 0\n", encoding="utf-8")
    text = "mtllib sub\\m.mtl\no Stuhl_ü\n" + SQUARE + "usemtl Holz_ä\nf 1 2 3\n"
    f = load_obj(write(tmp_path, text))
    assert f.mesh.material_names == ["Holz_ä"] and f.mesh.name == "Stuhl_ü"
    assert f.material("Holz_ä").diffuse == (0.5, 0.25, 0.0)


def test_read_obj_materials_without_the_geometry(tmp_path: Path) -> None:
    (tmp_path / "a b.mtl").write_text("newmtl one\nKd 1 1 1\n")
    (tmp_path / "c.mtl").write_text("newmtl two\nNs 5\n")
    (tmp_path / "d.mtl").write_text("newmtl three\n")
    text = "# x\n  mtllib a b.mtl\n" + SQUARE + "mtllib c.mtl d.mtl gone.mtl # comment\nf 1 2 3\n"
    notes = Notes()
    mats = read_obj_materials(write(tmp_path, text), notes=notes)
    assert [m.name for m in mats] == ["one", "two", "three"] and mats[1].shininess == 5.0
    assert notes.messages == ["material library 'gone.mtl' (line 7) not found: materials have names only"]
    [note] = notes
    assert note.code == "VRC09" and note.loc == SourceLoc(str(tmp_path / "m.obj"), 7, 1)
    assert [m.name for m in load_obj(tmp_path / "m.obj").materials] == ["one", "two", "three"]


# ---- differential fuzzing against a plain line-by-line reader -----------------------------------

def reference_obj(data: bytes) -> dict:
    """The same reading rules, one line at a time in plain Python (slow, obviously right).
    Raises ValueError where read_obj must raise MeshError. (The fuzz alphabet has no '_', so
    Python's float() and NumPy's parser agree on what a number is.)"""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    data = data.replace(b"\r", b" " if b"\n" in data else b"\n")
    data = re.sub(rb"\\[ \t]*\n", lambda m: b" " * len(m.group()), data)
    v, vt, vn, col, faces = [], [], [], [], []
    state = {"usemtl": None, "s": None}
    seen = {"usemtl": False, "s": False}
    for raw in data.split(b"\n"):
        line = raw.split(b"#", 1)[0]
        words = line.split()
        if not words:
            continue
        key, rest = words[0], words[1:]
        if key in (b"v", b"vt", b"vn"):
            nums = [float(w) for w in rest]            # ValueError on a malformed number
            if key == b"v":
                if len(nums) not in (3, 4, 6, 7):
                    raise ValueError("vertex count")
                v.append(nums[:3])
                col.append(nums[3:6] if len(nums) >= 6 else None)
            elif key == b"vt":
                if len(nums) not in (1, 2, 3):
                    raise ValueError("vt count")
                vt.append((nums + [0.0, 0.0])[:3])
            else:
                if len(nums) != 3:
                    raise ValueError("vn count")
                vn.append(nums)
        elif key == b"f":
            corners = []
            for w in rest:
                parts = w.split(b"/")
                if len(parts) > 3 or parts[0] == b"":
                    raise ValueError("corner form")
                got = []
                for p in parts:
                    if p == b"":                        # v//vn, or trailing slashes: "1/", "1//"
                        got.append(None)
                        continue
                    if not re.fullmatch(rb"[+-]?\d+", p):
                        raise ValueError("index syntax")
                    got.append(int(p))
                got = (got + [None, None])[:3]
                counts = (len(v), len(vt), len(vn))
                out = []
                for k, i in enumerate(got):
                    if i is None:
                        out.append(None)
                        continue
                    j = i - 1 if i > 0 else counts[k] + i
                    if i == 0 or j < 0:
                        raise ValueError("index")
                    out.append(j)
                corners.append(out)
            if len(corners) < 3:
                raise ValueError("face size")
            faces.append((corners, state["usemtl"], state["s"]))
        elif key == b"usemtl":
            seen["usemtl"] = True
            state["usemtl"] = line.strip()[6:].strip()
        elif key == b"s":
            seen["s"] = True
            if len(rest) > 1:
                raise ValueError("s")
            value = 0 if not rest or rest[0].lower() == b"off" else int(rest[0])
            if not 0 <= value <= 2**31 - 1:
                raise ValueError("s range")
            state["s"] = value
    if not faces:
        raise ValueError("no faces")
    for corners, _, _ in faces:                       # positive indices may point forwards
        for c in corners:
            for k, n in enumerate((len(v), len(vt), len(vn))):
                if c[k] is not None and c[k] >= n:
                    raise ValueError("index")
    if not np.isfinite(np.array(v, np.float32)).all():
        raise ValueError("nan")
    names: list[bytes] = []
    order = []
    if seen["usemtl"]:
        if any(f[1] is None for f in faces):
            order.append(b"default")
        for raw in data.split(b"\n"):
            words = raw.split(b"#", 1)[0].split()
            if words and words[0] == b"usemtl":
                order.append(raw.split(b"#", 1)[0].strip()[6:].strip())
        for name in order:
            if name not in names:
                names.append(name)
    return {
        "positions": np.array(v, np.float32).reshape(-1, 3),
        "sizes": [len(c) for c, _, _ in faces],
        "corners": [c[0] for f in faces for c in f[0]],
        "vt": [c[1] for f in faces for c in f[0]],
        "vn": [c[2] for f in faces for c in f[0]],
        "n_vt": len(vt), "n_vn": len(vn),
        "uv": np.array(vt, np.float32).reshape(-1, 3),
        "materials": [n.decode() for n in names] if seen["usemtl"] else None,
        "material_ids": [names.index(b"default" if m is None else m) for _, m, _ in faces] if seen["usemtl"] else None,
        "smoothing": [0 if s is None else s for _, _, s in faces] if seen["s"] else None,
        "colors": col,
    }


FUZZ_BASE = (b"# fuzz\nv 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 -0.5\nvt 0 0\nvt 1 0 0.5\nvt 1\n"
             b"vn 0 0 1\nvn 0 1 0\nusemtl a\ns 2\nf 1/1/1 2/2/1 3/3/2\nf 1//1 3//2 4//1\ng x\n"
             b"usemtl b\ns off\nf 1 2 3 4\nf -4/-3 -3/-2 -1/-1\nf 1/1/ 2/2/ 3// 4\nusemtl a\nf 4 3 \\\n 2\n")


def mutated(rng: np.random.Generator, data: bytes) -> bytes:
    alphabet = b" \t\n/\\#-+.0123456789fvtnsoe\r"
    b = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(0, len(b)))
        op = rng.random()
        if op < 0.45:
            b[i] = alphabet[int(rng.integers(0, len(alphabet)))]
        elif op < 0.8:
            b[i:i] = bytes([alphabet[int(rng.integers(0, len(alphabet)))]])
        else:
            del b[i]
    return bytes(b)


def test_fuzzed_files_read_as_the_plain_reader_reads_them(tmp_path: Path) -> None:
    rng = np.random.default_rng(2024)
    agreed = refused = 0
    for case in range(400):
        data = FUZZ_BASE if case == 0 else mutated(rng, FUZZ_BASE)
        path = write(tmp_path, data, "fuzz.obj")
        try:
            want = reference_obj(data)
        except ValueError:
            want = None
        try:
            m = read_obj(path, notes=Notes(strict=True))     # the plain reader refuses what gets repaired
        except MeshError:
            assert want is None, (data, "read_obj refused a file the plain reader reads")
            refused += 1
            continue
        assert want is not None, (data, "read_obj read a file the plain reader refuses")
        assert np.array_equal(m.positions, want["positions"]), data
        assert m.face_sizes.tolist() == want["sizes"], data
        assert m.corners.tolist() == want["corners"], data
        if all(t is None for t in want["vt"]):
            assert not [c for c in m.channels if c.kind == "uv"], data
        else:
            uv = m.channels[0]
            expected = [want["n_vt"] if t is None else t for t in want["vt"]]
            assert uv.corners.tolist() == expected, data
            assert np.array_equal(uv.values[:want["n_vt"]], want["uv"]), data
        if all(n is None for n in want["vn"]):
            assert m.normal_corners is None, data
        else:
            got = m.normal_corners.tolist()
            assert [g for g, n in zip(got, want["vn"]) if n is not None] == [n for n in want["vn"] if n is not None], data
            assert all(g >= want["n_vn"] for g, n in zip(got, want["vn"]) if n is None), data
        assert m.material_names == (want["materials"] or []), data
        assert (None if m.material_ids is None else m.material_ids.tolist()) == want["material_ids"], data
        assert (None if m.smoothing_groups is None else m.smoothing_groups.tolist()) == want["smoothing"], data
        has_colour = any(c is not None for c in want["colors"])
        assert any(c.kind == "color" for c in m.channels) == has_colour, data
        agreed += 1
    assert agreed > 50 and refused > 50, (agreed, refused)
