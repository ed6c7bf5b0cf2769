"""Houdini .geo / .bgeo reader: documents built here following the published layout (key/value
lists, Polygon_run / Poly / run primitives, tuples / arrays / rawpagedata storage, string
attributes), their binary JSON encoding made by an encoder written here (both byte orders, token
tables, uniform arrays, long length prefixes), gzip and Blosc (.sc) wrappers, the classic
PGEOMETRY format, winding, attribute mapping, notes and errors."""

from __future__ import annotations

import gzip
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers import houdini_json as HJ
from vrtools.convert.readers.houdini import decode_binary_json, is_houdini_path, load_houdini, read_houdini

# a unit cube as Houdini writes it: 8 points, 6 quads, each listed CLOCKWISE seen from outside
CUBE_P = [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]]
_CCW = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]]
CUBE_FACES = [[f[0]] + f[1:][::-1] for f in _CCW]          # outward-clockwise, as in Houdini


# --------------------------------------------------------------------------------------------
# building documents

def attr(name: str, values: Any, *, storage: str = "fpreal32", form: str = "tuples",
         strings: list[str] | None = None, pagesize: int = 4, packing: list[int] | None = None,
         const: list[list[bool]] | None = None) -> list:
    """One [definition, values] attribute entry. ``values`` is (count, size) numbers, or the
    string indices of a string attribute (``strings`` set)."""
    arr = np.asarray(values, np.float64 if strings is None else np.int64)
    if arr.ndim == 1:
        arr = arr[:, None]
    size = arr.shape[1]
    if form == "tuples":
        data = ["tuples", arr.tolist()]
    elif form == "arrays":
        data = ["arrays", arr.T.tolist()]
    else:
        packing = packing or [size]
        data = ["pagesize", pagesize, "packing", packing, "rawpagedata", page(arr, pagesize, packing, const)]
        if const is not None:
            data = ["constantpageflags", const] + data
    store = ["size", size, "storage", "int32" if strings is not None else storage] + data
    if strings is not None:
        return [["scope", "public", "type", "string", "name", name],
                ["size", size, "storage", "int32", "strings", strings, "indices", store]]
    return [["scope", "public", "type", "numeric", "name", name, "options", {}],
            ["size", size, "storage", storage, "defaults", ["size", 1, "storage", "fpreal64", "values", [0]],
             "values", store]]


def page(arr: np.ndarray, pagesize: int, packing: list[int], const: list[list[bool]] | None) -> list:
    """Paged storage written the forward way: per page, per sub-vector, the element values (or the
    first one only when that page is flagged constant for the sub-vector)."""
    out: list = []
    for p, lo in enumerate(range(0, arr.shape[0], pagesize)):
        rows = arr[lo:lo + pagesize]
        col = 0
        for k, w in enumerate(packing):
            sub = rows[:, col:col + w]
            if const is not None and const[k] and const[k][p]:
                assert (sub == sub[0]).all()
                out += sub[0].tolist()
            else:
                out += sub.reshape(-1).tolist()
            col += w
    return out


def doc(points: list, prims: list, pointref: list[int], *, point: list | None = None,
        vertex: list | None = None, prim: list | None = None, detail: list | None = None,
        primcount: int | None = None) -> list:
    count = primcount if primcount is not None else _prim_count(prims)
    attributes = ["pointattributes", [attr("P", points)] + (point or [])]
    if vertex:
        attributes += ["vertexattributes", vertex]
    if prim:
        attributes += ["primitiveattributes", prim]
    if detail:
        attributes += ["globalattributes", detail]
    return ["fileversion", "20.5.278", "hasindex", False, "pointcount", len(points),
            "vertexcount", len(pointref), "primitivecount", count,
            "info", {"software": "test", "bounds": [0, 1, 0, 1, 0, 1]},
            "topology", ["pointref", ["indices", pointref]],
            "attributes", attributes, "primitives", prims]


def _prim_count(prims: list) -> int:
    n = 0
    for head, body in prims:
        h = dict(zip(head[0::2], head[1::2]))
        if h["type"].endswith("_run"):
            b = dict(zip(body[0::2], body[1::2]))
            n += b.get("nprimitives", b.get("n_p"))
        elif h["type"] == "run":
            n += len(body)
        else:
            n += 1
    return n


