"""Stanford PLY reader (ascii, binary_little_endian, binary_big_endian) returning one polygon
MeshData (polygons kept, not triangulated). Own code on NumPy: fixed-size binary records are one
structured-dtype view; variable-length face lists are one strided view when every face has the
same size (the usual all-triangles or all-quads file), else their record offsets are found with a
vectorised pointer-jumping pass; ASCII bodies are parsed in one pass per element.

What is read:

- ``vertex``: x, y, z (any numeric type); normals nx, ny, nz (-> ``normals``, indexed like the
  positions); colours red/green/blue or diffuse_red/diffuse_green/diffuse_blue (integer types
  scaled by their maximum, e.g. uchar / 255; floats as written; alpha dropped) -> channel "color"
  of kind "color"; UVs from u/v, s/t, texture_u/texture_v or texture_s/texture_t -> channel "uv".
- ``face``: the polygon list ``vertex_indices`` or ``vertex_index`` (or the only integer list);
  per-face ``texcoord`` lists (u v per corner) -> a per-corner channel ("uv", or "texcoord" when
  the vertices have UVs too); face colours -> a "color" channel with one value per face when the
  vertices have none.
- Every other element and property is skipped (walked over correctly in binary files, lists too)
  and noted; comments and obj_info are kept in :class:`PlyHeader`.

Errors are :class:`MeshError`: header problems with the header line, ASCII data problems with the
file line, binary ones with the element name, record index and byte offset (a truncated file, a
negative list count, a face with fewer than 3 corners, an index out of range).
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...diagnostics import Diagnostic
from ...vray.mesh import MapChannel, MeshError, check_input, read_input
from ..codes import ASSUMED, OPTION_WITHOUT_EFFECT, PROCESSED, SKIPPED_DATA, Notes
from ..mesh import MeshData
from ..repair import repair_mesh
from .obj import byte_positions, first_unparsable, parse_numbers, token_starts

__all__ = ["PlyElement", "PlyFile", "PlyHeader", "PlyProperty", "load_ply", "read_ply", "read_ply_header"]

log = logging.getLogger(__name__)

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_UV_NAMES = (("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
_COLOR_NAMES = (("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue"),
                ("r", "g", "b"))
_FACE_LISTS = ("vertex_indices", "vertex_index")
_MAX_HEADER = 1 << 20
_SHORT_RUN = 256            # below this many records per same-size run, stop walking run by run
_JUMP_LEVELS = 5            # pointer jumping: walk every 32nd record, fill in the rest


@dataclass
class PlyProperty:
    """One ``property`` line: a scalar, or a list (``count_type`` set) of ``type`` values."""

    name: str
    type: str                       # NumPy type code without byte order: "f4", "u1", ...
    count_type: str | None = None   # lists only
    line: int = 0                   # header line

    @property
    def is_list(self) -> bool:
        return self.count_type is not None


@dataclass
class PlyElement:
    name: str
    count: int
    properties: list[PlyProperty] = field(default_factory=list)
    line: int = 0

    def property(self, name: str) -> PlyProperty | None:
        for p in self.properties:
            if p.name == name:
                return p
        return None


@dataclass
class PlyHeader:
    format: str                     # "ascii", "binary_little_endian" or "binary_big_endian"
    version: str
    elements: list[PlyElement]
    comments: list[str]
    obj_info: list[str]
    data_offset: int                # where the body starts
    lines: int                      # header lines, "ply" to "end_header"

    def element(self, name: str) -> PlyElement | None:
        for e in self.elements:
            if e.name == name:
                return e
        return None

    @property
    def texture_files(self) -> list[str]:
        """``comment TextureFile <name>`` lines (MeshLab's and others' convention)."""
        return [c.split(None, 1)[1] for c in self.comments
                if c.split(None, 1)[:1] == ["TextureFile"] and len(c.split(None, 1)) > 1]


@dataclass
class PlyFile:
    mesh: MeshData
    header: PlyHeader
    notes: list[Diagnostic] = field(default_factory=list)


def read_ply(path: str | os.PathLike[str], *, notes: Notes | None = None, velocity: str | None = None,
             fps: float = 24.0) -> MeshData:
    """The PLY file's faces as one polygon MeshData (see the module docstring)."""
    return load_ply(path, notes=notes, velocity=velocity, fps=fps).mesh


