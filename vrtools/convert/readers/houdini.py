"""Houdini geometry reader: ``.geo`` (JSON), ``.bgeo`` (SideFX binary JSON), their gzip forms
(``.geo.gz``, ``.bgeo.gz``, ``.geogz``, ``.bgeogz``), the Blosc-compressed ``.bgeo.sc`` /
``.geo.sc`` (needs the ``blosc`` package) and the classic ASCII ``PGEOMETRY V5`` format of
Houdini 11 and older (``.geo`` / ``.hclassic``). Returns one polygon MeshData; own code on NumPy.

The Houdini 12+ file is a JSON array of key/value pairs (``fileversion``, ``pointcount``,
``vertexcount``, ``primitivecount``, ``topology`` -> ``pointref`` -> ``indices``: the point of every
vertex, ``attributes`` and ``primitives``). A *vertex* is one corner of one primitive; primitives
list vertex numbers, vertices point at points. Attribute values come as ``tuples``, ``arrays``
(one array per component) or ``rawpagedata`` (pages of ``pagesize`` elements, each page holding
the ``packing`` sub-vectors one after the other, a sub-vector stored once when its
``constantpageflags`` entry is set); string attributes as a ``strings`` table plus ``indices``.
The binary form encodes the same document with one-byte tokens, length-prefixed strings, token
(string table) definitions and typed uniform arrays, read here straight into NumPy arrays.

What is read:

- primitives: ``Polygon_run`` (``startvertex``/``nprimitives``/``nvertices_rle`` or ``nvertices``,
  also the short keys ``s_v``/``n_p``/``r_v``/``n_v``), single ``Poly`` primitives and the ``run``
  form with ``runtype`` ``Poly``. Open polygons (``PolygonCurve_run``, ``closed`` false) and every
  other primitive type (spheres, volumes, packed primitives, poly soups, NURBS, ...) are skipped
  with a note counting them; polygons with fewer than 3 vertices are dropped with a note.
- point ``P`` -> positions; ``N`` (point or vertex) -> normals; ``uv``, ``uv2``, ... (point or
  vertex; a vertex attribute keeps Houdini's per-corner UV topology) -> map channels of kind "uv";
  ``Cd`` (point, vertex or primitive) -> channel "color" of kind "color"; point ``v`` ->
  velocities, divided by ``fps`` (Houdini stores units per second, MeshData wants units per
  frame; 24 by default, Houdini's default $FPS); primitive (or detail) ``shop_materialpath`` /
  ``material`` / ``materialpath`` / ``material_path`` strings -> material ids and names (faces
  without one get "default"). Every other attribute is skipped and noted.
- winding: Houdini's front face is the side from which the vertices run **clockwise** (its
  normals follow the left-hand rule). Checked on a box saved by Houdini 21.0.440 (a public
  ``default.geo``): the +Z face's first triangle lists (0.5,-0.5,0.5), (-0.5,-0.5,0.5),
  (-0.5,0.5,0.5), whose right-hand normal is -Z, into the box. V-Ray wants counter-clockwise, so
  every polygon's corner order is reversed (keeping its first corner first); per-vertex
  attributes follow the same permutation.
- the up axis is Y (``up_axis = "Y"``); units are not declared by the file (Houdini's default unit
  is the metre, but nothing in the file says so, so ``meters_per_unit`` stays unset).

Approximations: velocities assume ``fps``; primitive groups, point groups, detail attributes
other than a material path and the ``info`` block are not used (``info`` is kept on
:class:`HoudiniFile`); the classic format reads points, point/vertex/primitive attributes and
``Poly`` primitives (including ``Run`` blocks), not its other primitive types. Speed: binary
uniform arrays, ``Polygon_run`` and paged storage are vectorised (a 250k-quad .bgeo reads in about
0.3 s); the per-primitive ``Poly``/``run`` forms and the classic format are parsed one primitive at
a time. For ``.sc`` files the Blosc chunks are walked from the header and the seek index at the end
is not used.

Errors are :class:`MeshError` (``path: message``): a bad byte in the binary encoding names its
offset, a bad JSON document its line, a bad classic line its line number.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...diagnostics import Diagnostic
from ...vray.mesh import MapChannel, MeshError, read_input
from ..codes import OPTION_WITHOUT_EFFECT, PROCESSED, SKIPPED_DATA, SKIPPED_GEOMETRY, Notes
from ..mesh import MeshData
from ..repair import repair_mesh
from .houdini_json import decode_binary_json, decode_text_json, unwrap

__all__ = ["HOUDINI_SUFFIXES", "HoudiniFile", "decode_binary_json", "is_houdini_path", "load_houdini",
           "read_houdini"]

log = logging.getLogger(__name__)

#: file name endings read by this module (compressed forms included)
HOUDINI_SUFFIXES = (".geo", ".bgeo", ".geo.gz", ".bgeo.gz", ".geogz", ".bgeogz", ".geo.sc", ".bgeo.sc",
                    ".hclassic")
MATERIAL_ATTRIBUTES = ("shop_materialpath", "material", "materialpath", "material_path")
DEFAULT_FPS = 24.0


def is_houdini_path(path: str | os.PathLike[str]) -> bool:
    """Whether the file name ends with one of :data:`HOUDINI_SUFFIXES`."""
    return str(path).lower().endswith(HOUDINI_SUFFIXES)


@dataclass
class HoudiniFile:
    mesh: MeshData
    format: str                                   # "json", "binary" or "classic" (+ ", gzip"/", blosc")
    fileversion: str | None = None
    info: dict = field(default_factory=dict)
    notes: list[Diagnostic] = field(default_factory=list)


def read_houdini(path: str | os.PathLike[str], *, fps: float = DEFAULT_FPS,
                 notes: Notes | None = None, velocity: str = "v") -> MeshData:
    """The file's closed polygons as one MeshData (see the module docstring); ``velocity`` names
    the point attribute read as velocities (units per second)."""
    return load_houdini(path, fps=fps, notes=notes, velocity=velocity).mesh


def load_houdini(path: str | os.PathLike[str], *, fps: float = DEFAULT_FPS,
                 notes: Notes | None = None, velocity: str = "v") -> HoudiniFile:
    """The mesh, the format, the file's version and ``info`` block and notes about skipped data
    (also added to ``notes`` and logged)."""
    where = str(path)
    data = read_input(path)
    got = Notes(notes, path=where, log=log)
    data, wrapper = unwrap(data, where)
    padded = wrapper == ", blosc"               # the last Blosc chunk may run past the document
    try:
        if data[:1] == b"\x7f":
            geo, fmt = _document_geometry(decode_binary_json(data, where, trailing=padded), where), "binary"
        elif data.lstrip()[:9] == b"PGEOMETRY":
            geo, fmt = _ClassicReader(data, where).read(), "classic"
        else:
            geo, fmt = _document_geometry(decode_text_json(data, where, trailing=padded), where), "json"
    except RecursionError:
        raise MeshError("malformed geometry document: it nests too deeply to read", where) from None
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as exc:
        if isinstance(exc, MeshError):
            raise
        raise MeshError(f"malformed geometry document: {type(exc).__name__}: {exc}", where) from None
    mesh = _assemble(geo, where, fps, got, velocity)
    return HoudiniFile(mesh, fmt + wrapper, geo.fileversion, geo.info, got.diagnostics)


# --------------------------------------------------------------------------------------------
# the geometry document

@dataclass
class _Attribute:
    name: str
    owner: str                      # "point", "vertex", "primitive" or "detail"
    values: np.ndarray | None       # (count, size) numbers, or (count,) string indices
    strings: list[str] | None = None


@dataclass
class _Geometry:
    """What the document holds, before it becomes a MeshData (also built by the classic reader)."""

    pointref: np.ndarray                                  # point of every vertex
    point_count: int
    faces: list[tuple[int, np.ndarray, np.ndarray]]       # (first primitive number, sizes, vertex numbers)
    attributes: list[_Attribute]
    skipped_prims: dict[str, int]
    fileversion: str | None = None
    info: dict = field(default_factory=dict)


def _kv(obj: Any, what: str, where: str) -> dict:
    """Houdini writes dictionaries as flat [key, value, key, value] lists (or as JSON objects)."""
    if isinstance(obj, dict):
        return obj
    if not isinstance(obj, list) or len(obj) % 2 or not all(isinstance(k, str) for k in obj[0::2]):
        raise MeshError(f"{what}: expected a [key, value, ...] list", where)
    return dict(zip(obj[0::2], obj[1::2]))


def _ints(values: Any, what: str, where: str) -> np.ndarray:
    try:
        arr = np.asarray(values)
        if arr.dtype == object or (arr.size and arr.dtype.kind not in "iuf"):
            raise ValueError
        if arr.dtype.kind == "f" and arr.size and not np.array_equal(arr, np.floor(arr)):
            raise ValueError
        return arr.astype(np.int64).reshape(-1)
    except (ValueError, TypeError):
        raise MeshError(f"{what}: expected a list of integers", where) from None


def _document_geometry(doc: Any, where: str) -> _Geometry:
    top = _kv(doc, "the file", where)
    for key in ("pointcount", "vertexcount", "primitivecount"):
        if key not in top:
            raise MeshError(f"not a Houdini geometry file: no '{key}' entry", where)
    counts = {k: int(top[k]) for k in ("pointcount", "vertexcount", "primitivecount")}
    topology = _kv(top.get("topology", []), "topology", where)
    pointref = _kv(topology.get("pointref", ["indices", []]), "topology pointref", where)
    refs = _ints(pointref.get("indices", []), "topology pointref indices", where)
    if refs.shape[0] != counts["vertexcount"]:
        raise MeshError(f"topology: {refs.shape[0]} point references for vertexcount "
                        f"{counts['vertexcount']}", where)
    if refs.size and (refs.min() < 0 or refs.max() >= counts["pointcount"]):
        bad = int(np.argmax((refs < 0) | (refs >= counts["pointcount"])))
        raise MeshError(f"vertex {bad} refers to point {int(refs[bad])}, but there are "
                        f"{counts['pointcount']} points", where)
    attributes = _document_attributes(top.get("attributes", []), counts, where)
    faces, skipped = _document_primitives(top.get("primitives", []), counts, where)
    info = top.get("info") if isinstance(top.get("info"), dict) else {}
    version = top.get("fileversion")
    return _Geometry(refs, counts["pointcount"], faces, attributes, skipped,
                     str(version) if version is not None else None, info or {})


_OWNERS = {"pointattributes": ("point", "pointcount"), "vertexattributes": ("vertex", "vertexcount"),
           "primitiveattributes": ("primitive", "primitivecount"), "detailattributes": ("detail", None),
           "globalattributes": ("detail", None)}


def _document_attributes(block: Any, counts: dict[str, int], where: str) -> list[_Attribute]:
    out: list[_Attribute] = []
    for group, attrs in _kv(block, "attributes", where).items():
        if group not in _OWNERS:
            continue
        owner, count_key = _OWNERS[group]
        count = counts[count_key] if count_key else 1
        for entry in attrs or []:
            if not isinstance(entry, list) or len(entry) != 2:
                raise MeshError(f"{group}: an attribute must be [definition, values]", where)
            head = _kv(entry[0], f"{group} definition", where)
            name = str(head.get("name", ""))
            what = f"{owner} attribute '{name}'"
            body = _kv(entry[1], what, where)
            kind = head.get("type", "numeric")
            if kind == "numeric":
                values = _storage(body.get("values"), count, int(body.get("size", 1)), what, where)
                out.append(_Attribute(name, owner, values))
            elif kind == "string":
                strings = [str(s) for s in body.get("strings", [])]
                idx = _storage(body.get("indices"), count, int(body.get("size", 1)), what, where)
                out.append(_Attribute(name, owner, idx, strings))
            else:
                out.append(_Attribute(name, owner, None))   # arrays, dictionaries, ...: noted later
    return out


def _storage(block: Any, count: int, size: int, what: str, where: str) -> np.ndarray | None:
    """An attribute's values as a (count, size) array, whatever the storage form."""
    if block is None:
        return None
    v = _kv(block, what, where)
    size = int(v.get("size", size))
    if "tuples" in v:
        arr = _numbers(v["tuples"], what, where)
        if arr.size != count * size:
            raise MeshError(f"{what}: {arr.size} values for {count} elements of size {size}", where)
        return arr.reshape(count, size)
    if "arrays" in v:
        comps = [_numbers(a, what, where) for a in v["arrays"]]
        if len(comps) != size or any(c.shape[0] != count for c in comps):
            raise MeshError(f"{what}: 'arrays' must hold {size} arrays of {count} values", where)
        return np.stack(comps, axis=1) if comps else np.zeros((count, 0))
    if "rawpagedata" in v:
        packing = [int(p) for p in v.get("packing", [size])]
        flags = v.get("constantpageflags")
        if "pagesize" not in v:
            raise MeshError(f"{what}: rawpagedata without a pagesize", where)
        return _unpage(_numbers(v["rawpagedata"], what, where), count, size, int(v["pagesize"]), packing,
                       flags, what, where)
    raise MeshError(f"{what}: no tuples, arrays or rawpagedata", where)