def poly_run(sizes: list[int], start: int = 0, rle: bool = True, short: bool = False) -> list:
    keys = ("s_v", "n_p", "r_v", "n_v") if short else ("startvertex", "nprimitives", "nvertices_rle", "nvertices")
    if rle:
        pairs: list[int] = []
        for s in sizes:
            if pairs and pairs[-2] == s:
                pairs[-1] += 1
            else:
                pairs += [s, 1]
        return [["type", "Polygon_run"], [keys[0], start, keys[1], len(sizes), keys[2], pairs]]
    return [["type", "Polygon_run"], [keys[0], start, keys[1], len(sizes), keys[3], sizes]]


def cube_doc(**kw: Any) -> list:
    return doc(CUBE_P, [poly_run([4] * 6)], [i for f in CUBE_FACES for i in f], **kw)


# --------------------------------------------------------------------------------------------
# binary JSON encoder (the forward direction of SideFX's encoding, written for the tests)

class BJson:
    def __init__(self, order: str = "<", tokens: bool = True, uniform: bool = True) -> None:
        self.order, self.tokens, self.uniform = order, tokens, uniform
        self.table: dict[str, int] = {}
        self.out = bytearray(b"\x7f" + (b"NSJb" if order == "<" else b"bJSN"))

    def length(self, n: int) -> bytes:
        if n < 0xF1:
            return bytes([n])
        if n < 1 << 16:
            return b"\xf2" + struct.pack(self.order + "H", n)
        return b"\xf4" + struct.pack(self.order + "I", n)

    def string(self, s: str) -> None:
        raw = s.encode()
        if self.tokens:
            if s not in self.table:
                self.table[s] = len(self.table)
                self.out += b"\x2b" + self.length(self.table[s]) + self.length(len(raw)) + raw
            self.out += b"\x26" + self.length(self.table[s])
        else:
            self.out += b"\x27" + self.length(len(raw)) + raw

    def value(self, v: Any) -> None:
        o = self.order
        if isinstance(v, bool):
            self.out += b"\x31" if v else b"\x30"
        elif isinstance(v, (int, np.integer)):
            v = int(v)
            if -128 <= v < 128:
                self.out += b"\x11" + struct.pack(o + "b", v)
            elif -(1 << 31) <= v < 1 << 31:
                self.out += b"\x13" + struct.pack(o + "i", v)
            else:
                self.out += b"\x14" + struct.pack(o + "q", v)
        elif isinstance(v, (float, np.floating)):
            self.out += b"\x1a" + struct.pack(o + "d", float(v))
        elif isinstance(v, str):
            self.string(v)
        elif isinstance(v, dict):
            self.out += b"\x7b"
            for k, x in v.items():
                self.string(k)
                self.value(x)
            self.out += b"\x7d"
        elif isinstance(v, (list, tuple)):
            if self.uniform and v and all(isinstance(x, bool) for x in v):
                words = np.zeros((len(v) + 31) // 32, np.uint32)
                for i, x in enumerate(v):
                    words[i // 32] |= np.uint32(int(x) << (i % 32))
                self.out += b"\x40\x10" + self.length(len(v)) + words.astype(o + "u4").tobytes()
            elif self.uniform and v and all(isinstance(x, int) and not isinstance(x, bool) for x in v):
                arr = np.asarray(v)
                code, tag = ("i2", b"\x12") if np.abs(arr).max() < 30000 else ("i4", b"\x13")
                self.out += b"\x40" + tag + self.length(len(v)) + arr.astype(o + code).tobytes()
            elif self.uniform and v and all(isinstance(x, float) for x in v):
                self.out += b"\x40\x19" + self.length(len(v)) + np.asarray(v).astype(o + "f4").tobytes()
            elif self.uniform and len(v) > 1 and all(isinstance(x, str) for x in v) and not self.tokens:
                self.out += b"\x40\x27" + self.length(len(v))
                for s in v:
                    self.out += self.length(len(s.encode())) + s.encode()
            else:
                self.out += b"\x5b"
                for x in v:
                    self.value(x)
                self.out += b"\x5d"
        elif v is None:
            self.out += b"\x00"
        else:
            raise TypeError(type(v))


def bjson(obj: Any, **kw: Any) -> bytes:
    enc = BJson(**kw)
    enc.value(_floats(obj))
    return bytes(enc.out)


def _floats(obj: Any) -> Any:
    """Attribute tuples are written as real32 (ints in number lists made floats where a
    list mixes them), as Houdini does."""
    if isinstance(obj, list):
        if obj and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in obj) \
                and any(isinstance(x, float) for x in obj):
            return [float(x) for x in obj]
        return [_floats(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _floats(x) for k, x in obj.items()}
    return obj


def write(tmp_path: Path, name: str, document: list | bytes) -> Path:
    path = tmp_path / name
    data = document if isinstance(document, bytes) else json.dumps(document).encode()
    if name.endswith("gz"):
        data = gzip.compress(data)
    path.write_bytes(data)
    return path


def right_hand_normals(mesh) -> np.ndarray:
    """Newell normal of every polygon (right-hand rule, so CCW faces point to the viewer)."""
    out = []
    at = 0
    for n in mesh.face_sizes:
        p = mesh.positions[mesh.corners[at:at + n]].astype(np.float64)
        q = np.roll(p, -1, axis=0)
        out.append(np.cross(p, q).sum(axis=0))
        at += n
    return np.asarray(out)


# --------------------------------------------------------------------------------------------
# the JSON document

def test_cube_polygon_run_flipped_to_counter_clockwise(tmp_path: Path) -> None:
    f = load_houdini(write(tmp_path, "cube.geo", cube_doc()))
    m = f.mesh
    assert f.format == "json" and f.fileversion == "20.5.278" and f.info["software"] == "test"
    assert m.up_axis == "Y" and m.name == "cube" and m.meters_per_unit is None
    np.testing.assert_array_equal(m.positions, np.asarray(CUBE_P, np.float32))
    np.testing.assert_array_equal(m.face_sizes, [4] * 6)
    # every face keeps its first corner and reverses the rest: exactly the CCW list
    np.testing.assert_array_equal(m.corners, np.asarray(_CCW).reshape(-1))
    n = right_hand_normals(m)
    centroids = np.asarray([np.mean(np.asarray(CUBE_P)[f], axis=0) for f in _CCW])
    assert (np.einsum("ij,ij->i", n, centroids) > 0).all()      # all outward


def test_mixed_sizes_nvertices_short_keys_and_degenerate_polygons(tmp_path: Path) -> None:
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]]
    refs = [0, 1, 2] + [1, 4] + [0, 1, 2, 3] + [4]
    notes = Notes()
    d = doc(pts, [poly_run([3, 2, 4, 1], rle=False, short=True)], refs)
    m = read_houdini(write(tmp_path, "m.geo", d), notes=notes)
    np.testing.assert_array_equal(m.face_sizes, [3, 4])
    np.testing.assert_array_equal(m.corners, [0, 2, 1, 0, 3, 2, 1])
    assert any("2 polygon(s) with fewer than 3 vertices: dropped" in n for n in notes.messages)
    assert notes.repairs == 1
    d2 = doc(pts, [poly_run([3]), poly_run([2, 4], start=3), poly_run([1], start=9)], refs)
    m2 = read_houdini(write(tmp_path, "m2.geo", d2))
    np.testing.assert_array_equal(m2.corners, m.corners)


