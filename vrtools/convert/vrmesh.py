"""Read and write V-Ray .vrmesh proxy files (the layout of ``shared/reference/vrmesh-format.md``).

A file is a 19-byte header, voxels (each a list of channels, zlib-compressed, with checksums) and,
at the end, a lookup table listing each animation frame's voxels. Each frame has geometry voxels of
at most ``faces_per_voxel`` triangles and one preview voxel, written last, that also carries the
names (UV sets, colour sets, shader sets) and the exporter info.

Established from the corpus files (``shared/corpus/vrmesh``, ply2vrmesh 2014):

* vertex positions are stored in object space, not relative to the voxel's bbox: "local to the
  voxel" means that each voxel has its own vertex list (vertices on a border are duplicated) and
  indexes it from 0. In grid.vrmesh every voxel's positions equal their object coordinates and the
  voxel bbox is exactly their min/max.
* in the names channel, the i-th shader set name belongs to the i-th distinct material id of the
  frame in ascending order (tvs.vrmesh: ids 3 and 4 -> "Shader 3", "Shader 4").
* map channels are named in ascending channel-id order: the UV set names first, then the colour
  set names. An unnamed channel that shares the geometry topology (dep 1) is a vertex-colour set,
  as ply2vrmesh writes PLY colours (tri.vrmesh); other unnamed channels are read as UV sets.
* the writer numbers map channels from ``first_map_channel`` with the UV sets first, then the colour
  sets, so that this naming rule gives the names back. A colour set whose triangles are the
  geometry's, with one colour per vertex, shares the geometry topology (dep 1) as in tri.vrmesh;
  every other channel gets its own 2000+k topology, as ply2vrmesh does for UVs (grid.vrmesh).

The writer streams: each voxel is compressed (zlib and the checksums on a thread pool, while the
next voxel is cut out) and written to a temporary file as soon as it is done, and the header,
which holds the lookup table's offset, is written last; the file is renamed into place at the end.
"""

from __future__ import annotations

import os
import struct
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..version import __version__
from .._fsutil import atomic_file
from .mesh import MapChannel, MeshError, TriMesh, read_input
from .vrmesh_preview import PREVIEW_TYPES, preview_triangles

MAGIC = b"vrmesh\0"
VERSION = 0x1000
HEADER_SIZE = 19

VOXEL_GEOMETRY = 1
VOXEL_PREVIEW = 2

CH_VERTICES, CH_FACES, CH_NORMALS, CH_NORMAL_FACES = 0, 1, 4, 5
CH_FACE_INFO, CH_VELOCITIES, CH_NAMES, CH_EXPORTER = 6, 7, 8, 39
CH_MAP_VERTICES, CH_MAP_FACES = 1000, 2000          # + map channel index k (0..999)
DEP_GEOMETRY = 1                                     # "uses the geometry topology (channel 1)"

FLAG_VERTEX, FLAG_TOPOLOGY, FLAG_INFO, FLAG_FACE = 1, 2, 4, 8
FLAG_COMPRESSED, FLAG_MAYA_INFO, FLAG_POINT_CLOUD = 16, 32, 64
FLAG_PLY2VRMESH = 0x400                             # set by ply2vrmesh; meaning unknown

CHANNEL_NAMES = {CH_VERTICES: "vertices", CH_FACES: "triangles", CH_NORMALS: "normals",
                 CH_NORMAL_FACES: "normal triangles", CH_FACE_INFO: "face info", CH_VELOCITIES: "velocities",
                 CH_NAMES: "names", CH_EXPORTER: "exporter info"}

_HEADER = struct.Struct("<7sIQ")
_VOXEL_ENTRY = struct.Struct("<Q6fI")
_CHANNEL_HEADER = struct.Struct("<IIHHI")
_U32 = struct.Struct("<I")
_MAX_ZLIB_RATIO = 1032          # deflate cannot expand by more than this: caps what a size may claim


def channel_label(channel_id: int) -> str:
    """``"channel 1001 (map channel 1 vertices)"`` and the like, for messages."""
    if channel_id in CHANNEL_NAMES:
        what = CHANNEL_NAMES[channel_id]
    elif CH_MAP_VERTICES <= channel_id < CH_MAP_FACES:
        what = f"map channel {channel_id - CH_MAP_VERTICES} vertices"
    elif CH_MAP_FACES <= channel_id < CH_MAP_FACES + 1000:
        what = f"map channel {channel_id - CH_MAP_FACES} triangles"
    else:
        what = "unknown"
    return f"channel {channel_id} ({what})"


def checksum(element_size: int, count: int, channel_id: int, dep_id: int, flags: int, data: bytes) -> int:
    """The per-channel checksum: header fields plus every little-endian uint32 word of the
    uncompressed data plus each trailing byte, modulo 2**32."""
    words = len(data) // 4
    total = element_size + count + channel_id + dep_id + flags
    if words:        # only the sum modulo 2**32 matters: uint32 wrap-around is exact (and fast)
        total += int(np.frombuffer(data, dtype="<u4", count=words).sum(dtype=np.uint32))
    total += sum(data[words * 4:])
    return total & 0xFFFFFFFF


# --------------------------------------------------------------------------------------------- model

@dataclass
class VrmeshChannel:
    """One channel of a voxel: its header fields, uncompressed payload and stored checksum."""

    channel_id: int
    dep_id: int
    flags: int
    element_size: int
    count: int
    data: bytes
    stored_checksum: int
    header_offset: int            # byte offset of the 16-byte channel header in the file
    data_offset: int              # byte offset of the payload (the compressed-size word if compressed)

    @property
    def compressed(self) -> bool:
        return bool(self.flags & FLAG_COMPRESSED)

    @property
    def computed_checksum(self) -> int:
        return checksum(self.element_size, self.count, self.channel_id, self.dep_id, self.flags, self.data)

    @property
    def checksum_ok(self) -> bool:
        return self.computed_checksum == self.stored_checksum

    @property
    def label(self) -> str:
        return channel_label(self.channel_id)