def _numbers(values: Any, what: str, where: str) -> np.ndarray:
    try:
        arr = np.asarray(values)
        if arr.dtype == object or (arr.size and arr.dtype.kind not in "biuf"):
            raise ValueError
    except (ValueError, TypeError):
        raise MeshError(f"{what}: values must be numbers", where) from None
    return arr.reshape(-1)


def _unpage(raw: np.ndarray, count: int, size: int, pagesize: int, packing: list[int], flags: Any,
            what: str, where: str) -> np.ndarray:
    """Undo Houdini's paged storage: page after page of ``pagesize`` elements, each page holding
    its sub-vectors (widths ``packing``) one after the other, a constant one as a single value."""
    if sum(packing) != size or pagesize <= 0 or min(packing, default=1) <= 0:
        raise MeshError(f"{what}: packing {packing} / pagesize {pagesize} do not fit size {size}", where)
    if count == 0:
        return np.zeros((0, size), raw.dtype)
    npages = -(-count // pagesize)
    const = np.zeros((len(packing), npages), bool)
    if flags:
        if len(flags) != len(packing):
            raise MeshError(f"{what}: {len(flags)} constantpageflags lists for {len(packing)} sub-vectors", where)
        for k, f in enumerate(flags):
            f = np.asarray(f, bool).reshape(-1)
            if f.size:
                if f.size < npages:
                    raise MeshError(f"{what}: {f.size} constant page flags for {npages} pages", where)
                const[k] = f[:npages]
    out = np.empty((count, size), raw.dtype)
    widths = np.asarray(packing)
    starts = np.concatenate([[0], np.cumsum(widths)[:-1]])
    # elements per page and raw values per page
    n_el = np.full(npages, pagesize, np.int64)
    if npages:
        n_el[-1] = count - pagesize * (npages - 1)
    per_page = np.where(const, widths[:, None], widths[:, None] * n_el[None, :]).sum(axis=0)
    if int(per_page.sum()) != raw.size:
        raise MeshError(f"{what}: rawpagedata has {raw.size} values, the pages need {int(per_page.sum())}", where)
    if not const.any():
        full = count // pagesize
        body = raw[:full * pagesize * size].reshape(full, -1)
        for s, w in zip(starts, widths):
            out[:full * pagesize, s:s + w] = body[:, s * pagesize:(s + w) * pagesize].reshape(-1, w)
        tail = raw[full * pagesize * size:]
        n = count - full * pagesize
        for s, w in zip(starts, widths):
            out[full * pagesize:, s:s + w] = tail[s * n:(s + w) * n].reshape(n, w)
        return out
    page_at = np.concatenate([[0], np.cumsum(per_page)])
    for p in range(npages):                       # pages with constant sub-vectors: one pass each
        pos, rows = int(page_at[p]), slice(p * pagesize, p * pagesize + int(n_el[p]))
        for k, (s, w) in enumerate(zip(starts, widths)):
            if const[k, p]:
                out[rows, s:s + w] = raw[pos:pos + w]
                pos += w
            else:
                out[rows, s:s + w] = raw[pos:pos + w * int(n_el[p])].reshape(-1, w)
                pos += w * int(n_el[p])
    return out


def _document_primitives(block: Any, counts: dict[str, int], where: str
                         ) -> tuple[list[tuple[int, np.ndarray, np.ndarray]], dict[str, int]]:
    """Closed polygons as (first primitive number, sizes, vertex numbers) runs; other primitive
    types counted by type."""
    faces: list[tuple[int, np.ndarray, np.ndarray]] = []
    skipped: dict[str, int] = {}
    prim = 0
    single_sizes: list[int] = []
    single_verts: list[np.ndarray] = []
    single_first = 0

    def flush() -> None:
        nonlocal single_sizes, single_verts
        if single_sizes:
            faces.append((single_first, np.asarray(single_sizes, np.int64), np.concatenate(single_verts)))
            single_sizes, single_verts = [], []

    def single(verts: np.ndarray) -> None:
        nonlocal single_first
        if not single_sizes:
            single_first = prim
        single_sizes.append(verts.shape[0])
        single_verts.append(verts)

    def skip(kind: str, n: int) -> None:
        flush()
        skipped[kind] = skipped.get(kind, 0) + n

    if not isinstance(block, list):
        raise MeshError("primitives: expected a list", where)
    for entry in block:
        if not isinstance(entry, list) or len(entry) != 2:
            raise MeshError(f"primitive {prim}: expected [definition, data]", where)
        head = _kv(entry[0], f"primitive {prim} definition", where)
        kind = str(head.get("type", ""))
        what = f"primitive {prim} ({kind})"
        if kind in ("Polygon_run", "PolygonCurve_run"):
            body = _kv(entry[1], what, where)
            n_prims, sizes, start = _polygon_run(body, what, where)
            if kind == "PolygonCurve_run":
                skip("open polygon", n_prims)
            else:
                flush()
                faces.append((prim, sizes, np.arange(start, start + int(sizes.sum()), dtype=np.int64)))
            prim += n_prims
        elif kind == "Poly":
            body = _kv(entry[1], what, where)
            if body.get("closed", True):
                single(_ints(body.get("vertex", []), f"{what} vertex", where))
            else:
                skip("open polygon", 1)
            prim += 1
        elif kind == "run":
            rows = entry[1] if isinstance(entry[1], list) else []
            runtype = str(head.get("runtype", ""))
            if runtype != "Poly":
                skip(runtype or "run", len(rows))
                prim += len(rows)
                continue
            varying = list(head.get("varyingfields", []))
            uniform = _kv(head.get("uniformfields", {}), f"{what} uniformfields", where)
            for row in rows:
                fields = dict(uniform)
                fields.update(zip(varying, row if isinstance(row, list) else [row]))
                if fields.get("closed", True):
                    single(_ints(fields.get("vertex", []), f"primitive {prim} vertex", where))
                else:
                    skip("open polygon", 1)
                prim += 1
        elif kind.endswith("_run"):
            body = _kv(entry[1], what, where)
            n = int(body.get("nprimitives", body.get("n_p", 0)))
            skip(kind[:-4], n)
            prim += n
        else:
            skip(kind or "unknown", 1)
            prim += 1
    flush()
    if prim != counts["primitivecount"]:
        raise MeshError(f"primitives: {prim} primitives for primitivecount {counts['primitivecount']}", where)
    for first, sizes, verts in faces:
        if verts.size and (verts.min() < 0 or verts.max() >= counts["vertexcount"]):
            bad = int(np.argmax((verts < 0) | (verts >= counts["vertexcount"])))
            k = int(np.searchsorted(np.cumsum(sizes), bad, side="right"))
            raise MeshError(f"primitive {first + k} uses vertex {int(verts[bad])}, but there are "
                            f"{counts['vertexcount']} vertices", where)
    return faces, skipped


def _polygon_run(body: dict, what: str, where: str) -> tuple[int, np.ndarray, int]:
    """(number of polygons, their sizes, first vertex) of a Polygon_run."""
    if "startvertex" not in body and "s_v" not in body:
        raise MeshError(f"{what}: no startvertex", where)
    start = int(body.get("startvertex", body.get("s_v")))
    n = int(body.get("nprimitives", body.get("n_p", -1)))
    if "nvertices_rle" in body or "r_v" in body:
        rle = _ints(body.get("nvertices_rle", body.get("r_v")), f"{what} nvertices_rle", where)
        if rle.size % 2:
            raise MeshError(f"{what}: nvertices_rle must be (size, count) pairs", where)
        sizes = np.repeat(rle[0::2], np.maximum(rle[1::2], 0))
    elif "nvertices" in body or "n_v" in body:
        sizes = _ints(body.get("nvertices", body.get("n_v")), f"{what} nvertices", where)
    else:
        raise MeshError(f"{what}: no nvertices or nvertices_rle", where)
    if n < 0:
        n = sizes.shape[0]
    if sizes.shape[0] != n:
        raise MeshError(f"{what}: {sizes.shape[0]} polygon sizes for nprimitives {n}", where)
    if sizes.size and sizes.min() < 0:
        raise MeshError(f"{what}: a negative polygon size", where)
    return n, sizes.astype(np.int64), start


# --------------------------------------------------------------------------------------------
# classic ASCII format (PGEOMETRY V5, Houdini 11 and older)

_CLASSIC_HEADER = re.compile(
    rb"PGEOMETRY\s+V(\d+)\s+NPoints\s+(\d+)\s+NPrims\s+(\d+)\s+NPointGroups\s+(\d+)\s+NPrimGroups\s+(\d+)"
    rb"\s+NPointAttrib\s+(\d+)\s+NVertexAttrib\s+(\d+)\s+NPrimAttrib\s+(\d+)\s+NAttrib\s+(\d+)")


class _ClassicReader:
    """Reads the classic format line by line: header, attribute dictionaries, points
    ``x y z w (attribute values)``, primitives ``Poly n <|: v0 v1 ... [prim values]`` (vertex
    values in parentheses after each vertex), ``Run N Poly`` blocks whose lines omit the type."""

    def __init__(self, data: bytes, where: str) -> None:
        self.lines = data.decode("latin-1").splitlines()
        self.where, self.at = where, 0

    def fail(self, message: str) -> MeshError:
        return MeshError(message, self.where, self.at + 1)

    def next_line(self, what: str) -> str:
        while self.at < len(self.lines):
            line = self.lines[self.at].strip()
            if line:
                return line
            self.at += 1
        raise MeshError(f"the file ends before {what}", self.where, len(self.lines))

    def read(self) -> _Geometry:
        text = "\n".join(self.lines[:8]).encode("latin-1")
        m = _CLASSIC_HEADER.match(text.lstrip())
        if m is None:
            raise MeshError("bad PGEOMETRY header: expected PGEOMETRY V5, NPoints/NPrims, group and "
                            "attribute counts", self.where, 1)
        npts, nprims = int(m.group(2)), int(m.group(3))
        n_pa, n_va, n_pr, n_da = (int(m.group(i)) for i in (6, 7, 8, 9))
        header_words = len(m.group(0).split())
        words = 0
        while words < header_words:                 # skip the header lines
            words += len(self.lines[self.at].split())
            self.at += 1
        pdefs = self.dictionary("PointAttrib", n_pa)
        pwidth = sum(d[1] for d in pdefs)
        pos = np.zeros((npts, 3))
        pvals = np.zeros((npts, pwidth))
        for i in range(npts):                       # classic files are small: one line per point
            line = self.next_line(f"point {i}")
            main, _, rest = line.partition("(")
            xyz = self.floats(main, f"point {i}")
            if len(xyz) < 3:
                raise self.fail(f"point {i}: expected x y z [w]")
            pos[i] = xyz[:3]
            if pwidth:
                pvals[i] = self.values(rest.rstrip(")"), pwidth, f"point {i} attributes")
            self.at += 1
        vdefs = self.dictionary("VertexAttrib", n_va)
        vwidth = sum(d[1] for d in vdefs)
        rdefs = self.dictionary("PrimitiveAttrib", n_pr)
        rwidth = sum(d[1] for d in rdefs)
        refs: list[int] = []
        vvals: list[list[float]] = []
        rvals = np.zeros((nprims, rwidth))
        sizes: list[int] = []
        poly_prims: list[int] = []
        verts: list[int] = []
        skipped: dict[str, int] = {}
        prim, run_left, run_type = 0, 0, ""
        while prim < nprims:
            line = self.next_line(f"primitive {prim}")
            tok = line.split(None, 1)
            if tok[0] == "Run":
                parts = line.split()
                if len(parts) < 3 or not parts[1].isdigit():
                    raise self.fail("bad Run line: expected 'Run <count> <type>'")
                run_left, run_type = int(parts[1]), parts[2]
                self.at += 1
                continue
            if run_left:
                kind, body = run_type, line
                run_left -= 1
            else:
                kind, body = tok[0], tok[1] if len(tok) > 1 else ""
            if kind != "Poly":
                skipped[kind] = skipped.get(kind, 0) + 1
                prim += 1
                self.at += 1
                continue
            body, _, pattr = body.partition("[")
            parts = re.findall(r"\([^)]*\)|[^\s()]+", body)
            if len(parts) < 2 or not parts[0].isdigit() or parts[1] not in ("<", ":"):
                raise self.fail(f"primitive {prim}: expected 'Poly <count> <|: <vertices>'")
            n, closed = int(parts[0]), parts[1] == "<"
            items = parts[2:]
            corner_pts: list[int] = []
            corner_vals: list[list[float]] = []
            for item in items:
                if item.startswith("("):
                    if not corner_vals:
                        raise self.fail(f"primitive {prim}: vertex values before a vertex")
                    corner_vals[-1] = self.values(item[1:-1], vwidth, f"primitive {prim} vertex values")
                else:
                    if not item.isdigit():
                        raise self.fail(f"primitive {prim}: bad point number '{item}'")
                    corner_pts.append(int(item))
                    corner_vals.append([0.0] * vwidth)
            if len(corner_pts) != n:
                raise self.fail(f"primitive {prim}: {len(corner_pts)} vertices for count {n}")
            if max(corner_pts, default=0) >= npts:
                raise self.fail(f"primitive {prim} uses point {max(corner_pts)}, but there are {npts}")
            if rwidth:
                rvals[prim] = self.values(pattr.rstrip().rstrip("]"), rwidth, f"primitive {prim} attributes")
            first = len(refs)
            refs.extend(corner_pts)
            vvals.extend(corner_vals)
            if closed:
                sizes.append(n)
                poly_prims.append(prim)
                verts.extend(range(first, first + n))
            else:
                skipped["open polygon"] = skipped.get("open polygon", 0) + 1
            prim += 1
            self.at += 1
        attributes = [_Attribute("P", "point", pos)]
        attributes += self.split(pdefs, pvals, "point")
        attributes += self.split(vdefs, np.asarray(vvals, float).reshape(len(refs), vwidth), "vertex")
        attributes += self.split(rdefs, rvals, "primitive")
        faces = [(p, np.asarray([s], np.int64), np.asarray(verts[o:o + s], np.int64))
                 for p, s, o in zip(poly_prims, sizes, np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int))]
        return _Geometry(np.asarray(refs, np.int64), npts, faces, attributes, skipped, "classic V5", {})

    def floats(self, text: str, what: str) -> list[float]:
        try:
            return [float(t) for t in text.split()]
        except ValueError:
            raise self.fail(f"{what}: expected numbers, got '{text.strip()[:60]}'") from None

    def values(self, text: str, width: int, what: str) -> list[float]:
        vals = self.floats(text, what)
        if len(vals) != width:
            raise self.fail(f"{what}: {len(vals)} values, expected {width}")
        return vals

    def dictionary(self, keyword: str, n: int) -> list[tuple[str, int, str, list[str]]]:
        """``keyword`` then ``n`` lines ``name size type defaults...`` (index attributes list
        their strings after the count)."""
        if n == 0:
            return []
        if self.next_line(keyword) != keyword:
            raise self.fail(f"expected '{keyword}' with {n} attribute definitions")
        self.at += 1
        out = []
        for _ in range(n):
            parts = self.next_line(f"a {keyword} definition").split()
            if len(parts) < 3 or not parts[1].isdigit():
                raise self.fail("bad attribute definition: expected 'name size type defaults'")
            strings = parts[4:4 + int(parts[3])] if parts[2] == "index" and len(parts) > 3 else []
            out.append((parts[0], int(parts[1]), parts[2], strings))
            self.at += 1
        return out

    @staticmethod
    def split(defs: list[tuple[str, int, str, list[str]]], vals: np.ndarray, owner: str) -> list[_Attribute]:
        out, col = [], 0
        for name, size, kind, strings in defs:
            block = vals[:, col:col + size]
            col += size
            if kind == "index":
                out.append(_Attribute(name, owner, block.astype(np.int64), strings))
            else:
                out.append(_Attribute(name, owner, block))
        return out