def test_poly_and_run_primitives_and_skipped_types(tmp_path: Path) -> None:
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [3, 3, 3]]
    refs = [0, 1, 2, 0, 2, 3, 1, 2, 3, 0, 4, 4]
    prims = [
        [["type", "Poly"], ["vertex", [0, 1, 2], "closed", True]],
        [["type", "run", "runtype", "Poly", "varyingfields", ["vertex"], "uniformfields", {"closed": True}],
         [[[3, 4, 5]], [[6, 7, 8]]]],
        [["type", "Poly"], ["vertex", [9, 10], "closed", False]],
        [["type", "PolygonCurve_run"], ["startvertex", 9, "nprimitives", 1, "nvertices", [2]]],
        [["type", "Sphere"], ["vertex", 11, "transform", [1, 0, 0, 0, 1, 0, 0, 0, 1]]],
        [["type", "PackedGeometry_run"], ["startvertex", 11, "nprimitives", 2]],
    ]
    notes = Notes()
    mat = attr("shop_materialpath", [0, 1, 1, 0, 0, 1, 0, 0], strings=["/mat/a", "/mat/b"])
    m = read_houdini(write(tmp_path, "p.geo", doc(pts, prims, refs, prim=[mat])), notes=notes)
    np.testing.assert_array_equal(m.face_sizes, [3, 3, 3])
    np.testing.assert_array_equal(m.corners, [0, 2, 1, 0, 3, 2, 1, 3, 2])
    np.testing.assert_array_equal(m.material_ids, [0, 1, 1])
    assert m.material_names == ["/mat/a", "/mat/b"]
    text = " | ".join(notes.messages)
    assert "skipped 2 open polygon primitive(s)" in text
    assert "skipped 1 Sphere primitive(s)" in text and "skipped 2 PackedGeometry primitive(s)" in text


