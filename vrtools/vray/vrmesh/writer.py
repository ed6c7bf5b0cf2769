"""Write .vrmesh files as ply2vrmesh does, deterministically.

The writer numbers map channels from ``first_map_channel`` with the UV sets first, then the colour
sets, so that the reader's naming rule gives the names back. A colour set whose triangles are the
geometry's, with one colour per vertex, shares the geometry topology (dep 1) as in tri.vrmesh;
every other channel gets its own 2000+k topology, as ply2vrmesh does for UVs (grid.vrmesh).

The writer streams: each voxel is compressed (zlib and the checksums on a thread pool, while the
next voxel is cut out) and written to a temporary file as soon as it is done, and the header,
which holds the lookup table's offset, is written last; the file is renamed into place at the end.
"""

from __future__ import annotations

import struct
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Callable

import numpy as np

from ..._fsutil import atomic_file
from ...tasks import available_cores
from ...version import __version__
from ..mesh import MapChannel, MeshError, TriMesh
from .format import (CH_EXPORTER, CH_FACE_INFO, CH_FACES, CH_MAP_FACES, CH_MAP_VERTICES, CH_NAMES, CH_NORMAL_FACES,
                     CH_NORMALS, CH_VELOCITIES, CH_VERTICES, CHANNEL_HEADER, DEP_GEOMETRY, FLAG_COMPRESSED,
                     FLAG_FACE, FLAG_INFO, FLAG_MAYA_INFO, FLAG_PLY2VRMESH, FLAG_TOPOLOGY, FLAG_VERTEX, HEADER,
                     HEADER_SIZE, MAGIC, U32, VERSION, VOXEL_ENTRY, VOXEL_GEOMETRY, VOXEL_PREVIEW, VrmeshNames,
                     checksum, encode_names)
from .preview import PREVIEW_TYPES, preview_triangles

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
    """Threads that compress voxels: the cores this process may use (a pinned or cgroup-limited
    worker gets as many threads as cores), at most 4."""
    return min(4, available_cores())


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
        tab += U32.pack(len(entries))
        for off, bbox, flags in entries:
            tab += VOXEL_ENTRY.pack(off, *bbox.astype(np.float32).reshape(-1).tolist(), flags)
    tab += U32.pack(0)
    sink(bytes(tab))
    stats["bytes"] = pos + len(tab)
    return HEADER.pack(MAGIC, VERSION, pos), stats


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
        headers.append(CHANNEL_HEADER.pack(esize, count, cid, dep, flags))
        jobs.append(pool.submit(_pack, raw, level, (esize, count, cid, dep, flags)))

    def finish() -> bytes:
        payloads = []
        for job in jobs:
            packed, total = job.result()
            payloads.append(U32.pack(len(packed)) + packed)
            sums.append(total)
        return b"".join([U32.pack(len(channels)), *headers, *payloads, struct.pack(f"<{len(sums)}I", *sums)])

    return finish