# --------------------------------------------------------------------------------------------
# MeshData

def _assemble(geo: _Geometry, where: str, fps: float, notes: Notes, velocity: str = "v") -> MeshData:
    for kind, n in sorted(geo.skipped_prims.items()):
        notes.add(SKIPPED_GEOMETRY, f"skipped {n} {kind} primitive(s): only closed polygons are read")
    if not geo.faces:
        raise MeshError("no closed polygons in the file", where)
    first = np.concatenate([np.full(s.shape[0], f, np.int64) + np.arange(s.shape[0]) for f, s, _ in geo.faces])
    sizes = np.concatenate([s for _, s, _ in geo.faces])
    verts = np.concatenate([v for _, _, v in geo.faces])
    small = sizes < 3
    if small.any():
        notes.repair(f"{int(small.sum())} polygon(s) with fewer than 3 vertices", "dropped")
        keep = np.repeat(~small, sizes)
        first, verts, sizes = first[~small], verts[keep], sizes[~small]
        if not sizes.size:
            raise MeshError("no polygons with 3 or more vertices in the file", where)
    # reverse the winding of every polygon (clockwise in Houdini), keeping its first corner
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    face_of = np.repeat(np.arange(sizes.shape[0]), sizes)
    local = np.arange(verts.shape[0]) - starts[face_of]
    vtx = verts[starts[face_of] + (sizes[face_of] - local) % sizes[face_of]]
    corners = geo.pointref[vtx]

    attrs = {(a.owner, a.name): a for a in geo.attributes}
    used: set[tuple[str, str]] = set()

    def numeric(owner: str, name: str, min_size: int = 1) -> np.ndarray | None:
        a = attrs.get((owner, name))
        if a is None or a.values is None or a.strings is not None or a.values.shape[1] < min_size:
            return None
        used.add((owner, name))
        return np.asarray(a.values, np.float64)

    P = numeric("point", "P", 3)
    if P is None:
        raise MeshError("no point attribute 'P' (positions) with 3 components", where)
    positions = P[:, :3].astype(np.float32)
    if positions.shape[0] != geo.point_count:
        raise MeshError(f"P has {positions.shape[0]} values for {geo.point_count} points", where)

    normals = normal_corners = None
    for owner, index in (("vertex", vtx), ("point", corners)):
        n = numeric(owner, "N", 3)
        if n is not None:
            normals, normal_corners = n[:, :3].astype(np.float32), index.astype(np.int32)
            break

    channels: list[MapChannel] = []
    uv_names = sorted({a.name for a in geo.attributes if re.fullmatch(r"uv\d*", a.name)},
                      key=lambda s: int(s[2:] or 1))
    for name in uv_names:
        for owner, index in (("vertex", vtx), ("point", corners)):
            uv = numeric(owner, name, 2)
            if uv is not None:
                values = np.zeros((uv.shape[0], 3), np.float32)
                values[:, :min(3, uv.shape[1])] = uv[:, :3]
                channels.append(MapChannel(name, values, index.astype(np.int32), "uv"))
                break
    per_face = np.repeat(np.arange(sizes.shape[0], dtype=np.int32), sizes)
    for owner, index in (("vertex", vtx), ("point", corners), ("primitive", None)):
        cd = numeric(owner, "Cd", 3)
        if cd is not None:
            if index is None:
                channels.append(MapChannel("color", cd[first, :3].astype(np.float32), per_face, "color"))
            else:
                channels.append(MapChannel("color", cd[:, :3].astype(np.float32), index.astype(np.int32),
                                           "color"))
            break

    velocities = None
    v = numeric("point", velocity, 3)
    if v is not None:
        velocities = (v[:, :3] / float(fps)).astype(np.float32)
        notes.add(PROCESSED, f"velocities: point '{velocity}' (units per second) divided by {fps:g} fps")
    elif velocity != "v":
        notes.add(OPTION_WITHOUT_EFFECT, f"--velocity {velocity}: no point attribute '{velocity}' with 3 components")

    material_ids, material_names = _materials(attrs, used, first, where)

    rest = sorted({f"{o} {n}" for (o, n) in attrs if (o, n) not in used})
    if rest:
        notes.add(SKIPPED_DATA, f"skipped attributes: {', '.join(rest)}")
    mesh = MeshData(positions=positions, face_sizes=sizes.astype(np.int32), corners=corners.astype(np.int32),
                    normals=normals, normal_corners=normal_corners, channels=channels,
                    material_ids=material_ids, material_names=material_names, velocities=velocities,
                    up_axis="Y", name=_stem(where), source=where)
    repair_mesh(mesh, notes)
    mesh.validate()
    return mesh