def test_attributes_uv_normals_colours_velocities(tmp_path: Path) -> None:
    uv_vertex = np.stack([np.arange(24) / 24.0, np.arange(24) % 4 / 4.0], axis=1)   # per vertex, size 2
    uv2_point = np.asarray(CUBE_P, float)[:, :2] * 0.5 + 0.5
    n_point = np.asarray(CUBE_P, float) / np.sqrt(3)
    cd_prim = np.eye(3)[[0, 1, 2, 0, 1, 2]] * 0.5
    vel = np.tile([[24.0, 0, -48.0]], (8, 1))
    notes = Notes()
    d = cube_doc(point=[attr("N", n_point), attr("uv2", uv2_point, form="arrays"), attr("v", vel),
                        attr("pscale", np.ones(8))],
                 vertex=[attr("uv", uv_vertex)], prim=[attr("Cd", cd_prim)])
    m = read_houdini(write(tmp_path, "a.geo", d), fps=24, notes=notes)
    # the corner order after the flip, as vertex numbers
    vtx = np.asarray([[4 * k + j for j in (0, 3, 2, 1)] for k in range(6)]).reshape(-1)
    assert [c.name for c in m.channels] == ["uv", "uv2", "color"]
    uv, uv2, cd = m.channels
    np.testing.assert_array_equal(uv.corners, vtx)                       # per-corner topology kept
    np.testing.assert_allclose(uv.values[uv.corners, :2], uv_vertex[vtx], atol=1e-7)
    assert (uv.values[:, 2] == 0).all() and uv.kind == "uv"
    np.testing.assert_array_equal(uv2.corners, m.corners)                # point attribute: per point
    np.testing.assert_allclose(uv2.values[:, :2], uv2_point, atol=1e-7)
    np.testing.assert_array_equal(m.normal_corners, m.corners)
    np.testing.assert_allclose(m.normals, n_point, atol=1e-7)
    assert cd.kind == "color"
    np.testing.assert_allclose(cd.values[cd.corners], np.repeat(cd_prim, 4, axis=0), atol=1e-7)
    np.testing.assert_allclose(m.velocities, vel / 24.0, atol=1e-7)
    assert any("velocities" in n and "24 fps" in n for n in notes.messages)
    assert any("skipped attributes: point pscale" in n for n in notes.messages)


def test_vertex_normals_and_point_colours(tmp_path: Path) -> None:
    nv = np.repeat(np.eye(3)[[2, 2, 1, 1, 0, 0]] * [[-1], [1], [-1], [1], [1], [-1]], 4, axis=0)
    cd = np.linspace(0, 1, 24).reshape(8, 3)
    m = read_houdini(write(tmp_path, "n.geo", cube_doc(vertex=[attr("N", nv)], point=[attr("Cd", cd)])))
    vtx = np.asarray([[4 * k + j for j in (0, 3, 2, 1)] for k in range(6)]).reshape(-1)
    np.testing.assert_array_equal(m.normal_corners, vtx)
    np.testing.assert_allclose(m.normals[m.normal_corners], nv[vtx], atol=1e-7)
    # the stored vertex normals agree with the flipped winding
    face_n = right_hand_normals(m)
    assert (np.einsum("ij,ij->i", face_n, nv[vtx][::4]) > 0).all()
    np.testing.assert_array_equal(m.channels[0].corners, m.corners)
    np.testing.assert_allclose(m.channels[0].values, cd, atol=1e-7)