def read_ply_header(path: str | os.PathLike[str]) -> PlyHeader:
    """Only the header (elements, properties, comments)."""
    where = str(path)
    check_input(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_MAX_HEADER)
    except OSError as exc:
        raise MeshError(f"cannot read the file: {exc.strerror or exc}", where) from None
    return _parse_header(head, where)


def load_ply(path: str | os.PathLike[str], *, notes: Notes | None = None, velocity: str | None = None,
             fps: float = 24.0) -> PlyFile:
    """The mesh, the header and notes about skipped data (also added to ``notes`` and logged);
    a note about an element or a property points at its header line. ``velocity`` names vertex
    properties read as velocities in units per second (``NAMEx NAMEy NAMEz`` or ``NAME_x NAME_y
    NAME_z``), divided by ``fps``."""
    where = str(path)
    data = read_input(path)
    header = _parse_header(data[:_MAX_HEADER], where)
    got = Notes(notes, path=where, log=log)

    wanted = {"vertex", "face"}
    if header.format == "ascii":
        elements = _AsciiBody(data, header, where, got).read(wanted)
    else:
        elements = _BinaryBody(data, header, where).read(wanted)
    mesh = _assemble(header, elements, where, got, velocity, fps)
    return PlyFile(mesh, header, got.diagnostics)


# --------------------------------------------------------------------------------------------
# header

def _parse_header(head: bytes, where: str) -> PlyHeader:
    end = re.search(rb"(?:^|\n)end_header[ \t]*\r?\n", head)
    if not head.startswith(b"ply"):
        raise MeshError("not a PLY file: it must start with 'ply'", where, 1)
    if end is None:
        if re.search(rb"(?:^|\n)end_header[ \t]*\r?$", head):   # header only, no body
            end_at = len(head)
        else:
            raise MeshError("the header has no end_header line", where)
    else:
        end_at = end.end()
    lines = head[:end_at].decode("latin-1").replace("\r", "").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    if lines[0].strip() != "ply":
        raise MeshError("not a PLY file: the first line must be 'ply'", where, 1)
    fmt = version = None
    elements: list[PlyElement] = []
    comments: list[str] = []
    obj_info: list[str] = []
    for number, line in enumerate(lines[1:], 2):
        words = line.split()
        if not words:
            continue
        key = words[0]
        if key == "format":
            if len(words) != 3 or words[1] not in _FORMATS:
                raise MeshError(f"bad format line '{line.strip()}': expected 'format ascii 1.0', "
                                "'format binary_little_endian 1.0' or 'format binary_big_endian 1.0'",
                                where, number)
            fmt, version = words[1], words[2]
        elif key == "comment":
            comments.append(line.split(None, 1)[1].strip() if len(words) > 1 else "")
        elif key == "obj_info":
            obj_info.append(line.split(None, 1)[1].strip() if len(words) > 1 else "")
        elif key == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise MeshError(f"bad element line '{line.strip()}': expected 'element <name> <count>'",
                                where, number)
            elements.append(PlyElement(words[1], int(words[2]), line=number))
        elif key == "property":
            if not elements:
                raise MeshError("a property before any element", where, number)
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _TYPES or words[3] not in _TYPES:
                    raise MeshError(f"bad list property '{line.strip()}': unknown type; expected one of "
                                    f"{', '.join(sorted(_TYPES))}", where, number)
                if _TYPES[words[2]][0] == "f":
                    raise MeshError(f"bad list property '{line.strip()}': the count type must be an "
                                    "integer type", where, number)
                prop = PlyProperty(words[4], _TYPES[words[3]], _TYPES[words[2]], number)
            elif len(words) == 3 and words[1] in _TYPES:
                prop = PlyProperty(words[2], _TYPES[words[1]], None, number)
            else:
                raise MeshError(f"bad property line '{line.strip()}': expected 'property <type> <name>' "
                                "or 'property list <count type> <type> <name>'", where, number)
            elements[-1].properties.append(prop)
        elif key == "end_header":
            break
        else:
            raise MeshError(f"unknown header line '{line.strip()}'", where, number)
    if fmt is None:
        raise MeshError("the header has no format line", where)
    return PlyHeader(fmt, version or "1.0", elements, comments, obj_info, end_at, len(lines))