def _materials(attrs: dict[tuple[str, str], _Attribute], used: set[tuple[str, str]], first: np.ndarray,
               where: str) -> tuple[np.ndarray | None, list[str]]:
    """Material ids (in order of first use) from a primitive or detail material-path string."""
    for owner in ("primitive", "detail"):
        for name in MATERIAL_ATTRIBUTES:
            a = attrs.get((owner, name))
            if a is None or a.strings is None or a.values is None:
                continue
            used.add((owner, name))
            idx = np.asarray(a.values[:, 0], np.int64)
            idx = idx[first] if owner == "primitive" else np.full(first.shape[0], idx[0] if idx.size else -1)
            table = [t or "default" for t in a.strings] + ["default"]
            idx = np.where((idx < 0) | (idx >= len(a.strings)), len(a.strings), idx)
            canon = {}
            for k, t in enumerate(table):           # one id per distinct name (the table is small)
                canon.setdefault(t, k)
            idx = np.asarray([canon[t] for t in table], np.int64)[idx]
            uniq, first_use, inverse = np.unique(idx, return_index=True, return_inverse=True)
            order = np.argsort(first_use)            # ids in order of first use
            rank = np.empty(order.shape[0], np.int32)
            rank[order] = np.arange(order.shape[0], dtype=np.int32)
            return rank[inverse.reshape(-1)], [table[int(uniq[k])] for k in order]
    return None, []


def _stem(where: str) -> str:
    name = Path(where).name
    low = name.lower()
    for suffix in sorted(HOUDINI_SUFFIXES, key=len, reverse=True):
        if low.endswith(suffix):
            return name[: -len(suffix)] or name
    return Path(where).stem
