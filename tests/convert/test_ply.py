"""PLY reader: ascii and both binary byte orders built inline (every property kind, unknown
elements and properties in the way, uniform and mixed face sizes), errors with their header line,
file line or record, files written by trimesh and the corpus tri.ply."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers.ply import load_ply, read_ply, read_ply_header

from ..conftest import CORPUS

VRMESH = CORPUS / "vrmesh"
F32 = np.float32
_CODE = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
         "float": "f4", "double": "f8", "int32": "i4", "uint8": "u1", "float32": "f4"}


def ply(fmt: str, elements: list[tuple[str, list[tuple], list[list]]], extra_header: str = "") -> bytes:
    """A PLY file. ``elements``: (name, properties, records); a property is (type, name) or
    ("list", count type, item type, name); a record lists its values, lists as Python lists."""
    head = [f"ply", f"format {fmt} 1.0", "comment made by test_ply", "obj_info tests"]
    if extra_header:
        head.append(extra_header)
    for name, props, records in elements:
        head.append(f"element {name} {len(records)}")
        for p in props:
            head.append("property " + " ".join(p))
    head.append("end_header")
    out = bytearray(("\n".join(head) + "\n").encode())
    order = "<" if fmt == "binary_little_endian" else ">"
    for _, props, records in elements:
        for rec in records:
            if fmt == "ascii":
                words = []
                for p, value in zip(props, rec):
                    words += [str(len(value))] + [str(v) for v in value] if p[0] == "list" else [str(value)]
                out += (" ".join(words) + "\n").encode()
                continue
            for p, value in zip(props, rec):
                if p[0] == "list":
                    out += np.array([len(value)], order + _CODE[p[1]]).tobytes()
                    out += np.array(value, order + _CODE[p[2]]).tobytes()
                else:
                    out += np.array([value], order + _CODE[p[0]]).tobytes()
    return bytes(out)


FORMATS = ["ascii", "binary_little_endian", "binary_big_endian"]
XYZ = [("float", "x"), ("float", "y"), ("float", "z")]
SQUARE = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, -1.25]]
FACES = [[[0, 1, 2, 3]], [[1, 4, 2]]]
VERTEX_INDICES = [("list", "uchar", "int", "vertex_indices")]


def write(tmp_path: Path, data: bytes, name: str = "m.ply") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("fmt", FORMATS)
def test_positions_and_polygons(tmp_path: Path, fmt: str) -> None:
    data = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, FACES)])
    f = load_ply(write(tmp_path, data))
    m = f.mesh
    assert m.positions.dtype == F32 and m.positions.tolist() == SQUARE
    assert m.face_sizes.tolist() == [4, 3] and m.face_sizes.dtype == np.int32
    assert m.corners.tolist() == [0, 1, 2, 3, 1, 4, 2] and m.corners.dtype == np.int32
    assert m.normals is None and m.channels == [] and m.material_ids is None
    assert m.name == "m"
    assert f.header.format == fmt and f.header.comments == ["made by test_ply"]
    assert f.header.obj_info == ["tests"] and [e.name for e in f.header.elements] == ["vertex", "face"]
    assert f.notes == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_colours_normals_uvs_and_other_properties(tmp_path: Path, fmt: str) -> None:
    props = [("double", "x"), ("double", "y"), ("double", "z"), ("float", "nx"), ("float", "ny"),
             ("float", "nz"), ("uchar", "red"), ("uchar", "green"), ("uchar", "blue"),
             ("uchar", "alpha"), ("float", "s"), ("float", "t"), ("int", "flags")]
    verts = [[0, 0, 0, 0, 0, 1, 255, 0, 51, 255, 0.25, 0.5, 7],
             [1, 0, 0, 0, 1, 0, 0, 255, 0, 255, 0.75, 0.5, 7],
             [1, 1, 0, 1, 0, 0, 0, 0, 255, 128, 1, 1, 7]]
    faces = [[[0, 1, 2], 3.5]]
    data = ply(fmt, [("vertex", props, verts),
                     ("face", [("list", "uchar", "uint", "vertex_index"), ("float", "quality")], faces)])
    notes = Notes()
    m = read_ply(write(tmp_path, data), notes=notes)
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    assert m.normals.tolist() == [[0, 0, 1], [0, 1, 0], [1, 0, 0]]
    assert m.normal_corners.tolist() == [0, 1, 2]
    uv, col = m.channels
    assert (uv.name, uv.kind) == ("uv", "uv") and uv.values.tolist() == [[0.25, 0.5, 0], [0.75, 0.5, 0], [1, 1, 0]]
    assert uv.corners.tolist() == [0, 1, 2]
    assert (col.name, col.kind) == ("color", "color")
    np.testing.assert_allclose(col.values, [[1, 0, 0.2], [0, 1, 0], [0, 0, 1]], atol=1e-7)
    assert col.corners.tolist() == [0, 1, 2]
    assert notes.messages == ["skipped vertex properties: flags", "skipped face properties: quality"]
    lines = data.split(b"\n")                       # each note at its property's header line
    assert [(d.code, lines[d.loc.line - 1]) for d in notes] == [("VRC02", b"property int flags"),
                                                                ("VRC02", b"property float quality")]


@pytest.mark.parametrize("names", [("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t")])
def test_uv_property_names(tmp_path: Path, names: tuple[str, str]) -> None:
    props = XYZ + [("float", names[0]), ("float", names[1])]
    data = ply("ascii", [("vertex", props, [[0, 0, 0, 0.5, 0.25], [1, 0, 0, 1, 0], [0, 1, 0, 0, 1]]),
                         ("face", VERTEX_INDICES, [[[0, 1, 2]]])])
    (uv,) = read_ply(write(tmp_path, data)).channels
    assert uv.values.tolist() == [[0.5, 0.25, 0], [1, 0, 0], [0, 1, 0]]


@pytest.mark.parametrize("fmt", FORMATS)
def test_diffuse_float_and_ushort_colours(tmp_path: Path, fmt: str) -> None:
    tri = [[[0, 1, 2]]]
    floats = XYZ + [("float", "diffuse_red"), ("float", "diffuse_green"), ("float", "diffuse_blue")]
    data = ply(fmt, [("vertex", floats, [[0, 0, 0, 0.5, 0.25, 2], [1, 0, 0, 0, 0, 0], [0, 1, 0, 1, 1, 1]]),
                     ("face", VERTEX_INDICES, tri)])
    assert read_ply(write(tmp_path, data)).channels[0].values.tolist() == [[0.5, 0.25, 2], [0, 0, 0], [1, 1, 1]]
    shorts = XYZ + [("ushort", "red"), ("ushort", "green"), ("ushort", "blue")]
    data = ply(fmt, [("vertex", shorts, [[0, 0, 0, 65535, 0, 0], [1, 0, 0, 0, 65535, 0], [0, 1, 0, 0, 0, 65535]]),
                     ("face", VERTEX_INDICES, tri)])
    assert read_ply(write(tmp_path, data)).channels[0].values.tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


@pytest.mark.parametrize("fmt", FORMATS)
def test_face_texcoords_and_face_colours(tmp_path: Path, fmt: str) -> None:
    props = [("list", "uchar", "int", "vertex_indices"), ("list", "uchar", "float", "texcoord"),
             ("uchar", "red"), ("uchar", "green"), ("uchar", "blue")]
    faces = [[[0, 1, 2, 3], [0, 0, 1, 0, 1, 1, 0, 1], 255, 0, 0], [[1, 4, 2], [0.5, 0.5, 1, 0.5, 1, 1], 0, 0, 255]]
    data = ply(fmt, [("vertex", XYZ, SQUARE), ("face", props, faces)])
    m = read_ply(write(tmp_path, data))
    uv, col = m.channels
    assert uv.name == "uv"
    assert uv.values.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 0], [1, 0.5, 0], [1, 1, 0]]
    assert uv.corners.tolist() == list(range(7))
    assert col.values.tolist() == [[1, 0, 0], [0, 0, 1]] and col.corners.tolist() == [0, 0, 0, 0, 1, 1, 1]


def test_face_texcoords_beside_vertex_uvs(tmp_path: Path) -> None:
    props = [("list", "uchar", "int", "vertex_indices"), ("list", "uchar", "float", "texcoord")]
    verts = [[0, 0, 0, 0, 0], [1, 0, 0, 1, 0], [0, 1, 0, 0, 1]]
    data = ply("ascii", [("vertex", XYZ + [("float", "u"), ("float", "v")], verts),
                         ("face", props, [[[0, 1, 2], [0.5, 0.5, 0.25, 0.25, 0, 0]]])])
    a, b = read_ply(write(tmp_path, data)).channels
    assert (a.name, b.name) == ("uv", "texcoord")
    assert b.values[:, :2].tolist() == [[0.5, 0.5], [0.25, 0.25], [0, 0]]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("count_type", ["uchar", "int", "ushort"])
def test_mixed_face_sizes_with_unknown_elements_in_the_way(tmp_path: Path, fmt: str, count_type: str) -> None:
    rng = np.random.default_rng(len(fmt) + len(count_type))
    n_faces = 700                                 # random sizes 3..6: no long runs, pointer jumping
    sizes = rng.integers(3, 7, n_faces)
    sizes[:300] = 3                               # ... after one long run of triangles
    faces = [[int(k % 11), [int(x) for x in rng.integers(0, 5, s)], float(k) / 4] for k, s in enumerate(sizes)]
    face_props = [("uchar", "flags"), ("list", count_type, "int", "vertex_indices"), ("float", "quality")]
    edges = [[[1, 2, 3], 9], [[4], 8]]
    data = ply(fmt, [("vertex", XYZ, SQUARE),
                     ("edge", [("list", "uchar", "int", "path"), ("short", "w")], edges),
                     ("material", [("float", "shine")], [[0.5], [0.25]]),
                     ("face", face_props, faces),
                     ("tail", [("int", "x")], [[1]])])
    notes = Notes()
    m = read_ply(write(tmp_path, data), notes=notes)
    assert m.face_sizes.tolist() == sizes.tolist()
    assert m.corners.tolist() == [i for f in faces for i in f[1]]
    assert m.positions.tolist() == SQUARE
    assert "skipped elements: edge, material, tail" in notes.messages
    assert "skipped face properties: flags, quality" in notes.messages


@pytest.mark.parametrize("fmt", FORMATS[1:])
def test_two_runs_of_same_size_faces(tmp_path: Path, fmt: str) -> None:
    faces = [[[0, 1, 2]]] * 400 + [[[0, 1, 2, 3]]] * 500 + [[[1, 4, 2]]]
    data = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, faces)])
    m = read_ply(write(tmp_path, data))
    assert m.face_sizes.tolist() == [3] * 400 + [4] * 500 + [3]
    assert m.corners[-7:].tolist() == [0, 1, 2, 3, 1, 4, 2]


def test_ascii_details(tmp_path: Path) -> None:
    text = ("ply\r\nformat ascii 1.0\r\ncomment TextureFile wood.png\r\nelement vertex 3\r\n"
            "property float x\r\nproperty float y\r\nproperty float z\r\nelement face 1\r\n"
            "property list uchar int vertex_indices\r\nend_header\r\n"
            "0 0 0\r\n\r\n  1e0\t0 0  \r\n0 1.5 -0\r\n3 0 1 2")   # blank line, tabs, no final newline
    f = load_ply(write(tmp_path, text.encode()))
    assert f.mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1.5, 0]]
    assert f.mesh.corners.tolist() == [0, 1, 2]
    assert f.header.texture_files == ["wood.png"]
    assert read_ply_header(tmp_path / "m.ply").elements[1].properties[0].count_type == "u1"


def test_files_written_by_trimesh(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    rng = np.random.default_rng(3)
    verts = rng.random((40, 3))
    faces = rng.integers(0, 40, (60, 3))
    colors = rng.integers(0, 256, (40, 4), dtype=np.uint8)
    tm = trimesh.Trimesh(verts, faces, vertex_colors=colors, process=False)
    for encoding in ("ascii", "binary"):
        path = tmp_path / f"x_{encoding}.ply"
        path.write_bytes(trimesh.exchange.ply.export_ply(tm, encoding=encoding))
        m = read_ply(path)
        if encoding == "binary":
            np.testing.assert_array_equal(m.positions, verts.astype(F32))
        else:                                     # trimesh writes 8 decimals
            np.testing.assert_allclose(m.positions, verts, atol=1e-8)
        assert np.array_equal(m.corners.reshape(-1, 3), faces) and (m.face_sizes == 3).all()
        np.testing.assert_allclose(m.channels[0].values, colors[:, :3] / 255.0, atol=1e-7)
        back = trimesh.load(path, process=False, force="mesh")
        np.testing.assert_array_equal(m.positions, back.vertices.astype(F32))
        assert np.array_equal(m.corners.reshape(-1, 3), back.faces)


def test_trimesh_export_with_export_method(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(1, 2, 3))
    for name, kw in (("b.ply", {}), ("a.ply", {"encoding": "ascii"})):
        box.export(tmp_path / name, **kw)
        m = read_ply(tmp_path / name)
        np.testing.assert_array_equal(m.positions, box.vertices.astype(F32))
        assert np.array_equal(m.corners.reshape(-1, 3), box.faces)


@pytest.mark.skipif(not VRMESH.is_dir(), reason="../shared/corpus/vrmesh is absent")
def test_corpus_tri() -> None:
    m = read_ply(VRMESH / "tri.ply")
    assert m.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    assert m.face_sizes.tolist() == [3, 3] and m.corners.tolist() == [0, 1, 2, 0, 2, 3]
    (col,) = m.channels
    assert col.kind == "color" and col.values.tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]


# ---- errors ------------------------------------------------------------------------------------

def error_of(tmp_path: Path, data: bytes) -> MeshError:
    with pytest.raises(MeshError) as exc:
        read_ply(write(tmp_path, data), notes=Notes(strict=True))   # dirty data too: --strict refuses it
    return exc.value


HEAD = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"


@pytest.mark.parametrize("header, line, words", [
    ("plx\n", 1, ["not a PLY"]),
    ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", None, ["end_header"]),
    ("ply\nformat text 1.0\nend_header\n", 2, ["bad format"]),
    ("ply\nelement vertex 3\nend_header\n", None, ["no format"]),
    (HEAD + "property quad w\nend_header\n", 7, ["bad property", "property <type> <name>"]),
    (HEAD + "property list float int vertex_indices\nend_header\n", 7, ["count type"]),
    (HEAD + "property list uchar int8x vertex_indices\nend_header\n", 7, ["unknown type"]),
    (HEAD + "element face many\nend_header\n", 7, ["bad element"]),
    ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", 3, ["before any element"]),
    (HEAD + "frobnicate\nend_header\n", 7, ["unknown header line"]),
    (HEAD.replace("property float z\n", "") + "element face 0\nend_header\n0 0\n0 0\n0 0\n", 3, ["x, y, z"]),
])
def test_header_errors(tmp_path: Path, header: str, line: int | None, words: list[str]) -> None:
    err = error_of(tmp_path, header.encode())
    assert err.line == line, str(err)
    for w in words:
        assert w in err.message, str(err)


FACE = "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
VERTS = "0 0 0\n1 0 0\n0 1 0\n"


@pytest.mark.parametrize("body, line, words", [
    (VERTS + "3 0 1 2\n3 0 1 3\n", None, ["face 1", "vertex 3", "3 vertices"]),
    (VERTS + "3 0 1 2\n3 0 -1 2\n", None, ["vertex -1"]),
    ("0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", 11, ["record 1", "expected numbers"]),
    (VERTS + "3 0 1 2\n3 0 1 2.5\n", 14, ["record 1", "must be an integer"]),
    ("0 0 0\n1 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", 11, ["'z' is missing"]),
    ("0 0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", 10, ["4 values", "expected 3"]),
    (VERTS + "3 0 1 2\n4 0 1 2\n", 14, ["has 4 values"]),
    (VERTS + "3 0 1 2\n3 0 1 2 2\n", 14, ["5 values", "expected 4"]),
    (VERTS + "3 0 1 2\n2 0 1\n", None, ["face 1 has 2 corners"]),
    (VERTS + "3 0 1 2\n", 13, ["ends inside element 'face'", "1 of 2"]),
])
def test_ascii_data_errors(tmp_path: Path, body: str, line: int | None, words: list[str]) -> None:
    err = error_of(tmp_path, (HEAD + FACE + body).encode())
    assert err.line == line, str(err)
    for w in words:
        assert w in err.message, str(err)


@pytest.mark.parametrize("fmt", FORMATS[1:])
def test_binary_errors(tmp_path: Path, fmt: str) -> None:
    good = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, FACES * 300)])
    err = error_of(tmp_path, good[:-3])
    assert "ends inside element 'face'" in err.message and "599 of 600" in err.message
    short_vertices = ply(fmt, [("vertex", XYZ, SQUARE)])[:-5]
    assert "ends inside element 'vertex' (record 4 of 5)" in error_of(tmp_path, short_vertices).message
    mixed = [[[0, 1, 2]], [[0, 1, 2, 3]]] * 200
    err = error_of(tmp_path, ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, mixed)])[:-1])
    assert "ends inside element 'face' (record 399 of 400)" in err.message
    neg = ply(fmt, [("vertex", XYZ, SQUARE), ("face", [("list", "int", "int", "vertex_indices")], FACES)])
    at = neg.index(b"end_header\n") + 11 + 5 * 12 + 4 * 4 + 4
    bad = neg[:at] + np.array([-1], ("<" if "little" in fmt else ">") + "i4").tobytes() + neg[at + 4:]
    assert "negative list count -1" in error_of(tmp_path, bad).message
    out = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, [[[0, 1, 2]], [[0, 9, 2]]])])
    assert "face 1 refers to vertex 9, but there are 5 vertices" in error_of(tmp_path, out).message


def test_no_faces_is_an_error(tmp_path: Path) -> None:
    assert "no faces" in error_of(tmp_path, ply("ascii", [("vertex", XYZ, SQUARE)])).message
    with pytest.raises(MeshError, match="cannot read"):
        read_ply(tmp_path / "nope.ply")


@pytest.mark.parametrize("fmt", FORMATS[1:])
def test_long_runs_read_window_by_window(tmp_path: Path, fmt: str) -> None:
    sizes = [3] * 9000 + [4] * 5000 + [3] * 300 + [5] * 6000
    faces = [[[k % 5, (k + 1) % 5, (k + 2) % 5, (k + 3) % 5, (k + 4) % 5][:s]] for k, s in enumerate(sizes)]
    data = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, faces)])
    m = read_ply(write(tmp_path, data))
    assert m.face_sizes.tolist() == sizes
    assert m.corners.tolist() == [i for f in faces for i in f[0]]


@pytest.mark.parametrize("fmt", FORMATS[1:])
def test_mixed_sizes_with_records_missing_at_the_end(tmp_path: Path, fmt: str) -> None:
    mixed = [[[0, 1, 2]], [[0, 1, 2, 3]]] * 200
    data = ply(fmt, [("vertex", XYZ, SQUARE), ("face", VERTEX_INDICES, mixed)])
    data = data.replace(b"element face 400", b"element face 402")   # two records never written
    err = error_of(tmp_path, data)
    assert "ends inside element 'face' (record 400 of 402)" in err.message