# --------------------------------------------------------------------------------------------
# bodies: element name -> property name -> array (scalars) or (flat values, counts) (lists)

Values = dict[str, "np.ndarray | tuple[np.ndarray, np.ndarray]"]


class _BinaryBody:
    def __init__(self, data: bytes, header: PlyHeader, where: str) -> None:
        self.data, self.header, self.where = data, header, where
        self.order = _FORMATS[header.format]

    def dt(self, code: str) -> np.dtype:
        return np.dtype(self.order + code)

    def read(self, wanted: set[str]) -> dict[str, Values]:
        out: dict[str, Values] = {}
        offset = self.header.data_offset
        for el in self.header.elements:
            if not wanted.difference(out):
                break                                # nothing needed after this
            if not el.properties:
                if el.count:
                    raise MeshError(f"element '{el.name}' has {el.count} records but no properties",
                                    self.where, el.line)
                continue
            values, offset = self.element(el, offset)
            if el.name in wanted:
                out[el.name] = values
        return out

    def truncated(self, el: PlyElement, record: int) -> MeshError:
        return MeshError(f"the file ends inside element '{el.name}' (record {record} of {el.count})",
                         self.where)

    def element(self, el: PlyElement, offset: int) -> tuple[Values, int]:
        if not any(p.is_list for p in el.properties):
            dtype = self.record_dtype(el, None)
            avail = (len(self.data) - offset) // dtype.itemsize
            if avail < el.count:
                raise self.truncated(el, avail)
            rec = np.frombuffer(self.data, dtype, el.count, offset)
            return {p.name: rec[f"p{i}"] for i, p in enumerate(el.properties)}, offset + dtype.itemsize * el.count
        return self.list_element(el, offset)

    def record_dtype(self, el: PlyElement, counts: list[int] | None) -> np.dtype:
        """Packed record layout; lists with the given per-list counts."""
        fields, k = [], 0
        for i, p in enumerate(el.properties):
            if p.is_list:
                assert counts is not None and p.count_type is not None
                fields.append((f"n{i}", self.dt(p.count_type)))
                fields.append((f"p{i}", self.dt(p.type), (counts[k],)))
                k += 1
            else:
                fields.append((f"p{i}", self.dt(p.type)))
        return np.dtype(fields)

    def counts_at(self, el: PlyElement, offset: int) -> list[int]:
        """The list counts of the record starting at ``offset`` ([] when the file ends first)."""
        out, at = [], offset
        for p in el.properties:
            size = self.dt(p.type).itemsize
            if p.is_list:
                assert p.count_type is not None
                cdt = self.dt(p.count_type)
                if at + cdt.itemsize > len(self.data):
                    return []
                n = int(np.frombuffer(self.data, cdt, 1, at)[0])
                out.append(n)
                at += cdt.itemsize + max(n, 0) * size
            else:
                at += size
        return out

    def check_counts(self, el: PlyElement, record: int, at: int) -> list[int]:
        counts = self.counts_at(el, at)
        if not counts:
            raise self.truncated(el, record)
        if min(counts) < 0:
            raise MeshError(f"element '{el.name}' record {record} (byte {at}): negative list "
                            f"count {min(counts)}", self.where)
        return counts

    def list_element(self, el: PlyElement, offset: int) -> tuple[Values, int]:
        """An element with list properties. Runs of same-size records are read with one strided
        view each (the whole element when every face has the same size); when runs get short,
        the record offsets of the rest come from pointer jumping and the values from gathers."""
        views: list[tuple[np.ndarray, list[int]]] = []
        starts: np.ndarray | None = None
        n_done, at, window = 0, offset, 4096
        while n_done < el.count:
            counts = self.check_counts(el, n_done, at)
            dtype = self.record_dtype(el, counts)
            n = min(el.count - n_done, (len(self.data) - at) // dtype.itemsize, window)
            if n == 0:
                raise self.truncated(el, n_done)
            rec = np.frombuffer(self.data, dtype, n, at)
            same = np.ones(n, bool)
            k = 0
            for i, p in enumerate(el.properties):
                if p.is_list:
                    same &= rec[f"n{i}"] == counts[k]
                    k += 1
            run = n if same.all() else int(np.argmin(same))
            window = max(4096, 4 * run)              # look ahead further while runs are long
            if views and views[-1][1] == counts:     # the previous window ended mid-run
                prev = views.pop()[0]
                rec = np.frombuffer(self.data, dtype, len(prev) + run, at - dtype.itemsize * len(prev))
                views.append((rec, counts))
            else:
                views.append((rec[:run], counts))
            n_done += run
            at += dtype.itemsize * run
            if run < _SHORT_RUN and n_done < el.count:
                starts, at = self.jump(el, at, el.count - n_done, n_done)
                break
        out: Values = {}
        parts: list[Values] = [self.from_view(el, rec, counts) for rec, counts in views]
        if starts is not None:
            parts.append(self.gather(el, starts, n_done))
        for i, p in enumerate(el.properties):
            if p.is_list:
                flat = np.concatenate([part[p.name][0] for part in parts])  # type: ignore[index]
                cnt = np.concatenate([part[p.name][1] for part in parts])   # type: ignore[index]
                out[p.name] = (flat, cnt)
            else:
                out[p.name] = np.concatenate([part[p.name] for part in parts])  # type: ignore[arg-type]
        return out, at

    def from_view(self, el: PlyElement, rec: np.ndarray, counts: list[int]) -> Values:
        out: Values = {}
        k = 0
        for i, p in enumerate(el.properties):
            if p.is_list:
                out[p.name] = (rec[f"p{i}"].reshape(-1), np.full(len(rec), counts[k], np.int64))
                k += 1
            else:
                out[p.name] = rec[f"p{i}"]
        return out

    def jump(self, el: PlyElement, offset: int, count: int, first: int) -> tuple[np.ndarray, int]:
        """Offsets of ``count`` records from ``offset``: the would-be next record of every byte
        position (``succ``), then ``succ`` composed 2**_JUMP_LEVELS times by doubling, a short walk
        over that to every 2**_JUMP_LEVELS-th record, and the records in between filled in by
        ``succ`` for all of them at once."""
        n = len(self.data) - offset
        sink = n + 1                                 # n: a record ending exactly at the end of file
        succ = np.arange(n, dtype=np.int64)
        bad = np.zeros(n, bool)
        tables: dict[str, np.ndarray] = {}
        for p in el.properties:
            size = self.dt(p.type).itemsize
            if p.is_list:
                assert p.count_type is not None
                cdt = self.dt(p.count_type)
                if p.count_type not in tables:
                    tables[p.count_type] = _every_offset(self.data, offset, n, cdt)
                c = tables[p.count_type][np.minimum(succ, n - 1)]
                bad |= (succ + cdt.itemsize > n) | (c < 0)
                c[bad] = 0
                c *= size
                c += cdt.itemsize
                succ += c
                del c
            else:
                succ += size
        bad |= succ > n
        succ[bad] = sink
        del bad, tables
        succ = np.append(succ, [sink, sink])         # from the end of file and from the sink: sink
        step = 1 << _JUMP_LEVELS
        far = succ
        for _ in range(_JUMP_LEVELS):
            far = far[far]                           # succ composed 2, 4, ... step times
        coarse = np.empty((count + step - 1) // step, np.int64)
        at = 0
        for i in range(coarse.size):                 # count / step scalar steps
            coarse[i] = at
            at = int(far[at])
        del far
        block = np.empty((coarse.size, step), np.int64)
        block[:, 0] = coarse
        for j in range(1, step):
            block[:, j] = succ[block[:, j - 1]]
        chain = block.reshape(-1)[:count]
        hit = chain >= n                             # a record that would start at or past the end
        end = sink if hit.any() else int(succ[chain[-1]])
        if end == sink:
            i = count - 1
            if hit.any():
                h = int(np.argmax(hit))
                if chain[h] == n:                    # the previous record ended at the end of file
                    raise self.truncated(el, first + h)
                i = h - 1                            # the previous record cannot be read
            self.check_counts(el, first + i, offset + int(chain[i]))
            raise self.truncated(el, first + i)
        return chain + offset, offset + end

    def gather(self, el: PlyElement, starts: np.ndarray, first: int) -> Values:
        """Every property of the records at these byte offsets."""
        out: Values = {}
        at = starts.copy()
        for p in el.properties:
            dt = self.dt(p.type)
            if p.is_list:
                assert p.count_type is not None
                cdt = self.dt(p.count_type)
                counts = _read_at(self.data, at, cdt).astype(np.int64)
                at += cdt.itemsize
                flat = _read_at(self.data, _ragged(at, counts, dt.itemsize), dt)
                out[p.name] = (flat, counts)
                at += counts * dt.itemsize
            else:
                out[p.name] = _read_at(self.data, at, dt)
                at += dt.itemsize
        return out


def _read_at(data: bytes, offsets: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Values of ``dtype`` starting at arbitrary byte offsets (one gather per alignment)."""
    size = dtype.itemsize
    out = np.empty(offsets.shape, dtype)
    if offsets.size == 0:
        return out
    if size == 1:
        return np.frombuffer(data, dtype)[offsets]
    residue = offsets % size
    for r in np.unique(residue).tolist():
        sel = residue == r
        view = np.frombuffer(data, dtype, (len(data) - r) // size, r)
        out[sel] = view[(offsets[sel] - r) // size]
    return out


def _every_offset(data: bytes, offset: int, n: int, dtype: np.dtype) -> np.ndarray:
    """The ``dtype`` value starting at each of the ``n`` byte positions from ``offset`` (as int64;
    -1 where it would run past the end)."""
    size = dtype.itemsize
    out = np.full(n, -1, np.int64)
    for r in range(size):
        count = (len(data) - offset - r) // size
        if count > 0:
            out[r::size][:count] = np.frombuffer(data, dtype, count, offset + r)
    return out


def _ragged(starts: np.ndarray, counts: np.ndarray, step: int) -> np.ndarray:
    """Offsets of the items of each list: starts[i] + step * (0 .. counts[i]-1), concatenated."""
    total = int(counts.sum())
    first = np.zeros(counts.shape, np.int64)
    np.cumsum(counts[:-1], out=first[1:])
    local = np.arange(total, dtype=np.int64) - np.repeat(first, counts)
    return np.repeat(starts, counts) + local * step


class _AsciiBody:
    """One record per line (blank lines skipped); one number parse per element."""

    def __init__(self, data: bytes, header: PlyHeader, where: str, notes: Notes | None = None) -> None:
        self.data, self.header, self.where = data, header, where
        self.notes = notes

    def read(self, wanted: set[str]) -> dict[str, Values]:
        body = self.data[self.header.data_offset:]
        if not body.endswith(b"\n"):
            body += b"\n"
        if b"\r" in body:
            body = body.replace(b"\r", b" ")
        a = np.frombuffer(body, np.uint8)
        nl = byte_positions(a, 10)
        starts = np.zeros(nl.size, np.int64)
        starts[1:] = nl[:-1] + 1
        tok = token_starts(a)
        first_tok = np.searchsorted(tok, starts)
        ntok = np.diff(first_tok, append=tok.size)
        keep = np.flatnonzero(ntok > 0)              # skip blank lines
        self.body, self.line_of = body, keep         # record row -> body line
        starts, ntok, first_tok = starts[keep], ntok[keep], first_tok[keep]
        out: dict[str, Values] = {}
        row = 0
        for el in self.header.elements:
            if not wanted.difference(out):
                break
            if row + el.count > len(keep):
                raise MeshError(f"the file ends inside element '{el.name}': {len(keep) - row} of "
                                f"{el.count} records", self.where, self.file_line(len(keep) - 1)
                                if len(keep) else None)
            if el.name in wanted:
                out[el.name] = self.element(el, row, starts[row:row + el.count], ntok[row:row + el.count],
                                            first_tok[row:row + el.count])
            row += el.count
        return out

    def file_line(self, record_row: int) -> int:
        return self.header.lines + int(self.line_of[record_row]) + 1

    def element(self, el: PlyElement, row: int, starts: np.ndarray, ntok: np.ndarray,
                first_tok: np.ndarray) -> Values:
        if el.count == 0:
            return {p.name: (np.zeros(0), np.zeros(0, np.int64)) if p.is_list else np.zeros(0)
                    for p in el.properties}
        lo = int(starts[0])
        hi = self.body.find(b"\n", int(starts[-1])) + 1
        text = self.body[lo:hi]
        is_int = all(p.type[0] != "f" for p in el.properties)
        dtype = np.int64 if is_int else np.float64
        vals = parse_numbers(text, dtype, int(ntok.sum()))
        if vals is None and is_int:      # values past the declared ones may be floats (VCGLIB's texcoords)
            vals = parse_numbers(text, np.float64, int(ntok.sum()))
        if vals is None:
            self.bad_number(el, row, starts - lo, ntok, text, dtype)
        assert vals is not None
        base = first_tok - first_tok[0]              # each record's first number in vals
        out: Values = {}
        at = base.copy()
        for p in el.properties:
            if p.is_list:
                counts_f = vals[np.minimum(at, vals.size - 1)]
                counts = counts_f.astype(np.int64)
                short = at >= base + ntok
                bad = short | (counts != counts_f) | (counts < 0)
                if bad.any():
                    r = int(np.argmax(bad))
                    raise MeshError(f"element '{el.name}' record {r}: the list count of '{p.name}' is "
                                    "missing or not a non-negative integer", self.where,
                                    self.file_line(row + r))
                at += 1
                over = at + counts > base + ntok
                if over.any():
                    r = int(np.argmax(over))
                    raise MeshError(f"element '{el.name}' record {r}: '{p.name}' has {int(counts[r])} "
                                    f"values but the line has fewer", self.where, self.file_line(row + r))
                flat = vals[_ragged(at, counts, 1)]
                out[p.name] = (self.typed(flat, p, el, row, base, counts), counts)
                at += counts
            else:
                short = at >= base + ntok
                if short.any():
                    r = int(np.argmax(short))
                    raise MeshError(f"element '{el.name}' record {r}: '{p.name}' is missing (the line "
                                    f"has {int(ntok[r])} values)", self.where, self.file_line(row + r))
                out[p.name] = self.typed(vals[at], p, el, row, base, None)
                at += 1
        extra = at != base + ntok
        if extra.any():
            r = int(np.argmax(extra))
            problem = (f"element '{el.name}': {int(extra.sum())} record(s) with values beyond the header's "
                       f"properties (first: record {r} on line {self.file_line(row + r)}, {int(ntok[r])} values, "
                       f"expected {int(at[r] - base[r])})")
            if self.notes is None:
                raise MeshError(problem, self.where, self.file_line(row + r))
            self.notes.repair(problem, "the extra values are ignored", self.file_line(row + r))
        return out

    def typed(self, values: np.ndarray, p: PlyProperty, el: PlyElement, row: int, base: np.ndarray,
              counts: np.ndarray | None) -> np.ndarray:
        if p.type[0] == "f" or values.dtype.kind == "i":
            return values
        frac = values != np.floor(values)
        if frac.any():
            k = int(np.argmax(frac))
            r = k if counts is None else int(np.searchsorted(np.cumsum(counts), k, side="right"))
            raise MeshError(f"element '{el.name}' record {r}: '{p.name}' must be an integer, got "
                            f"{float(values[k]):g}", self.where, self.file_line(row + r))
        return values.astype(np.int64)

    def bad_number(self, el: PlyElement, row: int, ls: np.ndarray, ntok: np.ndarray, text: bytes,
                   dtype: type) -> None:
        lo = first_unparsable(text, ls, ntok, dtype)
        end = ls[lo + 1] if lo + 1 < len(ls) else len(text)
        line = text[ls[lo]:end].decode("latin-1").strip()
        want = "integers" if dtype is np.int64 else "numbers"
        raise MeshError(f"element '{el.name}' record {lo}: '{line[:80]}': expected {want}",
                        self.where, self.file_line(row + lo))


# --------------------------------------------------------------------------------------------
# mesh

def _assemble(header: PlyHeader, elements: dict[str, Values], where: str, notes: Notes,
              velocity: str | None = None, fps: float = 24.0) -> MeshData:
    vel, fel = header.element("vertex"), header.element("face")
    if vel is None:
        raise MeshError("no 'vertex' element in the header", where)
    vert = elements["vertex"]
    used: set[str] = set()

    def columns(names: tuple[str, ...], el: PlyElement, data: Values) -> np.ndarray | None:
        props = [el.property(n) for n in names]
        if any(p is None or p.is_list for p in props):
            return None
        used.update(names)
        return np.stack([np.asarray(data[n], dtype=np.float64) for n in names], axis=1)

    xyz = columns(("x", "y", "z"), vel, vert)
    if xyz is None:
        raise MeshError("the vertex element has no scalar x, y, z properties", where, vel.line)
    positions = xyz.astype(np.float32)
    n_vert = len(positions)
    if fel is None or fel.count == 0:
        raise MeshError("no faces ('face' element): only polygon meshes are read", where)
    face = elements["face"]
    skipped = [e for e in header.elements if e.name not in ("vertex", "face")]
    if skipped:
        notes.add(SKIPPED_DATA, f"skipped elements: {', '.join(e.name for e in skipped)}", skipped[0].line)

    list_prop = next((fel.property(n) for n in _FACE_LISTS if fel.property(n) is not None), None)
    if list_prop is None:
        int_lists = [p for p in fel.properties if p.is_list and p.type[0] != "f"]
        if len(int_lists) != 1:
            raise MeshError("the face element has no vertex_indices (or vertex_index) list", where, fel.line)
        list_prop = int_lists[0]
        notes.add(ASSUMED, f"face list '{list_prop.name}' read as the vertex indices", list_prop.line)
    if not list_prop.is_list:
        raise MeshError(f"face property '{list_prop.name}' must be a list", where, list_prop.line)
    flat, sizes = face[list_prop.name]  # type: ignore[misc]
    flat = np.asarray(flat)
    if flat.size and (int(flat.min()) < 0 or int(flat.max()) >= n_vert):
        c = int(np.argmax((flat < 0) | (flat >= n_vert)))
        k = int(np.searchsorted(np.cumsum(sizes), c, side="right"))
        raise MeshError(f"face {k} refers to vertex {int(flat[c])}, but there are {n_vert} vertices",
                        where)
    corners = flat.astype(np.int32)
    face_sizes = sizes.astype(np.int32)

    normals = normal_corners = None
    nrm = columns(("nx", "ny", "nz"), vel, vert)
    if nrm is not None:
        normals, normal_corners = nrm.astype(np.float32), corners.copy()

    channels: list[MapChannel] = []
    for names in _UV_NAMES:
        uv = columns(names, vel, vert)
        if uv is not None:
            values = np.zeros((n_vert, 3), np.float32)
            values[:, :2] = uv
            channels.append(MapChannel("uv", values, corners.copy(), "uv"))
            break
    tex = fel.property("texcoord")
    if tex is not None and tex.is_list:
        used.add("texcoord")
        tflat, tcounts = face["texcoord"]  # type: ignore[misc]
        if not np.array_equal(tcounts, 2 * sizes):
            k = int(np.argmax(tcounts != 2 * sizes))
            notes.repair(f"face {k}: texcoord has {int(tcounts[k])} values for {int(sizes[k])} corners (expected u v "
                         f"per corner; {int((tcounts != 2 * sizes).sum())} faces like it)", "texcoord dropped",
                         tex.line)
        else:
            values = np.zeros((len(corners), 3), np.float32)
            values[:, :2] = np.asarray(tflat, np.float64).reshape(-1, 2)
            channels.append(MapChannel("texcoord" if channels else "uv", values,
                                       np.arange(len(corners), dtype=np.int32), "uv"))
    vcol = _colors(vel, vert, used)
    if vcol is not None:
        channels.append(MapChannel("color", vcol, corners.copy(), "color"))
    else:
        fcol = _colors(fel, face, used)
        if fcol is not None:
            per_face = np.repeat(np.arange(len(sizes), dtype=np.int32), sizes)
            channels.append(MapChannel("color", fcol, per_face, "color"))
    material_ids, material_names = _materials(header, fel, face, len(sizes), used)
    velocities = None
    if velocity:
        for names in ((f"{velocity}x", f"{velocity}y", f"{velocity}z"), (f"{velocity}_x", f"{velocity}_y", f"{velocity}_z")):
            got = columns(names, vel, vert) if all(vel.property(n) is not None for n in names) else None
            if got is not None:
                velocities = (got / float(fps)).astype(np.float32)
                notes.add(PROCESSED, f"velocities: vertex properties {' '.join(names)} (units per second) divided "
                          f"by {fps:g} fps")
                break
        else:
            notes.add(OPTION_WITHOUT_EFFECT, f"--velocity {velocity}: no vertex properties {velocity}x {velocity}y "
                      f"{velocity}z (or {velocity}_x ...)")
    used.update(("alpha", "diffuse_alpha", "a"))
    used.add(list_prop.name)
    for el in (vel, fel):
        rest = [p for p in el.properties if p.name not in used]
        if rest:
            notes.add(SKIPPED_DATA, f"skipped {el.name} properties: {', '.join(p.name for p in rest)}", rest[0].line)
    mesh = MeshData(positions=positions, face_sizes=face_sizes, corners=corners, normals=normals,
                    normal_corners=normal_corners, channels=channels, name=Path(where).stem,
                    source=where)
    if material_ids is not None:
        mesh.material_ids, mesh.material_names = material_ids, material_names
    mesh.velocities = velocities
    repair_mesh(mesh, notes)
    if mesh.face_count == 0:
        raise MeshError("no face has 3 or more corners", where, fel.line)
    mesh.validate()
    return mesh


def _colors(el: PlyElement, data: Values, used: set[str]) -> np.ndarray | None:
    for names in _COLOR_NAMES:
        props = [el.property(n) for n in names]
        if any(p is None or p.is_list for p in props):
            continue
        used.update(names)
        cols = []
        for p in props:
            assert p is not None
            v = np.asarray(data[p.name], dtype=np.float64)
            if p.type[0] in "iu":
                v = v / float(np.iinfo(np.dtype(p.type)).max)
            cols.append(v)
        return np.stack(cols, axis=1).astype(np.float32)
    return None


MATERIAL_PROPERTY = "material_index"
MATERIAL_COMMENT = "material"


def _materials(header: PlyHeader, fel: PlyElement, face: Values, n_faces: int,
               used: set[str]) -> tuple[np.ndarray | None, list[str]]:
    """Per-face material ids from a scalar ``material_index`` face property, named by the header's
    ``comment material <index> <name>`` lines (what vrtool writes; unnamed ids are
    ``material_<id>``)."""
    prop = fel.property(MATERIAL_PROPERTY)
    if prop is None or prop.is_list:
        return None, []
    used.add(MATERIAL_PROPERTY)
    ids = np.asarray(face[MATERIAL_PROPERTY]).astype(np.int64)
    if ids.size != n_faces or (ids.size and int(ids.min()) < 0):
        return None, []
    named: dict[int, str] = {}
    for c in header.comments:
        words = c.split(None, 2)
        if len(words) == 3 and words[0] == MATERIAL_COMMENT and words[1].isdigit():
            named[int(words[1])] = words[2]
    top = int(ids.max()) + 1 if ids.size else 0
    top = max(top, max(named, default=-1) + 1)
    return ids.astype(np.int32), [named.get(i, f"material_{i}") for i in range(top)]