@dataclass
class VrmeshVoxel:
    """A voxel from the lookup table: where it is, its bbox, its kind and its channels."""

    index: int                    # position in its frame's table entry
    frame: int
    offset: int
    bbox: np.ndarray              # (2, 3) float32: min, max
    flags: int
    channels: list[VrmeshChannel]

    @property
    def is_geometry(self) -> bool:
        return bool(self.flags & VOXEL_GEOMETRY)

    @property
    def is_preview(self) -> bool:
        return not self.is_geometry and bool(self.flags & VOXEL_PREVIEW)

    @property
    def label(self) -> str:
        kind = "geometry" if self.is_geometry else "preview" if self.is_preview else f"kind {self.flags}"
        return f"{kind} voxel {self.index} of frame {self.frame} (at byte {self.offset})"

    def channel(self, channel_id: int) -> VrmeshChannel | None:
        for ch in self.channels:
            if ch.channel_id == channel_id:
                return ch
        return None

    @property
    def face_count(self) -> int:
        ch = self.channel(CH_FACES)
        return ch.count if ch is not None else 0

    @property
    def vertex_count(self) -> int:
        ch = self.channel(CH_VERTICES)
        return ch.count if ch is not None else 0


@dataclass
class VrmeshNames:
    """Channel 8: UV set names, colour set names, an unknown word (1 in every sample), shader set names."""

    uv_sets: list[str] = field(default_factory=list)
    color_sets: list[str] = field(default_factory=list)
    marker: int = 1
    shader_sets: list[str] = field(default_factory=list)


@dataclass
class VrmeshFrame:
    """The voxels one lookup-table entry lists."""

    index: int
    voxels: list[VrmeshVoxel]

    @property
    def geometry_voxels(self) -> list[VrmeshVoxel]:
        return [v for v in self.voxels if v.is_geometry]

    @property
    def preview_voxel(self) -> VrmeshVoxel | None:
        return next((v for v in self.voxels if v.is_preview), None)

    @property
    def other_voxels(self) -> list[VrmeshVoxel]:
        """Hair, particle, instance... voxels: kept, not interpreted."""
        return [v for v in self.voxels if not v.is_geometry and not v.is_preview]

    def _info_channel(self, channel_id: int) -> VrmeshChannel | None:
        order = ([self.preview_voxel] if self.preview_voxel else []) + self.voxels
        return next((ch for v in order if (ch := v.channel(channel_id)) is not None), None)

    @property
    def names(self) -> VrmeshNames | None:
        ch = self._info_channel(CH_NAMES)
        return None if ch is None else parse_names(ch.data, where=f"{ch.label} at byte {ch.data_offset}")

    @property
    def exporter_info(self) -> str | None:
        ch = self._info_channel(CH_EXPORTER)
        return None if ch is None else ch.data.split(b"\0", 1)[0].decode("latin-1")


@dataclass
class VrmeshFile:
    """A whole .vrmesh file, every voxel and channel read (and verified unless asked not to)."""

    path: str | None
    version: int
    table_offset: int
    size: int
    frames: list[VrmeshFrame]

    @property
    def frame_count(self) -> int:
        return len(self.frames)

    def _frame(self, frame: int) -> VrmeshFrame:
        if not 0 <= frame < len(self.frames):
            raise MeshError(f"frame {frame} does not exist: the file has {len(self.frames)}", self.path)
        return self.frames[frame]

    def mesh(self, frame: int = 0) -> TriMesh:
        """All geometry voxels of ``frame`` merged into one mesh (border vertices stay duplicated)."""
        fr = self._frame(frame)
        voxels = fr.geometry_voxels
        if not voxels:
            raise MeshError(f"frame {frame} has no geometry voxel", self.path)
        return _merge_voxels(voxels, fr.names, self.path, name=Path(self.path).stem if self.path else "vrmesh")

    def preview(self, frame: int = 0) -> TriMesh | None:
        """The preview voxel's mesh, or None when the frame has none."""
        fr = self._frame(frame)
        pv = fr.preview_voxel
        if pv is None:
            return None
        return _merge_voxels([pv], fr.names, self.path, name="preview")

    def map_channel_info(self, frame: int = 0) -> list[dict[str, Any]]:
        """``[{"index": k, "name": ..., "kind": "uv"|"color", "shared_topology": bool}]`` in id order."""
        fr = self._frame(frame)
        return _map_channel_info(fr.geometry_voxels, fr.names)

    def summary(self) -> dict[str, Any]:
        """What ``ply2vrmesh -info`` reports: frames, voxels, faces, vertices, map channels,
        materials and bbox; frame 0 at the top level, every frame under ``"frame_info"``."""
        per_frame = []
        for fr in self.frames:
            geo = fr.geometry_voxels
            names = fr.names
            ids: set[int] = set()
            for v in geo:
                ch = v.channel(CH_FACE_INFO)
                if ch is not None and ch.element_size == 12 and len(ch.data) == 12 * ch.count:
                    ids.update(np.unique(np.frombuffer(ch.data, "<i4").reshape(-1, 3)[:, 2]).tolist())
            ordered = sorted(ids)
            by_id = _material_names(np.array(ordered, dtype=np.int64) if ordered else None, names)
            materials = [{"id": i, "name": by_id[i] if 0 <= i < len(by_id) and by_id[i] else None}
                         for i in ordered]
            boxes = [v.bbox for v in geo] or [v.bbox for v in fr.voxels]
            bbox = ([np.min([b[0] for b in boxes], axis=0).tolist(), np.max([b[1] for b in boxes], axis=0).tolist()]
                    if boxes else None)
            pv = fr.preview_voxel
            per_frame.append({
                "frame": fr.index,
                "voxels": len(fr.voxels),
                "geometry_voxels": len(geo),
                "faces": sum(v.face_count for v in geo),
                "vertices": sum(v.vertex_count for v in geo),
                "preview_faces": pv.face_count if pv else 0,
                "map_channels": _map_channel_info(geo, names),
                "materials": materials,
                "shader_sets": names.shader_sets if names else [],
                "normals": any(v.channel(CH_NORMALS) is not None for v in geo),
                "velocities": any(v.channel(CH_VELOCITIES) is not None for v in geo),
                "bbox": bbox,
                "exporter_info": fr.exporter_info,
            })
        first = per_frame[0] if per_frame else {}
        return {
            "path": self.path, "version": self.version, "bytes": self.size,
            "frames": len(self.frames),
            "voxels": sum(f["geometry_voxels"] for f in per_frame),
            **{k: first.get(k) for k in ("faces", "vertices", "preview_faces", "map_channels", "materials",
                                         "shader_sets", "bbox", "exporter_info")},
            "frame_info": per_frame,
        }


