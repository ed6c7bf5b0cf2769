"""Wavefront OBJ reader: the whole file as one polygon MeshData (polygons kept, not triangulated),
with its groups, objects and .mtl materials on the side (:func:`load_obj`; :func:`read_obj` is
just the mesh, :func:`read_obj_materials` just the materials). Vectorised: the file is read as
bytes in pieces of about :data:`CHUNK_BYTES` that end at a line end no ``\\`` continues; in each
piece lines are classified by their first bytes with NumPy, each kind's lines are gathered into
one buffer (a slice per run of same-kind lines) and parsed in one pass (``np.loadtxt`` for
``v``/``vt``/``vn``, ``np.fromstring`` for the face indices, whose corner forms come from the byte
before each number), so there is no Python loop per line. The pieces' arrays (float32 values,
int32 indices) are joined once at the end, so the peak memory is the mesh plus a few times the
piece size, not a multiple of the file. Relative indices are resolved in their piece (the counts
of the pieces before are known); positive ones, which may point forward, are checked against the
file's counts at the end. The result does not depend on the piece size; with several errors in
a file, the one reported is the first of the first piece that has one (vertex lines before face
lines within a piece; out-of-range indices last). About 4x faster than trimesh on a 1M-triangle
OBJ with vt and vn (``bench/convert_readers.py``).

What is read, and how:

- ``v x y z`` (``w`` ignored), ``v x y z r g b`` (a "color" channel, kind "color", indexed like
  the positions; ``v x y z r g b a``: alpha dropped). Vertices without a colour in a file where
  others have one are white, with a note.
- ``vt u [v [w]]`` -> channel "uv" (missing v and w are 0); ``vn`` -> normals. Both per corner,
  as written (nothing welded). Faces are any n-gon with ``v``, ``v/vt``, ``v//vn`` and
  ``v/vt/vn`` corners, mixed freely; negative indices count back from the latest element.
- Missing or partial UVs/normals: no ``vt`` on any corner -> no UV channel. Some corners with and
  some without -> the corners without point at one extra UV (0, 0, 0) appended to the channel's
  values (MeshData has no "no UV" index). Likewise corners without ``vn`` get their face's flat
  (Newell) normal, appended to ``normals``. Both add a note.
- ``usemtl`` -> material ids 0, 1, ... in order of the first ``usemtl`` of each name, names in
  ``material_names``; faces before the first ``usemtl`` get a material named "default". No
  ``usemtl`` at all: ``material_ids`` is None.
- ``s N`` / ``s off`` / ``s 0`` -> ``smoothing_groups`` (N as written, off = 0; faces before the
  first ``s`` are 0). No ``s`` at all: None.
- ``o`` / ``g``: :func:`load_obj` returns per-face object and group ids (-1 before the first
  statement) with the name lists (a ``g a b`` line is one group named "a b"; an empty name is
  "default"); ``MeshData.name`` is the first ``o`` name, else the first ``g`` name, else the
  file's stem.
- ``mtllib``: the .mtl files (relative to the OBJ's folder; several per line, or one name with
  spaces when that file exists) are read into :class:`MaterialInfo` (Kd, map_Kd, Ns, d/Tr and
  the other statements raw). A missing or broken .mtl is a note, not an error: the geometry is
  still good.
- ``\\`` line continuations, ``#`` comments (whole-line and trailing), CRLF (and old-Mac CR), a
  UTF-8 BOM, leading whitespace, blank lines. ``l``/``p`` elements, free-form geometry and
  unknown statements are skipped with a note.

Repairs (VRC15 notes with the first line and the count; errors under ``--strict``): faces whose
``vt`` (or ``vn``) indices point past the file's texture coordinates (normals), or at 0, lose
that attribute (the UVs or normals are dropped); faces with fewer than 3 corners (``f 1// 2//``)
are dropped; NaN/inf in vertex colours and UVs become 0, in normals drop the normals; a vertex
with a NaN/inf coordinate that no face uses is set to 0.

Errors are :class:`MeshError` with the file's line number: a malformed number, a wrong count of
numbers, a malformed corner (``1 /2``, ``1///2``, ``1/2/3/4``), a vertex index of 0 or out of
range (positive indices may refer to elements defined later in the file; negative ones only to
those before the face), a face using a vertex with a NaN/inf coordinate.
"""

from __future__ import annotations

import io
import logging
import os
import re
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...diagnostics import Diagnostic
from ...vray.mesh import MapChannel, MeshError, check_input, read_input
from ..codes import FILLED_IN, MATERIAL_LIBRARY, SKIPPED_DATA, SKIPPED_GEOMETRY, UNUSED_DATA, Notes, file_loc
from ..mesh import MeshData
from ..repair import drop_faces, repair_mesh

__all__ = ["CHUNK_BYTES", "MaterialInfo", "ObjFile", "load_obj", "read_mtl", "read_obj", "read_obj_materials"]

log = logging.getLogger(__name__)

# line kinds
_EMPTY, _V, _VT, _VN, _F, _OTHER = 0, 1, 2, 3, 4, 5
_SP, _TAB, _NL, _HASH, _SLASH = 32, 9, 10, 35, 47
_PLURAL = {"vertex": "vertices", "texture coordinate": "texture coordinates", "normal": "normals"}
_MAX_SLICED_RUNS = 100_000      # above this many runs of lines, gather bytes with a mask instead
_FACE_TABLE = bytes.maketrans(b"/f", b"  ")
_CONTINUATION = re.compile(rb"\\[ \t]*\n")
_OFF = re.compile(rb"(?<!\S)off(?!\S)")
_CONTROL = re.compile(rb"[\x00-\x08\x0e-\x1f\x7f]")
_NAMED_KEYS = (b"usemtl", b"mtllib", b"o", b"g", b"s")
# statements that carry nothing MeshData can hold; skipped with a note
_FREEFORM = {b"vp", b"cstype", b"deg", b"bmat", b"step", b"curv", b"curv2", b"surf", b"parm",
             b"trim", b"hole", b"scrv", b"sp", b"end", b"con", b"mg", b"bevel", b"c_interp",
             b"d_interp", b"lod", b"usemap", b"maplib", b"shadow_obj", b"trace_obj", b"ctech",
             b"stech", b"call", b"csh", b"l", b"p"}


@dataclass
class MaterialInfo:
    """One ``newmtl`` of a .mtl file: the few parameters the vrscene writer uses, the rest raw."""

    name: str
    diffuse: tuple[float, float, float] | None = None   # Kd, linear 0..1 as written
    diffuse_map: str | None = None                      # map_Kd file name as written (options removed)
    shininess: float | None = None                      # Ns (0..1000)
    opacity: float | None = None                        # d, or 1 - Tr when only Tr is given
    source: str | None = None                           # the .mtl file
    line: int | None = None                             # line of its newmtl
    params: dict[str, str] = field(default_factory=dict)   # every other statement: key -> rest of line

    @property
    def diffuse_map_path(self) -> Path | None:
        """``diffuse_map`` resolved against the .mtl file's folder."""
        if self.diffuse_map is None:
            return None
        base = Path(self.source).parent if self.source else Path(".")
        return base / self.diffuse_map.replace("\\", os.sep)


@dataclass
class ObjFile:
    """Everything :func:`load_obj` reads: the mesh plus what MeshData has no place for."""

    mesh: MeshData
    object_names: list[str]          # ``o`` names, first appearance order
    object_ids: np.ndarray           # (F,) int32 into object_names, -1 before the first ``o``
    group_names: list[str]           # ``g`` names, first appearance order
    group_ids: np.ndarray            # (F,) int32 into group_names, -1 before the first ``g``
    mtllibs: list[str]               # .mtl paths named by ``mtllib`` (resolved), found or not
    materials: list[MaterialInfo]    # from those .mtl files, in file order
    face_lines: np.ndarray           # (F,) int64: the file line of each face, for messages
    notes: list[Diagnostic] = field(default_factory=list)

    def material(self, name: str) -> MaterialInfo | None:
        """The last-defined .mtl material called ``name`` (as renderers resolve duplicates)."""
        found = None
        for m in self.materials:
            if m.name == name:
                found = m
        return found