def test_rawpagedata_pages_packing_and_constant_pages(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    # N: 8 points, pagesize 3 (pages of 3, 3, 2), packing [1, 2], sub-vector 1 constant on page 1
    n = rng.uniform(size=(8, 3))
    n[3:6, 1:] = [0.25, 0.75]
    const = [[], [False, True, False]]
    d = cube_doc(point=[attr("N", n, form="rawpagedata", pagesize=3, packing=[1, 2], const=const),
                        attr("Cd", n[:, ::-1], form="rawpagedata", pagesize=5)])
    d[d.index("attributes") + 1][1][0] = attr("P", np.asarray(CUBE_P, float), form="rawpagedata", pagesize=3)
    m = read_houdini(write(tmp_path, "r.geo", d))
    np.testing.assert_allclose(m.positions, np.asarray(CUBE_P, np.float32))
    np.testing.assert_allclose(m.normals, n, atol=1e-6)
    np.testing.assert_allclose(m.channels[0].values, n[:, ::-1], atol=1e-6)
    # every sub-vector constant on every page
    flat = np.tile([[0.1, 0.2, 0.3]], (8, 1))
    d2 = cube_doc(point=[attr("Cd", flat, form="rawpagedata", pagesize=4, packing=[3], const=[[True, True]])])
    raw = d2[d2.index("attributes") + 1][1][1][1][-1][-1]
    assert len(raw) == 6
    np.testing.assert_allclose(read_houdini(write(tmp_path, "c.geo", d2)).channels[0].values, flat, atol=1e-7)


def test_materials_from_detail_and_unassigned_faces(tmp_path: Path) -> None:
    mat = attr("shop_materialpath", [1, 1, -1, 0, 1, 5], strings=["/mat/a", "/mat/b"])
    m = read_houdini(write(tmp_path, "m.geo", cube_doc(prim=[mat])))
    assert m.material_names == ["/mat/b", "default", "/mat/a"]
    np.testing.assert_array_equal(m.material_ids, [0, 0, 1, 2, 0, 1])
    det = attr("material", [0], strings=["/stage/mtl/red"])
    m2 = read_houdini(write(tmp_path, "d.geo", cube_doc(detail=[det])))
    assert m2.material_names == ["/stage/mtl/red"]
    np.testing.assert_array_equal(m2.material_ids, [0] * 6)


# --------------------------------------------------------------------------------------------
# binary JSON and the compressed wrappers

def _same(a, b) -> None:
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.corners, b.corners)
    np.testing.assert_array_equal(a.face_sizes, b.face_sizes)
    assert [c.name for c in a.channels] == [c.name for c in b.channels]
    for x, y in zip(a.channels, b.channels):
        np.testing.assert_allclose(x.values, y.values, atol=1e-6)
        np.testing.assert_array_equal(x.corners, y.corners)
    assert a.material_names == b.material_names
    if a.material_ids is not None:
        np.testing.assert_array_equal(a.material_ids, b.material_ids)


def _rich_doc() -> list:
    uv = np.stack([np.arange(24) / 24.0, np.arange(24) % 4 / 4.0], axis=1)
    mat = attr("shop_materialpath", [0, 1, 1, 0, 0, 1], strings=["/mat/a", "/mat/" + "b" * 300])
    n = np.random.default_rng(1).uniform(size=(8, 3))
    return cube_doc(vertex=[attr("uv", uv)], prim=[mat],
                    point=[attr("N", n, form="rawpagedata", pagesize=3, packing=[2, 1],
                                const=[[False, False, False], []])])


@pytest.mark.parametrize("order", ["<", ">"])
@pytest.mark.parametrize("tokens,uniform", [(True, True), (False, True), (False, False)])
def test_binary_json_matches_the_text_document(tmp_path: Path, order: str, tokens: bool, uniform: bool) -> None:
    d = _rich_doc()
    text = read_houdini(write(tmp_path, "t.geo", d))
    f = load_houdini(write(tmp_path, "t.bgeo", bjson(d, order=order, tokens=tokens, uniform=uniform)))
    assert f.format == "binary" and f.fileversion == "20.5.278"
    _same(text, f.mesh)
    assert f.mesh.material_names[1] == "/mat/" + "b" * 300             # 0xf2 length prefix


def test_binary_json_values() -> None:
    enc = BJson(">")
    enc.value({"a": [True, False, None, -5, 70000, 2.5, "x" * 250],
               "bits": [bool(i % 3) for i in range(40)], "big": 1 << 40})
    v = decode_binary_json(bytes(enc.out))
    assert v["a"][:6] == [True, False, None, -5, 70000, 2.5] and v["a"][6] == "x" * 250
    np.testing.assert_array_equal(v["bits"], [bool(i % 3) for i in range(40)])
    assert v["big"] == 1 << 40
    half = b"\x7fNSJb" + b"\x40\x18" + bytes([2]) + np.asarray([0.5, -2], "<f2").tobytes()
    np.testing.assert_array_equal(decode_binary_json(half), [0.5, -2.0])
    strs = b"\x7fNSJb\x40\x27\x02\x01a\x02bc"
    assert decode_binary_json(strs) == ["a", "bc"]
    toks = b"\x7fNSJb\x2b\x05\x03abc\x2b\x07\x01z\x40\x26\x03\x05\x07\x05"
    assert decode_binary_json(toks) == ["abc", "z", "abc"]