# -------------------------------------------------------------------------------------------- reader

def read_vrmesh(path: str | PathLike[str], *, verify: bool = True) -> VrmeshFile:
    """Read every frame, voxel and channel of a .vrmesh; with ``verify`` a checksum mismatch raises
    a MeshError naming the channel and the voxel."""
    where = str(path)
    data = read_input(path)
    return parse_vrmesh(data, path=where, verify=verify)


def parse_vrmesh(data: bytes, *, path: str | None = None, verify: bool = True) -> VrmeshFile:
    """:func:`read_vrmesh` on bytes already in memory."""
    size = len(data)
    if size < HEADER_SIZE:
        raise MeshError(f"at byte 0: the file is {size} bytes, shorter than the {HEADER_SIZE}-byte header", path)
    magic, version, table = _HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise MeshError(f"at byte 0: bad magic {magic!r}: expected {MAGIC!r} (not a .vrmesh file)", path)
    if not HEADER_SIZE <= table <= size - 4:
        raise MeshError(f"at byte 11: the lookup table offset {table} is outside the file "
                        f"(expected {HEADER_SIZE}..{size - 4})", path)
    frames: list[VrmeshFrame] = []
    pos = table
    while True:
        if pos + 4 > size:
            raise MeshError(f"at byte {pos}: the lookup table is not ended by a 0 (the file ends at {size})", path)
        (count,) = _U32.unpack_from(data, pos)
        pos += 4
        if count == 0:
            break
        if pos + count * _VOXEL_ENTRY.size > size:
            raise MeshError(f"at byte {pos - 4}: frame {len(frames)} lists {count} voxels "
                            f"({count * _VOXEL_ENTRY.size} bytes), past the end of the file at {size}", path)
        voxels = []
        for i in range(count):
            entry = pos + i * _VOXEL_ENTRY.size
            offset, *box, flags = _VOXEL_ENTRY.unpack_from(data, entry)
            bbox = np.array(box, dtype=np.float32).reshape(2, 3)
            channels = _read_channels(data, offset, entry, len(frames), i, path)
            voxels.append(VrmeshVoxel(i, len(frames), offset, bbox, flags, channels))
        pos += count * _VOXEL_ENTRY.size
        frames.append(VrmeshFrame(len(frames), voxels))
    vf = VrmeshFile(path, version, table, size, frames)
    if verify:
        for fr in frames:
            for vox in fr.voxels:
                for ch in vox.channels:
                    if not ch.checksum_ok:
                        raise MeshError(f"at byte {ch.header_offset}: {ch.label} of {vox.label}: checksum "
                                        f"{ch.computed_checksum:#010x} does not match the stored "
                                        f"{ch.stored_checksum:#010x}", path)
    return vf


def _read_channels(data: bytes, offset: int, entry: int, frame: int, index: int,
                   path: str | None) -> list[VrmeshChannel]:
    size = len(data)
    where = f"voxel {index} of frame {frame}"
    if not HEADER_SIZE <= offset <= size - 4:
        raise MeshError(f"at byte {entry}: {where} starts at {offset}, outside the file (size {size})", path)
    (nch,) = _U32.unpack_from(data, offset)
    pos = offset + 4
    if pos + nch * (_CHANNEL_HEADER.size + 4) > size:
        raise MeshError(f"at byte {offset}: {where} claims {nch} channels, whose headers and checksums "
                        f"alone would run past the end of the file at {size}", path)
    headers = []
    for c in range(nch):
        headers.append((pos, *_CHANNEL_HEADER.unpack_from(data, pos)))
        pos += _CHANNEL_HEADER.size
    payloads = []
    seen: set[int] = set()
    for hpos, esize, count, cid, dep, flags in headers:
        label = f"{channel_label(cid)} of {where}"
        if cid in seen:
            raise MeshError(f"at byte {hpos}: {label} appears twice in the voxel", path)
        seen.add(cid)
        expected = esize * count
        dpos = pos
        if flags & FLAG_COMPRESSED:
            if pos + 4 > size:
                raise MeshError(f"at byte {pos}: {label}: the compressed size runs past the end of the file", path)
            (csize,) = _U32.unpack_from(data, pos)
            pos += 4
            if pos + csize > size:
                raise MeshError(f"at byte {pos - 4}: {label}: {csize} compressed bytes run past the end of the "
                                f"file at {size}", path)
            if expected > csize * _MAX_ZLIB_RATIO + 64:
                raise MeshError(f"at byte {hpos}: {label}: {count} elements of {esize} bytes cannot come from "
                                f"{csize} compressed bytes", path)
            raw = _inflate(data[pos:pos + csize], expected, f"at byte {pos}: {label}", path)
            pos += csize
        else:
            if pos + expected > size:
                raise MeshError(f"at byte {pos}: {label}: {count} elements of {esize} bytes run past the end of "
                                f"the file at {size}", path)
            raw = data[pos:pos + expected]
            pos += expected
        payloads.append((hpos, dpos, esize, count, cid, dep, flags, raw))
    if pos + 4 * nch > size:
        raise MeshError(f"at byte {pos}: {where}: the {nch} checksums run past the end of the file at {size}", path)
    sums = struct.unpack_from(f"<{nch}I", data, pos)
    return [VrmeshChannel(cid, dep, flags, esize, count, raw, s, hpos, dpos)
            for (hpos, dpos, esize, count, cid, dep, flags, raw), s in zip(payloads, sums)]


def _inflate(blob: bytes, expected: int, where: str, path: str | None) -> bytes:
    """Decompress a zlib stream that must give exactly ``expected`` bytes (never more is allocated)."""
    d = zlib.decompressobj()
    try:
        out = d.decompress(blob, expected + 1)
        if len(out) <= expected and not d.eof:
            out += d.decompress(d.unconsumed_tail, expected + 1 - len(out))
    except zlib.error as exc:
        raise MeshError(f"{where}: bad zlib stream ({exc})", path) from None
    if len(out) > expected:
        raise MeshError(f"{where}: the zlib stream holds more than the {expected} bytes the header declares", path)
    if not d.eof:
        raise MeshError(f"{where}: the zlib stream is truncated ({len(out)} of {expected} bytes)", path)
    if len(out) != expected:
        raise MeshError(f"{where}: the zlib stream holds {len(out)} bytes, the header declares {expected}", path)
    return out


