"""The .vrmesh layout of ``shared/reference/vrmesh-format.md``: constants, channel ids and flags,
the channel checksum and the names and exporter-info channels' codecs (what reader and writer share).

A file is a 19-byte header, voxels (each a list of channels, zlib-compressed, with checksums) and,
at the end, a lookup table listing each animation frame's voxels. Each frame has geometry voxels of
at most ``faces_per_voxel`` triangles and one preview voxel, written last, that also carries the
names (UV sets, colour sets, shader sets) and the exporter info.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np

from ..mesh import MeshError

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


HEADER = struct.Struct("<7sIQ")                     # magic, version, lookup table offset
VOXEL_ENTRY = struct.Struct("<Q6fI")                # voxel offset, bbox min and max, voxel flags
CHANNEL_HEADER = struct.Struct("<IIHHI")            # element size, count, channel id, dep id, flags
U32 = struct.Struct("<I")
MAX_ZLIB_RATIO = 1032          # deflate cannot expand by more than this: caps what a size may claim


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


@dataclass
class VrmeshNames:
    """Channel 8: UV set names, colour set names, an unknown word (1 in every sample), shader set names."""

    uv_sets: list[str] = field(default_factory=list)
    color_sets: list[str] = field(default_factory=list)
    marker: int = 1
    shader_sets: list[str] = field(default_factory=list)


def parse_names(raw: bytes, *, where: str = "names channel") -> VrmeshNames:
    """Channel 8: ``uint32 n; n x {uint32 len; bytes}`` for UV sets, then colour sets, then a uint32,
    then the shader sets. Missing trailing parts are read as empty."""
    pos = 0

    def u32() -> int:
        nonlocal pos
        if pos + 4 > len(raw):
            raise MeshError(f"{where}: byte {pos} of its {len(raw)}: the names list is truncated")
        (v,) = U32.unpack_from(raw, pos)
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
            out += U32.pack(names.marker)
            continue
        out += U32.pack(len(group))
        for name in group:
            b = name.encode("utf-8")
            out += U32.pack(len(b)) + b
    return bytes(out)


def parse_exporter_info(text: str) -> dict[str, str]:
    """``"Exporter build date: X;Exporter command line: Y"`` -> ``{"build date": X, "command line": Y}``."""
    out = {}
    for part in text.split(";"):
        key, sep, value = part.partition(":")
        if sep and key.strip().startswith("Exporter "):
            out[key.strip()[len("Exporter "):]] = value.strip()
    return out