def read_obj(path: str | os.PathLike[str], *, notes: Notes | None = None, chunk_bytes: int | None = None,
             progress: Callable[[int, int], None] | None = None) -> MeshData:
    """The OBJ file as one polygon MeshData (see the module docstring for what is kept)."""
    return load_obj(path, notes=notes, chunk_bytes=chunk_bytes, progress=progress).mesh


def load_obj(path: str | os.PathLike[str], *, notes: Notes | None = None, chunk_bytes: int | None = None,
             progress: Callable[[int, int], None] | None = None) -> ObjFile:
    """Read an OBJ file: the mesh, its per-face objects and groups, and its .mtl materials. Notes
    about skipped or filled-in data are added to ``notes`` (and logged).

    The text is parsed ``chunk_bytes`` at a time (whole logical lines; default
    :data:`CHUNK_BYTES`); the result does not depend on it. ``progress(bytes_read, file_size)`` is
    called after each chunk, the last time with both equal."""
    return _Reader(str(path), notes, chunk_bytes or CHUNK_BYTES, progress).read()


# --------------------------------------------------------------------------------------------
# the reader: the file in pieces of whole logical lines, each parsed by a _Chunk; the pieces'
# arrays are appended to lists and joined once at the end

CHUNK_BYTES = 4 << 20        # text parsed at a time: the parse's temporaries are about 6x this
_BAD = 2**31 - 1             # a corner index that can never be valid (0, or before the first element)
_BLANKS = b" \t\r"


def _cut(buf: bytes) -> int:
    """Length of the longest prefix of ``buf`` made of whole logical lines: it ends with a newline
    that no ``\\`` continues (0 when there is none)."""
    i = buf.rfind(b"\n")
    while i >= 0:
        j = i - 1
        while j >= 0 and buf[j] in _BLANKS:
            j -= 1
        if j < 0 or buf[j] != 0x5C:          # not a backslash: the line ends here
            return i + 1
        i = buf.rfind(b"\n", 0, j)
    return 0


def _cr_line_ends(fh: Any) -> bool:
    """Whether the file ends its lines with CR only (old Mac): it has a CR and no LF at all.
    Reads until the first LF (a few bytes for most files), then rewinds."""
    has_cr, size = False, 1 << 16
    while block := fh.read(size):
        if b"\n" in block:
            has_cr = False
            break
        has_cr = has_cr or b"\r" in block
        size = 1 << 24
    fh.seek(0)
    return has_cr


def _line_end(buf: bytes, start: int) -> int:
    """End (after its newline) of the logical line that starts at ``start``."""
    i = buf.find(b"\n", start)
    while i >= 0:
        j = i - 1
        while j >= start and buf[j] in _BLANKS:
            j -= 1
        if j < start or buf[j] != 0x5C:
            return i + 1
        i = buf.find(b"\n", i + 1)
    return len(buf)


@dataclass
class _Statements:
    """One statement key (usemtl, s, o, g) over the chunks read so far."""

    count: int = 0                                             # statements so far
    values: list = field(default_factory=list)                # per chunk: names (bytes) or s values
    per_face: list = field(default_factory=list)              # per chunk: (F_chunk,) int32 or an int