def parse_names(raw: bytes, *, where: str = "names channel") -> VrmeshNames:
    """Channel 8: ``uint32 n; n x {uint32 len; bytes}`` for UV sets, then colour sets, then a uint32,
    then the shader sets. Missing trailing parts are read as empty."""
    pos = 0

    def u32() -> int:
        nonlocal pos
        if pos + 4 > len(raw):
            raise MeshError(f"{where}: byte {pos} of its {len(raw)}: the names list is truncated")
        (v,) = _U32.unpack_from(raw, pos)
        pos += 4
        return v

    def names() -> list[str]:
        nonlocal pos
        n = u32()
        if n * 4 > len(raw) - pos:
            raise MeshError(f"{where}: byte {pos - 4}: {n} names cannot fit in the {len(raw) - pos} bytes left")
        out = []
        for _ in range(n):
            ln = u32()
            if pos + ln > len(raw):
                raise MeshError(f"{where}: byte {pos - 4}: a {ln}-byte name runs past the end ({len(raw)})")
            out.append(raw[pos:pos + ln].decode("utf-8", errors="replace"))
            pos += ln
        return out

    result = VrmeshNames(uv_sets=names())
    if pos < len(raw):
        result.color_sets = names()
    if pos < len(raw):
        result.marker = u32()
    if pos < len(raw):
        result.shader_sets = names()
    return result


def encode_names(names: VrmeshNames) -> bytes:
    """The channel 8 payload for ``names``."""
    out = bytearray()
    for i, group in enumerate((names.uv_sets, names.color_sets, None, names.shader_sets)):
        if group is None:
            out += _U32.pack(names.marker)
            continue
        out += _U32.pack(len(group))
        for name in group:
            b = name.encode("utf-8")
            out += _U32.pack(len(b)) + b
    return bytes(out)


def parse_exporter_info(text: str) -> dict[str, str]:
    """``"Exporter build date: X;Exporter command line: Y"`` -> ``{"build date": X, "command line": Y}``."""
    out = {}
    for part in text.split(";"):
        key, sep, value = part.partition(":")
        if sep and key.strip().startswith("Exporter "):
            out[key.strip()[len("Exporter "):]] = value.strip()
    return out


# ----------------------------------------------------------------------------- voxels -> TriMesh

def _array(ch: VrmeshChannel, dtype: str, vox: VrmeshVoxel, path: str | None) -> np.ndarray:
    if ch.element_size != 12 or len(ch.data) != 12 * ch.count:
        raise MeshError(f"at byte {ch.header_offset}: {ch.label} of {vox.label}: element size "
                        f"{ch.element_size}, expected 12 (3 x 4 bytes)", path)
    return np.frombuffer(ch.data, dtype=dtype).reshape(-1, 3)


def _indices(ch: VrmeshChannel, limit: int, target: str, faces: int, vox: VrmeshVoxel, path: str | None) -> np.ndarray:
    idx = _array(ch, "<i4", vox, path)
    if idx.shape[0] != faces:
        raise MeshError(f"at byte {ch.header_offset}: {ch.label} of {vox.label} has {idx.shape[0]} triangles, "
                        f"the geometry has {faces}", path)
    if idx.size and (int(idx.min()) < 0 or int(idx.max()) >= limit):
        bad = int(np.argmax(((idx < 0) | (idx >= limit)).any(axis=1)))
        raise MeshError(f"at byte {ch.header_offset}: {ch.label} of {vox.label}: triangle {bad} refers to "
                        f"{target} {idx[bad].tolist()}, but there are {limit}", path)
    return idx


def _topology(vox: VrmeshVoxel, values_ch: VrmeshChannel, n_values: int, faces: np.ndarray,
              path: str | None) -> tuple[np.ndarray, bool]:
    """The triangles indexing a vertex channel's values, and whether they are the geometry's."""
    dep = values_ch.dep_id
    if dep == DEP_GEOMETRY:
        n_geo = vox.vertex_count
        if n_values != n_geo:
            raise MeshError(f"at byte {values_ch.header_offset}: {values_ch.label} of {vox.label} shares the "
                            f"geometry topology but has {n_values} values for {n_geo} vertices", path)
        return faces, True
    topo = vox.channel(dep)
    if topo is None:
        raise MeshError(f"at byte {values_ch.header_offset}: {values_ch.label} of {vox.label} depends on "
                        f"channel {dep}, which the voxel does not have", path)
    return _indices(topo, n_values, f"{values_ch.label} value", faces.shape[0], vox, path), False


def _map_ids(voxels: list[VrmeshVoxel]) -> list[int]:
    ids = sorted({ch.channel_id for v in voxels for ch in v.channels
                  if CH_MAP_VERTICES <= ch.channel_id < CH_MAP_FACES})
    return ids


def _map_channel_info(voxels: list[VrmeshVoxel], names: VrmeshNames | None) -> list[dict[str, Any]]:
    uv = names.uv_sets if names else []
    col = names.color_sets if names else []
    out = []
    for i, cid in enumerate(_map_ids(voxels)):
        k = cid - CH_MAP_VERTICES
        shared = any((ch := v.channel(cid)) is not None and ch.dep_id == DEP_GEOMETRY for v in voxels)
        if i < len(uv):
            name, kind = uv[i], "uv"
        elif i - len(uv) < len(col):
            name, kind = col[i - len(uv)], "color"
        else:
            name, kind = (f"colors{k}", "color") if shared else (f"uvmap{k}", "uv")
        out.append({"index": k, "name": name, "kind": kind, "shared_topology": shared})
    return out


def _material_names(ids: np.ndarray | None, names: VrmeshNames | None) -> list[str]:
    """Material id -> name: the i-th shader set names the i-th distinct id; gaps are ''."""
    shader = names.shader_sets if names else []
    if ids is None or not shader:
        return list(shader)
    distinct = np.unique(ids)
    if len(distinct) == len(shader) and distinct[0] >= 0 and distinct[-1] < 65536:
        out = [""] * (int(distinct[-1]) + 1)
        for i, n in zip(distinct.tolist(), shader):
            out[i] = n
        return out
    return list(shader)