@pytest.mark.parametrize("name", ["g.geo.gz", "g.bgeo.gz", "g.bgeogz", "g.geogz"])
def test_gzip_wrappers(tmp_path: Path, name: str) -> None:
    d = _rich_doc()
    body: list | bytes = bjson(d) if "bgeo" in name else d
    f = load_houdini(write(tmp_path, name, body))
    assert f.format == ("binary" if "bgeo" in name else "json") + ", gzip"
    assert f.mesh.name == "g"
    _same(read_houdini(write(tmp_path, "t.geo", d)), f.mesh)


def _scf(payload: bytes, block: int = 64) -> bytes:
    """A .sc container: 'scf1' + 8 header bytes, Blosc chunks of ``block`` bytes, an index of the
    chunk offsets, its length and the '1fcs' footer."""
    blosc = pytest.importorskip("blosc")
    out = bytearray(b"scf1" + struct.pack("<Q", len(payload)))
    offsets = []
    for lo in range(0, len(payload), block):
        offsets.append(len(out))
        out += blosc.compress(payload[lo:lo + block], typesize=4)
    index = struct.pack(f"<{len(offsets)}Q", *offsets)
    return bytes(out + index + struct.pack("<Q", len(index)) + b"1fcs")


def test_blosc_sc_wrapper(tmp_path: Path) -> None:
    d = _rich_doc()
    payload = bjson(d)
    f = load_houdini(write(tmp_path, "s.bgeo.sc", _scf(payload)))
    assert f.format == "binary, blosc" and f.mesh.name == "s"
    _same(read_houdini(write(tmp_path, "t.geo", d)), f.mesh)


def test_blosc_missing_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def missing():
        raise ImportError
    monkeypatch.setattr(HJ, "_blosc_decompress", missing)
    path = tmp_path / "s.bgeo.sc"
    path.write_bytes(b"scf1" + bytes(40) + b"1fcs")
    with pytest.raises(MeshError, match=r"s\.bgeo\.sc: .*needs the 'blosc' package"):
        read_houdini(path)


# --------------------------------------------------------------------------------------------
# classic format

CLASSIC = """PGEOMETRY V5
NPoints 5 NPrims 4
NPointGroups 0 NPrimGroups 0
NPointAttrib 1 NVertexAttrib 1 NPrimAttrib 1 NAttrib 0
PointAttrib
N 3 vector 0 0 0
0 0 0 1 (0 0 1)
1 0 0 1 (0 0 1)
1 1 0 1 (0 0 1)
0 1 0 1 (0 0 1)
5 5 5 1 (1 0 0)
VertexAttrib
uv 3 float 0 0 0
PrimitiveAttrib
shop_materialpath 1 index 2 /obj/mat/a /obj/mat/b
Poly 4 < 0(0 0 0) 1(1 0 0) 2(1 1 0) 3(0 1 0) [1]
Run 2 Poly
 3 < 0(0 0 0) 1(0.5 0 0) 2(0.5 0.5 0) [0]
 2 : 3(0 0 0) 4(0 0 0) [0]
Sphere 4 [0]
beginExtra
endExtra
"""


def test_classic_pgeometry(tmp_path: Path) -> None:
    path = tmp_path / "old.geo"
    path.write_text(CLASSIC)
    notes = Notes()
    f = load_houdini(path, notes=notes)
    m = f.mesh
    assert f.format == "classic"
    np.testing.assert_array_equal(m.face_sizes, [4, 3])
    np.testing.assert_array_equal(m.corners, [0, 3, 2, 1, 0, 2, 1])
    assert (right_hand_normals(m)[:, 2] < 0).all()          # Houdini's +Z-facing CW quad now faces -Z
    np.testing.assert_allclose(m.normals[m.normal_corners][0], [0, 0, 1])
    uv = m.channels[0]
    np.testing.assert_allclose(uv.values[uv.corners][:4, :2], [[0, 0], [0, 1], [1, 1], [1, 0]])
    np.testing.assert_allclose(uv.values[uv.corners][4:, :2], [[0, 0], [0.5, 0.5], [0.5, 0]])
    assert m.material_names == ["/obj/mat/b", "/obj/mat/a"]
    np.testing.assert_array_equal(m.material_ids, [0, 1])
    assert any("1 open polygon" in n for n in notes.messages) and any("1 Sphere" in n for n in notes.messages)


