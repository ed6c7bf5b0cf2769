"""Read .vrmesh files: every frame, voxel and channel, checked, and each frame's geometry voxels
merged into one :class:`~vrtools.vray.mesh.TriMesh`.

Established from the corpus files (``shared/corpus/vrmesh``, ply2vrmesh 2014):

* vertex positions are stored in object space, not relative to the voxel's bbox: "local to the
  voxel" means that each voxel has its own vertex list (vertices on a border are duplicated) and
  indexes it from 0. In grid.vrmesh every voxel's positions equal their object coordinates and the
  voxel bbox is exactly their min/max.
* in the names channel, the i-th shader set name belongs to the i-th distinct material id of the
  frame in ascending order (tvs.vrmesh: ids 3 and 4 -> "Shader 3", "Shader 4").
* map channels are named in ascending channel-id order: the UV set names first, then the colour
  set names. An unnamed channel that shares the geometry topology (dep 1) is a vertex-colour set,
  as ply2vrmesh writes PLY colours (tri.vrmesh); other unnamed channels are read as UV sets. Each
  channel read keeps its number in ``MapChannel.index``.
"""

from __future__ import annotations

import functools
import struct
import zlib
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ..mesh import MapChannel, MeshError, TriMesh, read_input
from .format import (CH_EXPORTER, CH_FACE_INFO, CH_FACES, CH_MAP_FACES, CH_MAP_VERTICES, CH_NAMES, CH_NORMALS,
                     CH_VELOCITIES, CH_VERTICES, CHANNEL_HEADER, DEP_GEOMETRY, FLAG_COMPRESSED, HEADER,
                     HEADER_SIZE, MAGIC, MAX_ZLIB_RATIO, U32, VOXEL_ENTRY, VOXEL_GEOMETRY, VOXEL_PREVIEW,
                     VrmeshNames, channel_label, checksum, parse_names)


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


def _names_the_file(fn: Any) -> Any:
    """A VrmeshFile method whose lazily decoded channels (the names list) raise MeshError without
    a path: the error names the file."""
    @functools.wraps(fn)
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return fn(self, *args, **kwargs)
        except MeshError as err:
            if err.path is None:
                raise MeshError(err.message, self.path) from None
            raise
    return wrapper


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

    @_names_the_file
    def mesh(self, frame: int = 0) -> TriMesh:
        """All geometry voxels of ``frame`` merged into one mesh (border vertices stay duplicated)."""
        fr = self._frame(frame)
        voxels = fr.geometry_voxels
        if not voxels:
            raise MeshError(f"frame {frame} has no geometry voxel", self.path)
        return _merge_voxels(voxels, fr.names, self.path, name=Path(self.path).stem if self.path else "vrmesh")

    @_names_the_file
    def preview(self, frame: int = 0) -> TriMesh | None:
        """The preview voxel's mesh, or None when the frame has none."""
        fr = self._frame(frame)
        pv = fr.preview_voxel
        if pv is None:
            return None
        return _merge_voxels([pv], fr.names, self.path, name="preview")

    @_names_the_file
    def map_channel_info(self, frame: int = 0) -> list[dict[str, Any]]:
        """``[{"index": k, "name": ..., "kind": "uv"|"color", "shared_topology": bool}]`` in id order."""
        fr = self._frame(frame)
        return _map_channel_info(fr.geometry_voxels, fr.names)

    @_names_the_file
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
    magic, version, table = HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise MeshError(f"at byte 0: bad magic {magic!r}: expected {MAGIC!r} (not a .vrmesh file)", path)
    if not HEADER_SIZE <= table <= size - 4:
        raise MeshError(f"at byte 11: the lookup table offset {table} is outside the file "
                        f"(expected {HEADER_SIZE}..{size - 4})", path)
    frames: list[VrmeshFrame] = []
    shared: dict[int, list[VrmeshChannel]] = {}       # voxel offset -> its channels, decoded once
    budget = InflateBudget(MAX_ZLIB_RATIO * size + (1 << 20))
    pos = table
    while True:
        if pos + 4 > size:
            raise MeshError(f"at byte {pos}: the lookup table is not ended by a 0 (the file ends at {size})", path)
        (count,) = U32.unpack_from(data, pos)
        pos += 4
        if count == 0:
            break
        if pos + count * VOXEL_ENTRY.size > size:
            raise MeshError(f"at byte {pos - 4}: frame {len(frames)} lists {count} voxels "
                            f"({count * VOXEL_ENTRY.size} bytes), past the end of the file at {size}", path)
        voxels = []
        for i in range(count):
            entry = pos + i * VOXEL_ENTRY.size
            offset, *box, flags = VOXEL_ENTRY.unpack_from(data, entry)
            bbox = np.array(box, dtype=np.float32).reshape(2, 3)
            channels = shared.get(offset)
            if channels is None:
                channels = shared[offset] = _read_channels(data, offset, entry, len(frames), i, path, budget)
            voxels.append(VrmeshVoxel(i, len(frames), offset, bbox, flags, channels))
        pos += count * VOXEL_ENTRY.size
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


class InflateBudget:
    """What one file's compressed channels may inflate to in all: no real file exceeds the zlib
    ratio times its own size, so a voxel table that points many voxels at overlapping streams is
    refused instead of inflating them over and over."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.remaining = limit

    def take(self, n: int, where: str, path: str | None) -> None:
        if n > self.remaining:
            raise MeshError(f"{where}: the file's channels would inflate to more than {self.limit} bytes in all "
                            f"({MAX_ZLIB_RATIO}x the file's size): a crafted or corrupt voxel table", path)
        self.remaining -= n


def _read_channels(data: bytes, offset: int, entry: int, frame: int, index: int,
                   path: str | None, budget: InflateBudget | None = None) -> list[VrmeshChannel]:
    size = len(data)
    where = f"voxel {index} of frame {frame}"
    if not HEADER_SIZE <= offset <= size - 4:
        raise MeshError(f"at byte {entry}: {where} starts at {offset}, outside the file (size {size})", path)
    (nch,) = U32.unpack_from(data, offset)
    pos = offset + 4
    if pos + nch * (CHANNEL_HEADER.size + 4) > size:
        raise MeshError(f"at byte {offset}: {where} claims {nch} channels, whose headers and checksums "
                        f"alone would run past the end of the file at {size}", path)
    headers = []
    for c in range(nch):
        headers.append((pos, *CHANNEL_HEADER.unpack_from(data, pos)))
        pos += CHANNEL_HEADER.size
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
            (csize,) = U32.unpack_from(data, pos)
            pos += 4
            if pos + csize > size:
                raise MeshError(f"at byte {pos - 4}: {label}: {csize} compressed bytes run past the end of the "
                                f"file at {size}", path)
            if expected > csize * MAX_ZLIB_RATIO + 64:
                raise MeshError(f"at byte {hpos}: {label}: {count} elements of {esize} bytes cannot come from "
                                f"{csize} compressed bytes", path)
            if budget is not None:
                budget.take(expected, f"at byte {hpos}: {label}", path)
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
                                        cat(f"map{cid}faces", np.int32), info_row["kind"], info_row["index"]))
    if "info" in parts:
        info = cat("info", np.int32)
        mesh.smoothing_groups = np.ascontiguousarray(info[:, 0])
        mesh.edge_visibility = np.ascontiguousarray(info[:, 1])
        mesh.material_ids = np.ascontiguousarray(info[:, 2])
    if "vel" in parts:
        mesh.velocities = cat("vel", np.float32)
    mesh.material_names = _material_names(mesh.material_ids, names)
    return mesh