def _merge_voxels(voxels: list[VrmeshVoxel], names: VrmeshNames | None, path: str | None, name: str) -> TriMesh:
    """One TriMesh from voxels: each voxel's vertex-like arrays appended, its indices offset."""
    parts: dict[str, list[np.ndarray]] = {}
    map_ids = _map_ids(voxels)
    optional = {"normals": CH_NORMALS, "face info": CH_FACE_INFO, "velocities": CH_VELOCITIES,
                **{f"map{cid}": cid for cid in map_ids}}
    present = {key: [v.channel(cid) is not None for v in voxels] for key, cid in optional.items()}
    for key, flags in present.items():
        if any(flags) and not all(flags):
            have, miss = flags.index(True), flags.index(False)
            raise MeshError(f"{channel_label(optional[key])} is in {voxels[have].label} but not in "
                            f"{voxels[miss].label}: cannot merge the voxels", path)
    offsets = {"pos": 0, "nrm": 0, **{f"map{cid}": 0 for cid in map_ids}}

    def add(key: str, arr: np.ndarray) -> None:
        parts.setdefault(key, []).append(arr)

    shared_ids: set[int] = set()
    for vox in voxels:
        vch, fch = vox.channel(CH_VERTICES), vox.channel(CH_FACES)
        if vch is None or fch is None:
            missing = CH_VERTICES if vch is None else CH_FACES
            raise MeshError(f"{vox.label} has no {channel_label(missing)}", path)
        pos = _array(vch, "<f4", vox, path)
        faces = _indices(fch, pos.shape[0], "vertices", fch.count, vox, path)
        add("pos", pos)
        add("faces", faces.astype(np.int32) + offsets["pos"])
        if present["normals"][0]:
            nch = vox.channel(CH_NORMALS)
            nrm = _array(nch, "<f4", vox, path)
            ntri, _ = _topology(vox, nch, nrm.shape[0], faces, path)
            add("nrm", nrm)
            add("nfaces", ntri.astype(np.int32) + offsets["nrm"])
            offsets["nrm"] += nrm.shape[0]
        for cid in map_ids:
            mch = vox.channel(cid)
            vals = _array(mch, "<f4", vox, path)
            mtri, shared = _topology(vox, mch, vals.shape[0], faces, path)
            if shared:
                shared_ids.add(cid)
            key = f"map{cid}"
            add(key, vals)
            add(key + "faces", mtri.astype(np.int32) + offsets[key])
            offsets[key] += vals.shape[0]
        if present["face info"][0]:
            ich = vox.channel(CH_FACE_INFO)
            info = _array(ich, "<i4", vox, path)
            if info.shape[0] != faces.shape[0]:
                raise MeshError(f"at byte {ich.header_offset}: {ich.label} of {vox.label} has {info.shape[0]} "
                                f"faces, the geometry has {faces.shape[0]}", path)
            add("info", info)
        if present["velocities"][0]:
            vel_ch = vox.channel(CH_VELOCITIES)
            vel = _array(vel_ch, "<f4", vox, path)
            if vel.shape[0] != pos.shape[0]:
                raise MeshError(f"at byte {vel_ch.header_offset}: {vel_ch.label} of {vox.label} has "
                                f"{vel.shape[0]} values for {pos.shape[0]} vertices", path)
            add("vel", vel)
        offsets["pos"] += pos.shape[0]

    def cat(key: str, dtype: type) -> np.ndarray:
        return np.concatenate(parts[key]).astype(dtype, copy=False)

    mesh = TriMesh(positions=cat("pos", np.float32), faces=cat("faces", np.int32), name=name)
    if "nrm" in parts:
        mesh.normals, mesh.normal_faces = cat("nrm", np.float32), cat("nfaces", np.int32)
    for info_row in _map_channel_info(voxels, names):
        cid = CH_MAP_VERTICES + info_row["index"]
        mesh.channels.append(MapChannel(info_row["name"], cat(f"map{cid}", np.float32),
                                        cat(f"map{cid}faces", np.int32), info_row["kind"]))
    if "info" in parts:
        info = cat("info", np.int32)
        mesh.smoothing_groups = np.ascontiguousarray(info[:, 0])
        mesh.edge_visibility = np.ascontiguousarray(info[:, 1])
        mesh.material_ids = np.ascontiguousarray(info[:, 2])
    if "vel" in parts:
        mesh.velocities = cat("vel", np.float32)
    mesh.material_names = _material_names(mesh.material_ids, names)
    return mesh


# -------------------------------------------------------------------------------------------- writer

_GEO_VERTEX = FLAG_PLY2VRMESH | FLAG_COMPRESSED | FLAG_VERTEX            # 0x411
_GEO_TOPOLOGY = FLAG_PLY2VRMESH | FLAG_COMPRESSED | FLAG_TOPOLOGY        # 0x412
_GEO_FACE = FLAG_PLY2VRMESH | FLAG_COMPRESSED | FLAG_FACE                # 0x418
_PREVIEW_VERTEX = FLAG_COMPRESSED | FLAG_VERTEX                          # 0x11
_PREVIEW_TOPOLOGY = FLAG_COMPRESSED | FLAG_TOPOLOGY                      # 0x12
_NAMES_FLAGS = FLAG_PLY2VRMESH | FLAG_MAYA_INFO | FLAG_COMPRESSED        # 0x430
_EXPORTER_FLAGS = FLAG_PLY2VRMESH | FLAG_COMPRESSED | FLAG_INFO          # 0x414

EXPORTER_BUILD = f"vrtools {__version__}"


def exporter_text(exporter_info: str | None) -> str:
    """Channel 39's text: given as is when it starts with "Exporter ", else taken as the command
    line of ply2vrmesh's ``Exporter build date: ...;Exporter command line: ...`` form."""
    if exporter_info is not None and exporter_info.startswith("Exporter "):
        return exporter_info
    command = "vrtools.convert.write_vrmesh" if exporter_info is None else exporter_info
    return f"Exporter build date: {EXPORTER_BUILD};Exporter command line: {command}"