# --------------------------------------------------------------------------------------------
# errors and registration

@pytest.mark.parametrize("data,message", [
    (b"\x7fNSJx[]", r"bad magic number"),
    (b"\x7fNSJb[\x13\x01\x00", r"binary JSON at byte 7: the file ends inside a value"),
    (b"\x7fNSJb[\x99]", r"binary JSON at byte 6: unknown token 0x99"),
    (b"\x7fNSJb[\x26\x03]", r"undefined string token 3"),
    (b'["pointcount", 1,\n "vertexcount" 2]', r"t\.geo:2: bad JSON"),
    (b"hello", r"not a Houdini geometry file"),
    (b'["pointcount", 1]', r"no 'vertexcount' entry"),
])
def test_bad_input_messages(tmp_path: Path, data: bytes, message: str) -> None:
    path = tmp_path / "t.geo"
    path.write_bytes(data)
    with pytest.raises(MeshError, match=message) as err:
        read_houdini(path)
    assert str(err.value).startswith(str(path))


def test_bad_geometry_messages(tmp_path: Path) -> None:
    refs = [i for f in CUBE_FACES for i in f]

    def fails(d: list, message: str) -> None:
        with pytest.raises(MeshError, match=message):
            read_houdini(write(tmp_path, "b.geo", d))

    bad = list(refs)
    bad[5] = 8
    fails(doc(CUBE_P, [poly_run([4] * 6)], bad), r"vertex 5 refers to point 8, but there are 8 points")
    fails(doc(CUBE_P, [poly_run([4] * 6)], refs, primcount=7), r"6 primitives for primitivecount 7")
    fails(doc(CUBE_P, [poly_run([4] * 6, start=4)], refs), r"primitive 5 uses vertex 24")
    fails(doc(CUBE_P, [[["type", "Sphere"], ["vertex", 0]]], refs), r"no closed polygons")
    d = cube_doc()
    d[d.index("attributes") + 1][1][0][0][5] = "Q"
    fails(d, r"no point attribute 'P'")
    fails(cube_doc()[:-1] + [[]], r"primitives: 0 primitives for primitivecount 6")
    fails(cube_doc(point=[attr("N", np.ones((8, 3)), form="rawpagedata", pagesize=3, packing=[2])]),
          r"packing \[2\] / pagesize 3 do not fit size 3")
    d2 = cube_doc(point=[attr("N", np.ones((7, 3)))])
    fails(d2, r"point attribute 'N': 21 values for 8 elements of size 3")
    path = tmp_path / "old.geo"
    path.write_text(CLASSIC.replace("1 1 0 1 (0 0 1)", "1 1 zero 1 (0 0 1)"))
    with pytest.raises(MeshError, match=r"old\.geo:9: point 2: expected numbers"):
        read_houdini(path)


def test_pipeline_reads_houdini_files(tmp_path: Path) -> None:
    from vrtools.convert.pipeline import READ_EXTENSIONS, convert, read_meshes
    assert ".geo" in READ_EXTENSIONS and ".bgeo" in READ_EXTENSIONS
    assert is_houdini_path("a/B.BGEO.SC") and is_houdini_path("x.geo.gz") and not is_houdini_path("x.gz")
    src = write(tmp_path, "cube.bgeo.gz", bjson(cube_doc()))
    [[mesh]] = read_meshes(str(src))
    assert mesh.face_count == 6
    result = convert([str(src)], str(tmp_path / "cube.vrmesh"))
    assert result.triangles == 12 and result.vertices == 8


def test_malformed_values_are_mesh_errors(tmp_path: Path) -> None:
    d = cube_doc()
    d[d.index("pointcount") + 1] = "eight"
    with pytest.raises(MeshError, match=r"b\.geo: malformed geometry document"):
        read_houdini(write(tmp_path, "b.geo", d))
    d = cube_doc()
    d[-1] = [[["type", "Polygon_run"], ["startvertex", 0, "nprimitives", 6, "nvertices_rle", [4, 6, 3]]]]
    with pytest.raises(MeshError, match=r"nvertices_rle must be \(size, count\) pairs"):
        read_houdini(write(tmp_path, "b.geo", d))