class _Reader:
    """The whole file: splits it into pieces, keeps what each piece gives, assembles the mesh."""

    def __init__(self, path: str, notes: Notes | None, chunk_bytes: int,
                 progress: Callable[[int, int], None] | None) -> None:
        self.path = path
        self.notes = Notes(notes, path=path, log=log)
        self.chunk_bytes = max(1, int(chunk_bytes))
        self.progress = progress
        self.cr_mode = False                                   # old-Mac file: CR ends lines
        self.count = {_V: 0, _VT: 0, _VN: 0}                   # elements in the chunks so far
        self.n_faces = 0
        self.n_corners = 0
        self.parts: dict[str, list] = {k: [] for k in ("pos", "col", "uv", "vn", "sizes", "v", "t", "n", "lines")}
        self.no_colour = 0                                     # vertices without a colour, all pieces
        self.stmts = {key: _Statements() for key in (b"usemtl", b"s", b"o", b"g")}
        self.mtllib: list[tuple[str, int]] = []
        self.skipped: dict[bytes, int] = {}                    # statement word -> first file line
        self.bad: dict[int, dict[int, tuple[int, int, str, int]]] = {_V: {}, _VT: {}, _VN: {}}
        self.chunk_vertices: list[int] = []                   # per chunk: v lines, faces, corners
        self.chunk_faces: list[int] = []
        self.chunk_corners: list[int] = []
        # non-finite values: key -> [count, first file line, [(vertex index, line), ...] (positions)]
        self.nonfinite: dict[str, list] = {}

    # ---- the pieces ------------------------------------------------------------------------

    def read(self) -> ObjFile:
        check_input(self.path)
        try:
            fh = open(self.path, "rb")
        except OSError as exc:
            raise MeshError(f"cannot read the file: {exc.strerror or exc}", self.path) from None
        with fh:
            size = os.fstat(fh.fileno()).st_size
            done = 0
            for piece, first_line, first in self._pieces(fh):
                _Chunk(self, piece, first_line, first).parse()
                done += len(piece)
                if self.progress is not None:
                    self.progress(min(done, size), size)
            if self.progress is not None and done < size:
                self.progress(size, size)
        return self._assemble()

    def _pieces(self, fh) -> Iterator[tuple[bytes, int, bool]]:
        """(piece of whole logical lines, its first file line, whether it starts the file)."""
        self.cr_mode = _cr_line_ends(fh)
        data = fh.read(self.chunk_bytes)
        buf, line, first = b"", 1, True
        while True:
            if self.cr_mode:
                data = data.replace(b"\r", b"\n")
            if not data:
                if buf:
                    yield buf, line, first
                return
            buf = buf + data if buf else data
            cut = _cut(buf)
            if cut:
                piece, buf = buf[:cut], buf[cut:]
                yield piece, line, first
                line += piece.count(b"\n")
                first = False
                del piece
            data = fh.read(self.chunk_bytes)

    # ---- what the chunks give ----------------------------------------------------------------

    def record_bad(self, kind: int, corner: int, raw: int, line: int, text: str, before: int) -> None:
        """The first invalid index of a chunk (the message needs its line, which is gone later)."""
        self.bad[kind].setdefault(corner, (raw, line, text, before))

    def add_statements(self, key: bytes, values: Any, n_values: int, per_face: np.ndarray | None) -> None:
        st = self.stmts[key]
        if n_values:
            st.values.append(values)
        st.per_face.append(per_face if per_face is not None else st.count - 1)
        st.count += n_values

    def _per_face(self, key: bytes) -> np.ndarray | None:
        """(F,) int32: the index of the statement in force at each face (-1 before the first)."""
        st = self.stmts[key]
        if st.count == 0:
            return None
        out = np.empty(self.n_faces, np.int32)
        at = 0
        for part, n in zip(st.per_face, self.chunk_faces):
            out[at:at + n] = part
            at += n
        st.per_face = []
        return out

    # ---- assembly ----------------------------------------------------------------------------

    def _cat(self, key: str, n_rows: list[int] | None = None, fill: Any = None, width: int = 0) -> np.ndarray | None:
        """The chunks' arrays of ``key`` joined (and dropped from the lists); chunks without one
        get ``fill`` rows (no rows without ``n_rows``); None when no chunk had one."""
        parts = self.parts[key]
        if all(p is None for p in parts):
            self.parts[key] = []
            return None
        if n_rows is None:
            parts = [p for p in parts if p is not None]
        else:
            for i, p in enumerate(parts):
                if p is None:
                    parts[i] = np.full((n_rows[i], width) if width else n_rows[i], fill,
                                       np.float32 if width else np.int32)
        out = np.concatenate(parts) if len(parts) > 1 else parts[0]
        self.parts[key] = []
        return out

    def _text_at(self, line: int) -> str:
        """The text of the logical line starting at file line ``line``, as messages show it (error
        path only: the file is read again)."""
        raw = Path(self.path).read_bytes()
        if self.cr_mode:
            raw = raw.replace(b"\r", b"\n")
        start = 0
        if line > 1:
            start = int(byte_positions(np.frombuffer(raw, np.uint8), _NL)[line - 2]) + 1
        end = _line_end(raw, start)
        return _Chunk(self, raw[start:end], line, start == 0).line_text(0)

    def _check_indices(self, idx: np.ndarray | None, count: int, kind: int, what: str,
                       face_starts: np.ndarray, face_lines: np.ndarray) -> tuple[str, int] | None:
        """None when every index is below ``count`` (the file's number of elements); else the
        first bad corner's message (as the one-piece parse words it) and line. Vertex indices
        raise it as a MeshError (no honest repair)."""
        if idx is None or idx.size == 0 or int(idx.max()) < count:
            return None
        k = int(np.argmax(idx >= count))
        rec = self.bad[kind].get(k)
        if rec is not None:
            raw, line, text, before = rec
        else:
            face = int(np.searchsorted(face_starts, k, side="right") - 1)
            raw, line, before = int(idx[k]) + 1, int(face_lines[face]), 0
            text = self._text_at(line)
        if raw == 0:
            why = "OBJ indices start at 1 (0 is not an index)"
        elif raw < 0:
            why = f"only {before} {_PLURAL[what]} are defined before this line"
        else:
            why = f"the file has {count} {_PLURAL[what]}"
        message = f"face '{text}' refers to {what} {raw}: {why}"
        if kind == _V:
            raise MeshError(message, self.path, line)
        return message, line

    def _repair_indices(self, idx: np.ndarray | None, count: int, kind: int, what: str, face_starts: np.ndarray,
                        face_lines: np.ndarray) -> bool:
        """Whether the vt or vn indices are usable; if not, the repair (the attribute dropped) is
        noted at the first bad face's line."""
        bad = self._check_indices(idx, count, kind, what, face_starts, face_lines)
        if bad is None:
            return True
        assert idx is not None
        n_bad = int(np.count_nonzero(idx >= count))
        label = "UVs" if kind == _VT else "normals"
        self.notes.repair(f"{bad[0]} ({n_bad} of {idx.size} face corners refer to missing {_PLURAL[what]})",
                          f"{label} dropped", bad[1])
        return False

    def _nonfinite_note(self, key: str, what: str, then: str) -> bool:
        """Repair note for the non-finite values of ``key`` (if any): whether there were some."""
        rec = self.nonfinite.get(key)
        if not rec:
            return False
        self.notes.repair(f"{rec[0]} {what} with NaN or infinite components (first on line {rec[1]})", then,
                          rec[1])
        return True

    def _assemble(self) -> ObjFile:
        if self.n_faces == 0:
            raise MeshError("the file has no faces (f lines): only polygon meshes are read", self.path)
        nf = self.n_faces
        face_lines = self._cat("lines")
        assert face_lines is not None
        sizes = self._cat("sizes")
        assert sizes is not None
        face_starts = np.zeros(nf, np.int64)
        np.cumsum(sizes[:-1], out=face_starts[1:])
        corner_rows = self.chunk_corners
        v = self._cat("v")
        assert v is not None
        nv, nt, nn = self.count[_V], self.count[_VT], self.count[_VN]
        self._check_indices(v, nv, _V, "vertex", face_starts, face_lines)
        t = self._cat("t", corner_rows, -1)
        uv_ok = self._repair_indices(t, nt, _VT, "texture coordinate", face_starts, face_lines)
        n = self._cat("n", corner_rows, -1)
        vn_ok = self._repair_indices(n, nn, _VN, "normal", face_starts, face_lines)

        positions = self._cat("pos")
        positions = np.zeros((0, 3), np.float32) if positions is None else positions
        colors = self._cat("col", self.chunk_vertices, 1.0, 3)
        if colors is not None and self.no_colour:
            self.notes.add(FILLED_IN, f"{self.no_colour} of {len(colors)} vertices have no colour: given white")
        uvs, normals = self._cat("uv"), self._cat("vn")
        if not uv_ok:
            t = uvs = None
        if not vn_ok:
            n = normals = None
        if colors is not None and self._nonfinite_note("col", "vertex colour(s)", "set to 0"):
            colors = np.nan_to_num(colors, nan=0.0, posinf=0.0, neginf=0.0)
        if uvs is not None and self._nonfinite_note("uv", "texture coordinate(s)", "set to 0"):
            uvs = np.nan_to_num(uvs, nan=0.0, posinf=0.0, neginf=0.0)
        if normals is not None and self._nonfinite_note("vn", "normal(s)", "normals dropped"):
            n = normals = None
        self._skipped_notes()

        channels: list[MapChannel] = []
        if t is not None:
            assert uvs is not None
            miss = t < 0
            if miss.any():
                t[miss] = len(uvs)
                uvs = np.vstack([uvs, np.zeros((1, 3), np.float32)])
                self.notes.add(FILLED_IN, f"{int(miss.sum())} of {len(t)} face corners have no texture "
                               "coordinate: given UV (0, 0)")
            channels.append(MapChannel("uv", uvs, t, "uv"))
        elif uvs is not None:
            self.notes.add(UNUSED_DATA, f"{len(uvs)} texture coordinates are not used by any face: no UV channel")
        if colors is not None:
            channels.append(MapChannel("color", colors, v.copy(), "color"))
        normal_corners = None
        if n is not None:
            assert normals is not None
            miss = n < 0
            if miss.any():
                face_of = np.repeat(np.arange(nf), sizes)
                faces = np.unique(face_of[miss])
                flat = _newell(positions, v, sizes, faces)
                slot = np.full(nf, -1, np.int64)
                slot[faces] = len(normals) + np.arange(len(faces))
                n[miss] = slot[face_of[miss]]
                normals = np.vstack([normals, flat])
                self.notes.add(FILLED_IN, f"{int(miss.sum())} of {len(n)} face corners have no normal: given "
                               f"their face's flat normal ({len(faces)} faces)")
            normal_corners = n
        elif normals is not None:
            self.notes.add(UNUSED_DATA, f"{len(normals)} normals are not used by any face: no normals")
            normals = None

        material_ids, material_names = None, []
        stmt = self._per_face(b"usemtl")
        if stmt is not None:
            before = bool((stmt < 0).any())          # faces before the first usemtl: "default"
            names, ids = self._names(b"usemtl", b"default" if before else None)
            material_ids = ids[stmt].astype(np.int32)           # stmt -1 picks the last entry
            material_names = names

        smoothing = None
        stmt = self._per_face(b"s")
        if stmt is not None:
            values = np.concatenate(self.stmts[b"s"].values)
            group = np.append(values, 0).astype(np.int32)      # index -1: before the first s = off
            smoothing = group[stmt]

        def grouping(key: bytes) -> tuple[list[str], np.ndarray]:
            stmt = self._per_face(key)
            if stmt is None:
                return [], np.full(nf, -1, np.int32)
            names, ids = self._names(key)
            names = [nm or "default" for nm in names]
            return names, np.where(stmt >= 0, ids[stmt], -1).astype(np.int32)

        object_names, object_ids = grouping(b"o")
        group_names, group_ids = grouping(b"g")
        mtllibs, materials = _read_libraries(Path(self.path).parent, self.mtllib, self.notes)
        name = object_names[0] if object_names else group_names[0] if group_names else Path(self.path).stem
        mesh = MeshData(positions=positions, face_sizes=sizes, corners=v, normals=normals,
                        normal_corners=normal_corners, channels=channels, material_ids=material_ids,
                        material_names=material_names, smoothing_groups=smoothing, name=name,
                        source=self.path)
        short = sizes < 3
        if short.any():
            k = int(np.argmax(short))
            first = int(face_lines[k])
            self.notes.repair(f"face on line {first} has {int(sizes[k])} corners ({int(short.sum())} face(s) with "
                              "fewer than 3)", "dropped", first)
            keep = ~short
            drop_faces(mesh, keep)
            object_ids, group_ids, face_lines = object_ids[keep], group_ids[keep], face_lines[keep]
            if mesh.face_count == 0:
                raise MeshError("the file has no faces with 3 or more corners", self.path, first)
        self._check_positions(mesh)
        repair_mesh(mesh, self.notes)
        mesh.validate()
        return ObjFile(mesh, object_names, object_ids, group_names, group_ids, mtllibs, materials,
                       face_lines, list(self.notes.diagnostics))

    def _check_positions(self, mesh: MeshData) -> None:
        """Vertices with a non-finite coordinate: an error at the first one a face uses (no honest
        repair), else set to 0 with a repair note."""
        rec = self.nonfinite.get("pos")
        if not rec:
            return
        used = np.zeros(len(mesh.positions), bool)
        used[mesh.corners] = True
        for vertex, line in rec[2]:
            if used[vertex]:
                raise MeshError(f"vertex {vertex + 1} has a NaN or infinite coordinate and a face uses it: no "
                                "honest repair", self.path, line)
        finite = np.isfinite(mesh.positions).all(axis=1)
        if (~finite & used).any():                      # past the first 1000 recorded per piece
            raise MeshError(f"vertex {int(np.argmax(~finite & used)) + 1} has a NaN or infinite coordinate and "
                            "a face uses it: no honest repair", self.path)
        self._nonfinite_note("pos", "unused vertex(es)", "set to 0")
        mesh.positions = np.where(finite[:, None], mesh.positions, 0).astype(np.float32)

    def _names(self, key: bytes, first: bytes | None = None) -> tuple[list[str], np.ndarray]:
        """The distinct stripped values of the ``key`` statements (first appearance order) and each
        statement's index into them; ``first``: a value seen before them all (its index last)."""
        parts = [p for chunk in self.stmts[key].values for p in chunk]
        if first is not None:
            parts.insert(0, first)
        names, ids = _first_appearance(np.strings.strip(np.array(parts, dtype=np.bytes_)))
        return names, (np.roll(ids, -1) if first is not None else ids)

    def _skipped_notes(self) -> None:
        freeform = sorted(k.decode("latin-1") for k in self.skipped if k in _FREEFORM)
        unknown = sorted(k.decode("latin-1") for k in self.skipped if k not in _FREEFORM)
        if freeform:
            first = min(self.skipped[k.encode("latin-1")] for k in freeform)
            self.notes.add(SKIPPED_GEOMETRY, f"skipped {', '.join(freeform)} statements (points, lines and "
                           "free-form geometry are not read)", first)
        if unknown:
            first = min(self.skipped[k.encode("latin-1")] for k in unknown)
            self.notes.add(SKIPPED_DATA, f"skipped unknown statements {', '.join(unknown)} (first on line {first})",
                           first)