@dataclass
class _Prepared:
    """A validated frame: arrays with the dtypes the format stores, channels in file order."""

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    normal_faces: np.ndarray | None
    maps: list[tuple[int, MapChannel, np.ndarray, np.ndarray, bool]]   # (k, channel, values, corners, shared)
    face_info: np.ndarray | None
    velocities: np.ndarray | None
    names: VrmeshNames
    scratch: dict[int, np.ndarray] = field(default_factory=dict)   # per topology size: see _localize

    def localize(self, indices: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_localize` with this frame's scratch table for a topology of ``size`` values."""
        table = self.scratch.get(size)
        if table is None:
            table = self.scratch[size] = np.empty(size, np.int32)
        return _localize(indices, table)


VoxelProgress = Callable[[str, int, int], None]
"""``progress(stage, done, total)``: stage "voxels" after each geometry voxel, "preview" after
each frame's preview voxel."""


def write_vrmesh(path: str | PathLike[str], frames: list[TriMesh], *, faces_per_voxel: int = 10000,
                 preview_faces: int = 9973, preview_type: str = "face_sampling",
                 exporter_info: str | None = None, first_map_channel: int = 1,
                 compression_level: int = 3, progress: VoxelProgress | None = None) -> dict[str, Any]:
    """Write ``frames`` (one TriMesh per animation frame) as a .vrmesh, atomically and
    deterministically; returns ``{"frames", "voxels", "faces", "vertices", "preview_faces", "bytes"}``.

    Each frame is split into geometry voxels of at most ``faces_per_voxel`` triangles followed by
    its preview voxel; one lookup table at the end lists every frame (as ``ply2vrmesh -append``
    leaves it). Map channels are numbered from ``first_map_channel``, UV sets first, then colour
    sets. ``compression_level`` is zlib's (3 compresses these float and index arrays as well as 6,
    in half the time). Voxels go to a temporary file beside ``path`` as they are made (only one
    voxel's bytes are in memory), which is renamed into place at the end."""
    where = str(path)
    _check_options(frames, faces_per_voxel, preview_faces, preview_type, where)
    info_text = _info_text(exporter_info, where)
    with atomic_file(path) as fh, ThreadPoolExecutor(max_workers=_workers()) as pool:
        fh.write(bytes(HEADER_SIZE))                      # filled in at the end
        header, summary = _encode(frames, faces_per_voxel, preview_faces, preview_type, info_text,
                                  first_map_channel, lambda chans: _voxel(chans, compression_level, pool),
                                  fh.write, where, progress)
        fh.seek(0)
        fh.write(header)
    return summary


def encode_vrmesh(frames: list[TriMesh], *, faces_per_voxel: int = 10000, preview_faces: int = 9973,
                  preview_type: str = "face_sampling", exporter_info: str | None = None,
                  first_map_channel: int = 1, compression_level: int = 3,
                  where: str | None = None) -> tuple[bytes, dict[str, Any]]:
    """The bytes :func:`write_vrmesh` writes, and its summary."""
    _check_options(frames, faces_per_voxel, preview_faces, preview_type, where)
    info_text = _info_text(exporter_info, where)
    chunks: list[bytes] = [b""]          # the header, filled in at the end
    with ThreadPoolExecutor(max_workers=_workers()) as pool:
        header, summary = _encode(frames, faces_per_voxel, preview_faces, preview_type, info_text,
                                  first_map_channel, lambda chans: _voxel(chans, compression_level, pool),
                                  chunks.append, where, None)
    chunks[0] = header
    return b"".join(chunks), summary


def _workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


def _check_options(frames: list[TriMesh], faces_per_voxel: int, preview_faces: int, preview_type: str,
                   where: str | None) -> None:
    if not frames:
        raise MeshError("no frames to write", where)
    if faces_per_voxel < 1:
        raise MeshError(f"faces_per_voxel is {faces_per_voxel}: expected at least 1", where)
    if preview_faces < 1:
        raise MeshError(f"preview_faces is {preview_faces}: expected at least 1", where)
    if preview_type not in PREVIEW_TYPES:
        raise MeshError(f"unknown preview type {preview_type!r}: expected one of {', '.join(PREVIEW_TYPES)}", where)


def _info_text(exporter_info: str | None, where: str | None) -> str:
    info_text = exporter_text(exporter_info)
    if "\0" in info_text:
        raise MeshError("exporter_info must not contain a NUL character", where)
    return info_text


def _encode(frames: list[TriMesh], faces_per_voxel: int, preview_faces: int, preview_type: str, info_text: str,
            first_map_channel: int, voxel: Callable[[list], Callable[[], bytes]], sink: Callable[[bytes], Any],
            where: str | None, progress: VoxelProgress | None) -> tuple[bytes, dict[str, Any]]:
    """Encode every frame's voxels to ``sink`` (in file order, after the header) and the lookup
    table; returns the header (which holds the table's offset) and the summary. ``voxel(channels)``
    starts compressing a voxel and returns the function that waits for its bytes, so that the
    next voxel is cut out while the previous one compresses."""
    pos = HEADER_SIZE
    table: list[list[tuple[int, np.ndarray, int]]] = []
    stats = {"frames": len(frames), "voxels": 0, "faces": 0, "vertices": 0, "preview_faces": 0}
    for fi, mesh in enumerate(frames):
        label = f"{where or '<mesh>'} frame {fi}"
        prep = _prepare(mesh, first_map_channel, label)
        entries = []
        boxes = []
        sets = _split_faces(prep.positions, prep.faces, faces_per_voxel)
        pending: tuple[Callable[[], bytes], np.ndarray] | None = None

        n_sets = len(sets)

        def flush(job: tuple[Callable[[], bytes], np.ndarray], done: int) -> None:
            nonlocal pos
            blob = job[0]()
            entries.append((pos, job[1], VOXEL_GEOMETRY))
            sink(blob)
            pos += len(blob)
            if progress is not None:
                progress("voxels", done, n_sets)

        for k in range(n_sets):
            idx = sets[k]
            sets[k] = None                                   # type: ignore[call-overload]  # freed when written
            finish, bbox, nverts = _geometry_voxel(prep, idx, voxel)
            boxes.append(bbox)
            stats["voxels"] += 1
            stats["faces"] += int(idx.shape[0])
            stats["vertices"] += nverts
            del idx
            if pending is not None:        # voxel k is compressing while k - 1 is written
                flush(pending, k)
            pending = (finish, bbox)
        if pending is not None:
            flush(pending, n_sets)
        del sets
        bbox = np.stack([np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)])
        ppos, ptris = preview_triangles(prep.positions, prep.faces, preview_faces, preview_type, where=label)
        blob = voxel([
            (CH_VERTICES, DEP_GEOMETRY, _PREVIEW_VERTEX, 12, ppos),
            (CH_FACES, 0, _PREVIEW_TOPOLOGY, 12, ptris),
            (CH_NAMES, 0, _NAMES_FLAGS, None, encode_names(prep.names)),
            (CH_EXPORTER, 0, _EXPORTER_FLAGS, None, info_text.encode("latin-1", errors="replace") + b"\0"),
        ])()
        entries.append((pos, bbox, VOXEL_PREVIEW))
        sink(blob)
        pos += len(blob)
        stats["preview_faces"] += int(ptris.shape[0])
        table.append(entries)
        del prep
        if progress is not None:
            progress("preview", fi + 1, len(frames))
    tab = bytearray()
    for entries in table:
        tab += _U32.pack(len(entries))
        for off, bbox, flags in entries:
            tab += _VOXEL_ENTRY.pack(off, *bbox.astype(np.float32).reshape(-1).tolist(), flags)
    tab += _U32.pack(0)
    sink(bytes(tab))
    stats["bytes"] = pos + len(tab)
    return _HEADER.pack(MAGIC, VERSION, pos), stats


def _prepare(mesh: TriMesh, first_map_channel: int, where: str) -> _Prepared:
    """Check a frame and convert it to the stored dtypes; refuse anything the format cannot hold."""
    pos = np.asarray(mesh.positions)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] == 0:
        raise MeshError(f"positions must be (n, 3) with n > 0, got {pos.shape}", where)
    pos32 = np.ascontiguousarray(pos, dtype=np.float32)
    if not np.isfinite(pos32).all():
        bad = int(np.argwhere(~np.isfinite(pos32))[0][0])
        raise MeshError(f"vertex {bad} has a NaN or infinite coordinate (as float32)", where)
    faces = _index_array(mesh.faces, None, pos32.shape[0], "faces", "vertex", where)
    t = faces.shape[0]
    if t == 0:
        raise MeshError("the mesh has no triangles", where)
    normals = normal_faces = None
    if (mesh.normals is None) != (mesh.normal_faces is None):
        raise MeshError("normals and normal_faces go together", where)
    if mesh.normals is not None:
        normals = _values(mesh.normals, "normals", where)
        normal_faces = _index_array(mesh.normal_faces, t, normals.shape[0], "normal_faces", "normal", where)
    uv = [c for c in mesh.channels if c.kind != "color"]
    col = [c for c in mesh.channels if c.kind == "color"]
    for c in mesh.channels:
        if c.kind not in ("uv", "color"):
            raise MeshError(f"map channel '{c.name}' has kind {c.kind!r}: expected 'uv' or 'color'", where)
    if first_map_channel < 0 or first_map_channel + len(mesh.channels) > 1000:
        raise MeshError(f"map channels {first_map_channel}..{first_map_channel + len(mesh.channels) - 1} do not "
                        f"fit the format's 0..999", where)
    maps = []
    for i, c in enumerate(uv + col):
        vals = _values(c.values, f"map channel '{c.name}'", where)
        corners = _index_array(c.corners, t, vals.shape[0], f"map channel '{c.name}' corners",
                               f"'{c.name}' value", where)
        shared = c.kind == "color" and vals.shape[0] == pos32.shape[0] and np.array_equal(corners, faces)
        maps.append((first_map_channel + i, c, vals, corners, shared))
    info = None
    per_face = {}
    for attr in ("smoothing_groups", "edge_visibility", "material_ids"):
        arr = getattr(mesh, attr)
        if arr is not None:
            arr = np.asarray(arr)
            if arr.shape != (t,):
                raise MeshError(f"{attr}: shape {arr.shape} for {t} triangles", where)
            if arr.size and (arr.min() < -2**31 or arr.max() >= 2**31):
                raise MeshError(f"{attr}: values do not fit int32", where)
            per_face[attr] = arr.astype(np.int32)
    if per_face:
        info = np.empty((t, 3), dtype=np.int32)
        info[:, 0] = per_face.get("smoothing_groups", 0)
        info[:, 1] = per_face.get("edge_visibility", 7)
        info[:, 2] = per_face.get("material_ids", 0)
    vel = None
    if mesh.velocities is not None:
        vel = _values(mesh.velocities, "velocities", where)
        if vel.shape[0] != pos32.shape[0]:
            raise MeshError(f"velocities: {vel.shape[0]} for {pos32.shape[0]} vertices", where)
    names = VrmeshNames(uv_sets=[c.name or f"uvmap{k}" for k, c, *_ in maps if c.kind != "color"],
                        color_sets=[c.name or f"colors{k}" for k, c, *_ in maps if c.kind == "color"],
                        shader_sets=_shader_sets(mesh, info))
    return _Prepared(pos32, faces, normals, normal_faces, maps, info, vel, names)


def _shader_sets(mesh: TriMesh, info: np.ndarray | None) -> list[str]:
    """One name per distinct material id, ascending: the real name, else 'Shader <id>'."""
    if mesh.material_ids is None:
        first = mesh.material_names[0] if mesh.material_names else ""
        return [first or "default"]
    distinct = np.unique(info[:, 2]).tolist()  # type: ignore[index]
    names = mesh.material_names
    return [names[i] if 0 <= i < len(names) and names[i] else f"Shader {i}" for i in distinct]


def _values(arr: Any, what: str, where: str) -> np.ndarray:
    a = np.asarray(arr)
    if a.ndim == 2 and a.shape[1] == 2:
        a = np.concatenate([a, np.zeros((a.shape[0], 1), dtype=a.dtype)], axis=1)
    if a.ndim != 2 or a.shape[1] != 3:
        raise MeshError(f"{what} must be (m, 3), got {a.shape}", where)
    a32 = np.ascontiguousarray(a, dtype=np.float32)
    if not np.isfinite(a32).all():
        bad = int(np.argwhere(~np.isfinite(a32))[0][0])
        raise MeshError(f"{what}: value {bad} is NaN or infinite (as float32)", where)
    return a32


def _index_array(arr: Any, rows: int | None, limit: int, what: str, target: str, where: str) -> np.ndarray:
    a = np.asarray(arr)
    if rows is not None and a.ndim == 1 and a.shape[0] == 3 * rows:
        a = a.reshape(rows, 3)                     # flat per-corner lists, as MeshData keeps them
    if a.ndim != 2 or a.shape[1] != 3 or (rows is not None and a.shape[0] != rows):
        expected = f"({rows}, 3)" if rows is not None else "(T, 3)"
        raise MeshError(f"{what} must be {expected}, got {a.shape}", where)
    if a.size and not np.issubdtype(a.dtype, np.integer):
        raise MeshError(f"{what} must be integers, got {a.dtype}", where)
    if a.size and (int(a.min()) < 0 or int(a.max()) >= limit):
        bad = int(np.argmax(((a < 0) | (a >= limit)).any(axis=1)))
        raise MeshError(f"{what}: triangle {bad} refers to {target} {a[bad].tolist()}, but there are {limit}", where)
    return np.ascontiguousarray(a, dtype=np.int32)


def _split_faces(positions: np.ndarray, faces: np.ndarray, limit: int) -> list[np.ndarray]:
    """Face index sets of at most ``limit`` faces: split the longest axis of the triangles' bbox at
    the median centroid, again in each half (log2(T / limit) levels); each set ascending."""
    t = faces.shape[0]
    lo = np.empty((3, t), positions.dtype)      # per axis: the triangles' min, max and 3 x centroid
    hi = np.empty((3, t), positions.dtype)      # (rows, so that each node gathers 1-D arrays)
    cent = np.empty((3, t), positions.dtype)
    for a in range(3):
        col = np.ascontiguousarray(positions[:, a])
        c0, c1, c2 = col[faces[:, 0]], col[faces[:, 1]], col[faces[:, 2]]
        np.minimum(np.minimum(c0, c1, out=lo[a]), c2, out=lo[a])
        np.maximum(np.maximum(c0, c1, out=hi[a]), c2, out=hi[a])
        np.add(c0, c1, out=cent[a])
        cent[a] += c2
        del c0, c1, c2
    out: list[np.ndarray] = []
    stack = [np.arange(t, dtype=np.int64)]      # depth first, lower half first
    while stack:
        idx = stack.pop()
        if idx.shape[0] <= limit:
            out.append(np.sort(idx))
            continue
        extent = [hi[a][idx].max() - lo[a][idx].min() for a in range(3)]
        axis = int(np.argmax(extent))
        k = idx.shape[0] // 2
        order = np.argpartition(cent[axis][idx], k)
        stack.append(idx[order[k:]])
        stack.append(idx[order[:k]])
    return out


def _localize(indices: np.ndarray, table: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(used global indices ascending, the triangles re-indexed into them). ``table``: a scratch
    int32 array longer than the largest index (left holding garbage), which saves the inverse
    permutation of ``np.unique``."""
    flat = indices.reshape(-1)
    if table is None:
        used, inverse = np.unique(flat, return_inverse=True)
        return used, inverse.reshape(-1, 3).astype(np.int32)
    s = np.sort(flat)
    first = np.empty(s.shape, bool)
    first[:1] = True
    np.not_equal(s[1:], s[:-1], out=first[1:])
    used = s[first]
    table[used] = np.arange(used.shape[0], dtype=np.int32)
    return used, table[flat].reshape(-1, 3)


def _geometry_voxel(p: _Prepared, idx: np.ndarray, voxel: Callable[[list], Callable[[], bytes]]
                    ) -> tuple[Callable[[], bytes], np.ndarray, int]:
    used, local = p.localize(p.faces[idx], p.positions.shape[0])
    pos = p.positions[used]
    bbox = np.stack([pos.min(axis=0), pos.max(axis=0)])
    chans: list[tuple[int, int, int, int | None, Any]] = [
        (CH_VERTICES, DEP_GEOMETRY, _GEO_VERTEX, 12, pos),
        (CH_FACES, 0, _GEO_TOPOLOGY, 12, local),
    ]
    for k, _c, vals, corners, shared in p.maps:
        if shared:
            chans.append((CH_MAP_VERTICES + k, DEP_GEOMETRY, _GEO_VERTEX, 12, vals[used]))
        else:
            mused, mlocal = p.localize(corners[idx], vals.shape[0])
            chans.append((CH_MAP_VERTICES + k, CH_MAP_FACES + k, _GEO_VERTEX, 12, vals[mused]))
            chans.append((CH_MAP_FACES + k, 0, _GEO_TOPOLOGY, 12, mlocal))
    if p.normals is not None:
        nused, nlocal = p.localize(p.normal_faces[idx], p.normals.shape[0])  # type: ignore[index]
        chans.append((CH_NORMALS, CH_NORMAL_FACES, _GEO_VERTEX, 12, p.normals[nused]))
        chans.append((CH_NORMAL_FACES, 0, _GEO_TOPOLOGY, 12, nlocal))
    if p.face_info is not None:
        chans.append((CH_FACE_INFO, DEP_GEOMETRY, _GEO_FACE, 12, p.face_info[idx]))
    if p.velocities is not None:
        chans.append((CH_VELOCITIES, DEP_GEOMETRY, _GEO_VERTEX, 12, p.velocities[used]))
    return voxel(chans), bbox, int(used.shape[0])


def _pack(raw: bytes, level: int, fields: tuple[int, int, int, int, int]) -> tuple[bytes, int]:
    """A channel's zlib payload and checksum (both release the GIL: run on the pool)."""
    return zlib.compress(raw, level), checksum(*fields, raw)


def _voxel(channels: list[tuple[int, int, int, int | None, Any]], level: int,
           pool: ThreadPoolExecutor) -> Callable[[], bytes]:
    """``numChannels``, the channel headers, the zlib payloads, the checksums. zlib releases the
    GIL, so the channels are compressed on the pool's threads (the bytes do not depend on the
    scheduling); the returned function waits for them and gives the voxel's bytes."""
    headers, sums, jobs = [], [], []
    for cid, dep, flags, esize, value in channels:
        if isinstance(value, np.ndarray):
            dtype = "<i4" if np.issubdtype(value.dtype, np.integer) else "<f4"
            raw = np.ascontiguousarray(value, dtype=dtype).tobytes()
            count = value.shape[0]
        else:
            raw, esize, count = bytes(value), len(value), 1
        assert esize is not None
        headers.append(_CHANNEL_HEADER.pack(esize, count, cid, dep, flags))
        jobs.append(pool.submit(_pack, raw, level, (esize, count, cid, dep, flags)))

    def finish() -> bytes:
        payloads = []
        for job in jobs:
            packed, total = job.result()
            payloads.append(_U32.pack(len(packed)) + packed)
            sums.append(total)
        return b"".join([_U32.pack(len(channels)), *headers, *payloads, struct.pack(f"<{len(sums)}I", *sums)])

    return finish