class _Chunk:
    """One piece of the file (whole logical lines), parsed with vectorised NumPy: lines are
    classified by their first bytes, each kind's lines gathered into one buffer and parsed in one
    pass. Its arrays go to the reader; line numbers count from the piece's first file line."""

    def __init__(self, reader: _Reader, raw: bytes, first_line: int, at_start: bool) -> None:
        self.r = reader
        self.path = reader.path
        self.raw = raw
        self.first_line = first_line
        self.base = dict(reader.count)            # elements of each kind before this piece
        self._prepare(at_start)
        self._classify()

    # ---- locations -------------------------------------------------------------------------

    def line_no(self, line_index: int) -> int:
        """File line where line-table entry ``line_index`` starts."""
        return self.first_line + self.raw.count(b"\n", 0, int(self.starts[line_index]))

    def error(self, message: str, line_index: int | None) -> MeshError:
        return MeshError(message, self.path, None if line_index is None else self.line_no(line_index))

    def line_text(self, line_index: int) -> str:
        text = self.line_text_full(line_index).strip()
        return text if len(text) <= 80 else text[:77] + "..."

    def line_text_full(self, line_index: int) -> str:
        s, e = int(self.starts[line_index]), int(self.ends[line_index])
        return bytes(self.buf[s:e]).decode("utf-8", "replace")

    # ---- main ------------------------------------------------------------------------------

    def parse(self) -> None:
        """Parse the piece and hand its arrays to the reader."""
        r = self.r
        positions, colors, no_colour = self._vertices()
        uvs = self._vertex_data(_VT, "texture coordinate", b"vt", (1, 2, 3))
        normals = self._vertex_data(_VN, "normal", b"vn", (3,))
        faces = self._faces()
        stmts = self._statements()
        face_lines = self.lines[_F]
        for key in (b"usemtl", b"s", b"o", b"g"):
            lines = stmts.get(key, np.zeros(0, np.int64))
            st = r.stmts[key]
            per_face = None
            if st.count or lines.size:
                per_face = (np.searchsorted(lines, face_lines) - 1 + st.count).astype(np.int32)
            values: Any = None
            if lines.size:
                values = self._smoothing(lines) if key == b"s" else self._name_parts(lines, len(key))
            r.add_statements(key, values, int(lines.size), per_face)
        for li in stmts.get(b"mtllib", np.zeros(0, np.int64)).tolist():
            r.mtllib.append((self.line_text_full(li)[len("mtllib"):].strip(), self.line_no(li)))
        if faces is None:
            faces = (np.zeros(0, np.int32), np.zeros(0, np.int32), None, None)
        sizes, v, t, n = faces
        p = r.parts
        for key, arr in (("pos", positions), ("col", colors), ("uv", uvs), ("vn", normals), ("sizes", sizes),
                         ("v", v), ("t", t), ("n", n), ("lines", self._file_lines(face_lines))):
            p[key].append(arr)
        r.no_colour += no_colour
        r.chunk_vertices.append(len(positions))
        r.chunk_faces.append(len(sizes))
        r.chunk_corners.append(len(v))
        r.count[_V] += len(positions)
        r.count[_VT] += 0 if uvs is None else len(uvs)
        r.count[_VN] += 0 if normals is None else len(normals)
        r.n_faces += len(sizes)
        r.n_corners += len(v)

    def _file_lines(self, line_idx: np.ndarray) -> np.ndarray:
        """File line numbers of these line-table entries."""
        if self.joined:          # continuations removed newlines: count the file's own
            nl_orig = byte_positions(np.frombuffer(self.raw, np.uint8), _NL)
            return np.searchsorted(nl_orig, self.starts[line_idx]) + self.first_line
        return line_idx.astype(np.int64) + self.first_line

    def _prepare(self, at_start: bool) -> None:
        """Normalise the bytes without moving any of them (so offsets map back to file lines):
        BOM, CR, continuations and comments become spaces."""
        buf = self.raw
        if at_start and buf.startswith(b"\xef\xbb\xbf"):
            buf = b"   " + buf[3:]
        if b"\r" in buf:                      # the reader already turned CR line ends into LF
            buf = buf.replace(b"\r", b" ")
        self.joined = False
        if b"\\" in buf:
            joined = _CONTINUATION.sub(lambda m: b" " * len(m.group()), buf)
            self.joined = joined != buf
            buf = joined
        if not buf.endswith(b"\n"):
            buf += b"\n"                      # every line ends with \n
        arr = np.frombuffer(buf, np.uint8)
        self.nl = byte_positions(arr, _NL)
        if b"#" in buf:
            arr = np.array(arr)
            hashes = byte_positions(arr, _HASH)
            line_end = self.nl[np.searchsorted(self.nl, hashes)]
            first = np.ones(hashes.shape, bool)
            first[1:] = line_end[1:] != line_end[:-1]
            arr[_ranges(hashes[first], line_end[first])] = _SP
            buf = arr.tobytes()
            arr = np.frombuffer(buf, np.uint8)
        self.buf, self.arr = buf, arr

    def _classify(self) -> None:
        arr, nl = self.arr, self.nl
        starts = np.empty(nl.shape, np.int64)
        starts[0] = 0
        starts[1:] = nl[:-1] + 1
        c0 = arr[starts]
        lead = np.flatnonzero((c0 == _SP) | (c0 == _TAB))
        while lead.size:                       # skip leading blanks (rare: a pass per blank)
            starts[lead] += 1
            c = arr[starts[lead]]
            lead = lead[(c == _SP) | (c == _TAB)]
        self.starts, self.ends = starts, nl
        last = len(arr) - 1                    # the final \n: looking past it reads a blank
        c0 = arr[starts]
        c1 = arr[np.minimum(starts + 1, last)]
        c2 = arr[np.minimum(starts + 2, last)]
        w1 = (c1 == _SP) | (c1 == _TAB) | (c1 == _NL)
        w2 = (c2 == _SP) | (c2 == _TAB) | (c2 == _NL)
        kind = np.full(starts.shape, _OTHER, np.int8)
        kind[(c0 == _NL) | (c0 == _HASH)] = _EMPTY
        isv = c0 == ord("v")
        kind[isv & w1] = _V
        kind[isv & (c1 == ord("t")) & w2] = _VT
        kind[isv & (c1 == ord("n")) & w2] = _VN
        kind[(c0 == ord("f")) & w1] = _F
        self.kind = kind
        self.lines = {k: np.flatnonzero(kind == k) for k in (_V, _VT, _VN, _F, _OTHER)}

    # ---- numbers ---------------------------------------------------------------------------

    def _gather(self, line_idx: np.ndarray, skip: int = 0) -> tuple[bytes, np.ndarray]:
        """The bytes of these lines (from ``skip`` bytes after their start, through their \\n) and
        where each line starts in them."""
        s = self.starts[line_idx] + skip
        e = self.ends[line_idx] + 1
        ls = np.zeros(s.shape, np.int64)
        if s.size == 0:
            return b"", ls
        np.cumsum(e[:-1] - s[:-1], out=ls[1:])
        brk = np.flatnonzero(s[1:] != e[:-1])
        if brk.size < _MAX_SLICED_RUNS:
            rs = np.concatenate(([s[0]], s[brk + 1])).tolist()
            re_ = np.concatenate((e[brk], [e[-1]])).tolist()
            buf = self.buf
            return b"".join([buf[a:b] for a, b in zip(rs, re_)]), ls
        inside = np.zeros(self.arr.size + 1, np.int8)    # +1 at each start, -1 after each end
        inside[s] += 1
        inside[e] -= 1
        return self.arr[np.cumsum(inside[:-1], dtype=np.int8).view(bool)].tobytes(), ls

    def _numbers(self, lines: np.ndarray, text: bytes, ls: np.ndarray, dtype: type,
                 what: str) -> tuple[np.ndarray, np.ndarray]:
        """All numbers of ``text`` (whole lines starting at ``ls``, keys blanked) and the count of
        numbers per line."""
        tok = token_starts(np.frombuffer(text, np.uint8))
        counts = np.diff(np.searchsorted(tok, ls), append=tok.size)
        return self._parse(lines, text, ls, counts, dtype, what), counts

    def _parse(self, lines: np.ndarray, text: bytes, ls: np.ndarray, counts: np.ndarray, dtype: type,
               what: str) -> np.ndarray:
        """``np.fromstring`` of the whole text, checked; a MeshError names the first bad line."""
        total = int(counts.sum())
        if total == 0:
            return np.zeros(0, dtype)
        values = parse_numbers(text, dtype, total)
        if values is not None:
            return values
        control = _CONTROL.search(text)
        if control:                          # a byte that is neither a separator nor a number
            li = int(lines[np.searchsorted(ls, control.start(), side="right") - 1])
            raise self.error(f"{what} line has an unexpected control character "
                             f"{control.group()!r}", li)
        li = int(lines[first_unparsable(text, ls, counts, dtype)])
        expected = "an integer index" if dtype is not np.float32 else "a number"
        raise self.error(f"malformed {what} line '{self.line_text(li)}': every value must be "
                         f"{expected}", li)

    def _one_key_per_line(self, lines: np.ndarray, text: bytes, key: bytes, what: str) -> None:
        """The key is blanked by replacing it everywhere: refuse lines where it appears again."""
        if text.count(key) == lines.size:
            return
        for j, line in enumerate(text.split(b"\n")):   # error path only
            if line.count(key) > 1:
                li = int(lines[j])
                raise self.error(f"malformed {what} line '{self.line_text(li)}': every value must be "
                                 f"{'an integer index' if key == b'f' else 'a number'}", li)

    def _rows(self, lines: np.ndarray, key: bytes, what: str) -> tuple[np.ndarray, np.ndarray]:
        """The numbers of these ``key`` lines: flat, and how many on each line."""
        text, ls = self._gather(lines)
        self._one_key_per_line(lines, text, key, what)
        n_first = len(text[:ls[1] if ls.size > 1 else len(text)].split()) - 1
        if n_first > 0:
            # fast path: NumPy's C table reader, which refuses a changing column count
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    table = np.loadtxt(io.BytesIO(text.replace(key, b"0" * len(key))), dtype=np.float32,
                                       comments=None, ndmin=2)
                if table.shape == (lines.size, n_first + 1):
                    return table[:, 1:].reshape(-1), np.full(lines.size, n_first)
            except ValueError:
                pass
        return self._numbers(lines, text.replace(key, b" " * len(key)), ls, np.float32, what)

    def _vertices(self) -> tuple[np.ndarray, np.ndarray | None, int]:
        """Positions, colours (None when no vertex of the piece has one; white where missing) and
        the count of vertices without a colour."""
        lines = self.lines[_V]
        if lines.size == 0:
            return np.zeros((0, 3), np.float32), None, 0
        vals, counts = self._rows(lines, b"v", "vertex")
        lo, hi = int(counts.min()), int(counts.max())
        if lo == hi and lo in (3, 4, 6, 7):
            rows = vals.reshape(-1, lo)
            pos = np.ascontiguousarray(rows[:, :3])
            col = np.ascontiguousarray(rows[:, 3:6]) if lo >= 6 else None
            self._nonfinite("pos", pos, lines, _V)
            self._nonfinite("col", col, lines, _V)
            return pos, col, 0 if col is not None else len(pos)
        bad = np.flatnonzero(~np.isin(counts, (3, 4, 6, 7)))
        if bad.size:
            li = int(lines[bad[0]])
            raise self.error(f"vertex line '{self.line_text(li)}' has {int(counts[bad[0]])} numbers: "
                             "expected x y z, x y z w, x y z r g b or x y z r g b a", li)
        first = np.zeros(counts.shape, np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        pos = vals[first[:, None] + np.arange(3)]
        has = counts >= 6
        col = None
        if has.any():
            col = np.ones((len(counts), 3), np.float32)
            col[has] = vals[first[has, None] + np.arange(3, 6)]
        self._nonfinite("pos", pos, lines, _V)
        self._nonfinite("col", col, lines, _V)
        return pos, col, int((~has).sum())

    def _nonfinite(self, key: str, arr: np.ndarray | None, lines: np.ndarray, kind: int) -> None:
        """Count the rows of ``arr`` (one per line of ``lines``) with a NaN or inf, for the repair
        notes; for positions also which vertices (the first 1000 of the piece) and their lines."""
        if arr is None or arr.size == 0:
            return
        bad = ~np.isfinite(arr).all(axis=1)
        if not bad.any():
            return
        rows = np.flatnonzero(bad)
        rec = self.r.nonfinite.setdefault(key, [0, None, []])
        rec[0] += int(rows.size)
        if rec[1] is None:
            rec[1] = self.line_no(int(lines[rows[0]]))
        if key == "pos":
            rec[2].extend((self.base[kind] + int(r), self.line_no(int(lines[r]))) for r in rows[:1000].tolist())

    def _vertex_data(self, kind: int, what: str, key: bytes, allowed: tuple[int, ...]) -> np.ndarray | None:
        lines = self.lines[kind]
        if lines.size == 0:
            return None
        out = self._vertex_values(lines, key, what, allowed)
        self._nonfinite("uv" if kind == _VT else "vn", out, lines, kind)
        return out

    def _vertex_values(self, lines: np.ndarray, key: bytes, what: str, allowed: tuple[int, ...]) -> np.ndarray:
        vals, counts = self._rows(lines, key, what)
        lo, hi = int(counts.min()), int(counts.max())
        if lo == hi == 3:
            return vals.reshape(-1, 3)
        bad = np.flatnonzero(~np.isin(counts, allowed))
        if bad.size:
            li = int(lines[bad[0]])
            want = " or ".join(str(n) for n in allowed)
            raise self.error(f"{what} line '{self.line_text(li)}' has {int(counts[bad[0]])} numbers: "
                             f"expected {want}", li)
        out = np.zeros((len(counts), 3), np.float32)
        if lo == hi:
            out[:, :lo] = vals.reshape(-1, lo)
            return out
        first = np.zeros(counts.shape, np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        for j in range(hi):                 # at most 3 columns
            rows = counts > j
            out[rows, j] = vals[first[rows] + j]
        return out

    # ---- faces -----------------------------------------------------------------------------

    def _faces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None] | None:
        """Face sizes and per-corner 0-based v, vt, vn indices (vt/vn None when no corner has
        one, -1 on the corners without when some have); None when the piece has no faces.
        Positive indices are checked against the file's counts by the reader, at the end."""
        lines = self.lines[_F]
        if lines.size == 0:
            return None
        text, ls = self._gather(lines)
        self._one_key_per_line(lines, text, b"f", "face")
        blanked = text.translate(_FACE_TABLE)        # 'f' and '/' -> ' ': only the numbers are left
        tok = token_starts(np.frombuffer(blanked, np.uint8))   # every number; each line starts "f"
        a = np.frombuffer(text, np.uint8)
        first_tok = np.searchsorted(tok, ls)
        counts = np.diff(first_tok, append=tok.size)
        n_slash = text.count(b"/")
        fields: list[np.ndarray | None] = [None, None, None]   # token indices of v, vt, vn
        stride, n_vt, n_vn = 1, 0, 0                 # stride: numbers per corner, the same everywhere
        if n_slash:
            tok -= 1
            p1 = a[tok]                              # the byte before each number ...
            tok -= 1
            p2 = a[tok]                              # ... and the one before that
            tok += 2
            stride, n_vt, n_vn = _uniform_corners(a, tok, p1, p2, n_slash)
            if stride == 0:
                fields, n_vt, n_vn = self._corner_fields(a, tok, p1, p2, ls, n_slash)
            del p1, p2
        del a, text, tok                             # only the numbers are needed from here on
        vals = self._parse(lines, blanked, ls, counts, np.int64, "face")
        del blanked
        if stride:
            sizes = counts // stride
        else:
            vertex_tok = fields[0]
            assert vertex_tok is not None
            sizes = np.diff(np.searchsorted(vertex_tok, first_tok), append=vertex_tok.size)
        face_starts = np.zeros(sizes.shape, np.int64)
        np.cumsum(sizes[:-1], out=face_starts[1:])
        if stride:
            cols = vals.reshape(-1, stride)
            v = self._resolve(cols[:, 0], None, _V, "vertex", face_starts)
            t = self._resolve(cols[:, 1], None, _VT, "texture coordinate", face_starts) if n_vt else None
            n = self._resolve(cols[:, stride - 1], None, _VN, "normal", face_starts) if n_vn else None
            return sizes.astype(np.int32), v, t, n
        v = self._resolve(vals[fields[0]], None, _V, "vertex", face_starts)
        t = self._optional(vals, fields[1], fields[0], _VT, "texture coordinate", face_starts)
        n = self._optional(vals, fields[2], fields[0], _VN, "normal", face_starts)
        return sizes.astype(np.int32), v, t, n

    def _corner_fields(self, a: np.ndarray, tok: np.ndarray, p1: np.ndarray, p2: np.ndarray,
                       ls: np.ndarray, n_slash: int) -> tuple[list[np.ndarray | None], int, int]:
        """Corners of mixed forms: which numbers are v, vt and vn (checked: a '/' follows an
        index, at most v/vt/vn per corner; slashes may trail a corner, as in "1//")."""
        n_tok = tok.size
        slash1 = p1 == _SLASH                        # a vt or vn
        dbl = slash1 & (p2 == _SLASH)                # the vn of v//vn
        single = slash1 ^ dbl                        # the vt of v/vt(/vn) or the vn of v/vt/vn
        bad = single & (p2 <= _SP)                   # " /2"
        if dbl.any():
            p3 = a[tok[dbl] - 3]
            bad[dbl] = (p3 <= _SP) | (p3 == _SLASH)  # " //2", "///2"
        if bad.any():
            self._face_error(ls, int(tok[np.argmax(bad)]), "a '/' must follow an index, as in "
                             "v, v/vt, v//vn or v/vt/vn")
        s1 = np.zeros(n_tok, bool)                   # the previous number is a vt or vn
        s1[1:] = slash1[:-1]
        second = single & s1                         # the vn of v/vt/vn
        wrong = second.copy()
        wrong[2:] &= slash1[:-2]                     # four numbers in a corner
        wrong |= dbl & s1                            # v/vt//vn
        wrong[1:] |= single[1:] & dbl[:-1]           # v//vn/x
        if wrong.any():
            self._face_error(ls, int(tok[np.argmax(wrong)]), "a corner has more than the "
                             "v/vt/vn indices")
        vn = dbl | second
        vt = single ^ second
        n_vt, n_vn = int(vt.sum()), int(vn.sum())
        if n_slash != int(single.sum()) + 2 * int(dbl.sum()):
            # slashes not in front of a number: allowed only trailing a corner ("1/ 2/" or "1//")
            sl = byte_positions(a, _SLASH)
            before = a[sl - 1]
            bad = (before <= _SP) | ((before == _SLASH) & (a[sl - 2] == _SLASH))
            if bad.any():
                self._face_error(ls, int(sl[np.argmax(bad)]), "a '/' must follow an index, "
                                 "as in v, v/vt, v//vn or v/vt/vn")
            corner_at = tok[~slash1]                 # where each corner starts
            per_corner = np.bincount(np.searchsorted(corner_at, sl, side="right") - 1)
            if (per_corner > 2).any():               # "1//2//"
                self._face_error(ls, int(corner_at[np.argmax(per_corner > 2)]), "a corner has more "
                                 "than the v/vt/vn indices")
        return [np.flatnonzero(~slash1), np.flatnonzero(vt), np.flatnonzero(vn)], n_vt, n_vn

    def _face_error(self, ls: np.ndarray, offset: int, message: str) -> None:
        k = int(np.searchsorted(ls, offset, side="right") - 1)
        li = int(self.lines[_F][k])
        raise self.error(f"face '{self.line_text(li)}': {message}", li)

    def _optional(self, vals: np.ndarray, sel: np.ndarray | None, vertex_tok: np.ndarray,
                  kind: int, what: str, face_starts: np.ndarray) -> np.ndarray | None:
        """The vt or vn index (numbers ``sel``) of every corner, -1 where a corner has none."""
        if sel is None or sel.size == 0:
            return None
        n_corners = vertex_tok.size
        corner = None
        if sel.size != n_corners:                    # partial: find each number's corner
            corner = np.searchsorted(vertex_tok, sel, side="right") - 1
        idx = self._resolve(vals[sel], corner, kind, what, face_starts)
        if corner is None:
            return idx
        out = np.full(n_corners, -1, np.int32)
        out[corner] = idx
        return out

    def _resolve(self, raw: np.ndarray, corner: np.ndarray | None, kind: int, what: str,
                 face_starts: np.ndarray) -> np.ndarray:
        """1-based (or negative, relative) OBJ indices of the given corners (None: all corners in
        order) -> 0-based int32. Indices that can never be right (0, negative ones reaching before
        the first element, beyond int32) become ``_BAD`` and the piece's first one is recorded
        with its line; the reader checks everything against the file's counts at the end."""
        if raw.size and int(raw.min()) >= 1 and int(raw.max()) <= _BAD:     # the common case
            out = np.empty(raw.shape, np.int32)
            np.subtract(raw, 1, out=out, casting="unsafe")
            return out
        idx = raw - 1
        neg = np.flatnonzero(raw < 0)
        if neg.size:
            c = neg if corner is None else corner[neg]
            faces = np.searchsorted(face_starts, c, side="right") - 1
            before = self.base[kind] + np.cumsum(self.kind == kind)[self.lines[_F][faces]]   # defined so far
            idx[neg] = before + raw[neg]
        bad = (raw == 0) | (idx < 0) | (idx >= _BAD)
        if bad.any():
            k = int(np.argmax(bad))
            c = k if corner is None else int(corner[k])
            face = int(np.searchsorted(face_starts, c, side="right") - 1)
            li = int(self.lines[_F][face])
            before_k = self.base[kind] + int(np.count_nonzero(self.kind[:li] == kind))
            self.r.record_bad(kind, self.r.n_corners + c, int(raw[k]), self.line_no(li), self.line_text(li),
                              before_k)
            idx[bad] = _BAD
        return idx.astype(np.int32)

    # ---- statements ------------------------------------------------------------------------

    def _statements(self) -> dict[bytes, np.ndarray]:
        """Line indices of each named statement; skipped ones go to the reader for its note."""
        other = self.lines[_OTHER]
        if other.size == 0:
            return {}
        width = 8
        at = np.minimum(self.starts[other, None] + np.arange(width), len(self.arr) - 1)
        keys = self.arr[at]                     # the buffer ends with \n: clipped bytes are blank
        blank = (keys == _SP) | (keys == _TAB) | (keys == _NL)
        keylen = np.where(blank.any(axis=1), np.argmax(blank, axis=1), width)
        found: dict[bytes, np.ndarray] = {}
        for key in _NAMED_KEYS:
            n = len(key)
            hit = (keylen == n) & (keys[:, :n] == np.frombuffer(key, np.uint8)).all(axis=1)
            found[key] = other[hit]
        rest = other[~np.isin(other, np.concatenate(list(found.values())))]
        for li in rest[: 10000].tolist():
            s = int(self.starts[li])
            word = bytes(self.buf[s:s + 40]).split(None, 1)[0] if self.buf[s:s + 40].strip() else b""
            if word not in self.r.skipped:
                self.r.skipped[word] = self.line_no(li)
        return found

    def _name_parts(self, lines: np.ndarray, keylen: int) -> list[bytes]:
        """The values of these statements (the text after the key, unstripped)."""
        return self._gather(lines, keylen)[0].split(b"\n")[:-1]

    def _smoothing(self, lines: np.ndarray) -> np.ndarray:
        """The group of each ``s`` statement (off = 0), checked."""
        text, ls = self._gather(lines, 1)
        text = _OFF.sub(b"  0", text.lower())
        vals, counts = self._numbers(lines, text, ls, np.int64, "smoothing group")
        value = np.zeros(len(lines), np.int64)          # "s" alone: off
        if (counts <= 1).all():
            value[counts == 1] = vals
        bad = (counts > 1) | (value < 0) | (value > 2**31 - 1)
        if bad.any():
            li = int(lines[np.argmax(bad)])
            raise self.error(f"smoothing group line '{self.line_text(li)}': expected one "
                             "number 0..2147483647 or 'off'", li)
        return value


# --------------------------------------------------------------------------------------------
# helpers

def first_unparsable(text: bytes, starts: np.ndarray, counts: np.ndarray, dtype: type) -> int:
    """Index of the first line of ``text`` (lines starting at ``starts``, holding ``counts``
    numbers each) that does not parse as ``dtype``, found by bisection (halves of a bad range are
    checked on their own); the caller knows some line is bad."""
    lo, hi = 0, len(starts)
    ends = np.append(starts[1:], len(text))
    while hi - lo > 1:
        mid = (lo + hi) // 2
        n = int(counts[lo:mid].sum())
        if n and parse_numbers(text[starts[lo]:ends[mid - 1]], dtype, n) is None:
            hi = mid
        else:
            lo = mid
    return lo


def parse_numbers(text: bytes, dtype: type, expected: int) -> np.ndarray | None:
    """``text`` as ``expected`` whitespace-separated numbers of ``dtype``, or None when it is not
    exactly that."""
    try:
        got = np.fromstring(text, dtype=dtype, sep=" ")
    except ValueError:
        return None
    if got.size != expected:
        return None
    if dtype is np.int64 and (b"-" in text or b"+" in text):
        # np.fromstring reads a lone sign as 0: refuse a sign that is not followed by a digit
        a = np.frombuffer(text, np.uint8)
        signs = np.flatnonzero((a == ord("-")) | (a == ord("+")))
        nxt = np.frombuffer(text + b" ", np.uint8)[signs + 1]
        if ((nxt < ord("0")) | (nxt > ord("9"))).any():
            return None
    return got


_CHUNK = 1 << 20     # byte scans run in chunks: their temporaries stay in cache and get reused


def byte_positions(a: np.ndarray, value: int) -> np.ndarray:
    """Offsets of every byte equal to ``value``."""
    out, hit = [], np.empty(min(_CHUNK, a.size), bool)
    for c in range(0, a.size, _CHUNK):
        seg = a[c:c + _CHUNK]
        found = np.flatnonzero(np.equal(seg, value, out=hit[:seg.size]))
        found += c
        out.append(found)
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def token_starts(a: np.ndarray) -> np.ndarray:
    """Offsets where a run of non-blank bytes (> 32) starts."""
    if a.size == 0:
        return np.zeros(0, np.int64)
    out = [np.zeros(1, np.int64)] if a[0] > _SP else []
    nb = np.empty(min(_CHUNK, a.size) + 1, bool)
    st = np.empty(min(_CHUNK, a.size), bool)
    for c in range(1, a.size, _CHUNK):
        seg = a[c - 1:c + _CHUNK]                  # one byte of overlap: the previous byte
        m = np.greater(seg, _SP, out=nb[:seg.size])
        found = np.flatnonzero(np.greater(m[1:], m[:-1], out=st[:seg.size - 1]))
        found += c
        out.append(found)
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def _ranges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Concatenated ``arange(s, e)`` for each (s, e) pair, vectorised."""
    lengths = ends - starts
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    offsets = np.zeros(lengths.shape, np.int64)
    np.cumsum(lengths[:-1], out=offsets[1:])
    return np.arange(total, dtype=np.int64) + np.repeat(starts - offsets, lengths)


def _uniform_corners(a: np.ndarray, tok: np.ndarray, p1: np.ndarray, p2: np.ndarray,
                     n_slash: int) -> tuple[int, int, int]:
    """(numbers per corner, vt count, vn count) when every corner of every face has the same
    well-formed v/vt/vn, v/vt or v//vn form; (0, 0, 0) otherwise (the general path decides)."""
    n_tok = tok.size

    def digit_before(p: np.ndarray) -> bool:    # "1/": the slash follows an index
        return bool(((p > _SP) & (p != _SLASH)).all())

    if n_tok % 3 == 0 and n_slash == 2 * (n_tok // 3):
        if (p1[0::3] != _SLASH).all() and (p1[1::3] == _SLASH).all() and (p1[2::3] == _SLASH).all() \
                and digit_before(p2[1::3]) and digit_before(p2[2::3]):
            return 3, n_tok // 3, n_tok // 3
    if n_tok % 2 == 0 and (p1[0::2] != _SLASH).all() and (p1[1::2] == _SLASH).all():
        n = n_tok // 2
        if n_slash == n and digit_before(p2[1::2]):
            return 2, n, 0
        if n_slash == 2 * n and (p2[1::2] == _SLASH).all() and digit_before(a[tok[1::2] - 3]):
            return 2, 0, n
    return 0, 0, 0


def _first_appearance(values: np.ndarray) -> tuple[list[str], np.ndarray]:
    uniq, first, inverse = np.unique(values, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(uniq), np.int64)
    rank[order] = np.arange(len(uniq))
    names = [bytes(u).decode("utf-8", "replace") for u in uniq[order]]
    return names, rank[inverse.reshape(-1)]


def _newell(positions: np.ndarray, corners: np.ndarray, sizes: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit (Newell) normals of the given faces as float32; (0, 0, 1) for degenerate ones."""
    from ..merge import newell_normals
    n = newell_normals(positions, sizes, corners, faces)
    n[~n.any(axis=1)] = (0.0, 0.0, 1.0)
    return n.astype(np.float32)


# --------------------------------------------------------------------------------------------
# .mtl

_MTLLIB = re.compile(rb"^[ \t]*mtllib[ \t]+([^\r\n#]*)", re.MULTILINE)


def read_obj_materials(path: str | os.PathLike[str], *, notes: Notes | None = None) -> list[MaterialInfo]:
    """The .mtl materials an OBJ file names with ``mtllib``, without reading its geometry (one
    regex scan of the file); the same list as ``load_obj(path).materials``."""
    where = str(path)
    data = read_input(path)
    entries = [(m.group(1).decode("utf-8", "replace").strip(), data.count(b"\n", 0, m.start()) + 1)
               for m in _MTLLIB.finditer(data)]
    return _read_libraries(Path(path).parent, entries, Notes(notes, path=where, log=log))[1]


def _read_libraries(folder: Path, entries: list[tuple[str, int]],
                    notes: Notes) -> tuple[list[str], list[MaterialInfo]]:
    """The files of ``mtllib`` values (each with its line) and their materials. A value is one
    file name if such a file exists (names with spaces), else a list of names. A missing library
    is noted at its ``mtllib`` line, an unreadable one where its error is."""
    libs: list[str] = []
    materials: list[MaterialInfo] = []
    for value, line in entries:
        if not value:
            continue
        whole = value.replace("\\", os.sep)
        names = [value] if (folder / whole).is_file() else value.split()
        for name in names:
            file = folder / name.replace("\\", os.sep)
            libs.append(str(file))
            if not file.is_file():
                notes.add(MATERIAL_LIBRARY, f"material library '{name}' (line {line}) not found: materials have "
                          "names only", line)
                continue
            try:
                materials.extend(read_mtl(file))
            except MeshError as exc:
                notes.add(MATERIAL_LIBRARY, f"material library ignored: {exc}", loc=file_loc(exc.path, exc.line))
    return libs, materials

_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1,
                "-imfchan": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1, "-type": 1}
_NUMERIC_OPTIONS = {"-o", "-s", "-t"}      # 1 to 3 numbers


def read_mtl(path: str | os.PathLike[str]) -> list[MaterialInfo]:
    """The materials of a .mtl file in file order (a small file: read line by line)."""
    where = str(path)
    data = read_input(path)
    text = data.decode("utf-8", "replace").lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n")
    out: list[MaterialInfo] = []
    cur: MaterialInfo | None = None
    pending, pending_line = "", 0
    for number, raw in enumerate(text.split("\n"), 1):
        if raw.rstrip().endswith("\\"):
            pending_line = pending_line or number
            pending += raw.rstrip()[:-1] + " "
            continue
        line, first = pending + raw, pending_line or number
        pending, pending_line = "", 0
        hash_at = line.find("#")
        if hash_at >= 0:
            line = line[:hash_at]
        parts = line.split(None, 1)
        if not parts:
            continue
        key, rest = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        if key == "newmtl":
            cur = MaterialInfo(rest or "default", source=where, line=first)
            out.append(cur)
            continue
        if cur is None:
            raise MeshError(f"'{key}' before any newmtl", where, first)
        try:
            words = rest.split()
            if key == "Kd" and words[0] not in ("spectral", "xyz"):
                rgb = [float(x) for x in words]
                if len(rgb) == 1:
                    rgb *= 3
                if len(rgb) != 3:
                    raise ValueError("Kd takes 1 or 3 numbers")
                cur.diffuse = (rgb[0], rgb[1], rgb[2])
            elif key == "Ns":
                cur.shininess = float(rest)
            elif key == "d":                   # "d -halo 0.5" keeps the factor
                cur.opacity = float(words[-1])
                cur.params["d"] = rest
            elif key == "Tr":
                if "d" not in cur.params:      # d wins over Tr when both are given
                    cur.opacity = 1.0 - float(rest)
                cur.params["Tr"] = rest
            elif key == "map_Kd":
                cur.diffuse_map = _map_file(words)
            else:
                cur.params[key] = rest
        except (ValueError, IndexError):
            raise MeshError(f"malformed '{key}' line in material '{cur.name}': '{line.strip()}'",
                            where, first) from None
    return out


def _map_file(words: list[str]) -> str:
    """The file name of a map statement, its ``-option value...`` pairs removed."""
    i = 0
    while i < len(words) - 1 and words[i] in _MAP_OPTIONS:
        option, i = words[i], i + 1
        for _ in range(_MAP_OPTIONS[option]):
            if i >= len(words) - 1:
                break
            if option in _NUMERIC_OPTIONS:
                try:
                    float(words[i])
                except ValueError:
                    break
            i += 1
    if i >= len(words):
        raise ValueError("no file name")
    return " ".join(words[i:])
