"""A second, deliberately naive .vrmesh reader written from shared/reference/vrmesh-format.md alone.

Plain ``struct`` and ``zlib``, no NumPy and nothing from vrtools, so that the library's writer is
checked by code that shares none of its assumptions. Meant for the small files the tests write.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path


class SpecError(Exception):
    """The file does not follow the documented layout."""


def read(path: str | Path) -> dict:
    """``{"version", "table_offset", "size", "frames": [[voxel, ...], ...]}``; each voxel is
    ``{"offset", "bbox", "flags", "channels": [channel, ...]}`` and each channel
    ``{"id", "dep", "flags", "element_size", "count", "data", "stored_checksum", "checksum"}``."""
    data = Path(path).read_bytes()
    if data[:7] != b"vrmesh\x00":
        raise SpecError("bad magic")
    version, table_offset = struct.unpack("<IQ", data[7:19])
    frames = []
    pos = table_offset
    while True:
        (num_voxels,) = struct.unpack("<I", data[pos:pos + 4])
        pos += 4
        if num_voxels == 0:
            break
        voxels = []
        for _ in range(num_voxels):
            fields = struct.unpack("<Q6fI", data[pos:pos + 36])
            pos += 36
            voxels.append({"offset": fields[0], "bbox": (fields[1:4], fields[4:7]), "flags": fields[7],
                           "channels": read_voxel(data, fields[0])})
        frames.append(voxels)
    if pos != len(data):
        raise SpecError(f"{len(data) - pos} bytes after the lookup table")
    return {"version": version, "table_offset": table_offset, "size": len(data), "frames": frames}


def read_voxel(data: bytes, offset: int) -> list[dict]:
    (num_channels,) = struct.unpack("<I", data[offset:offset + 4])
    pos = offset + 4
    channels = []
    for _ in range(num_channels):
        element_size, count, cid, dep, flags = struct.unpack("<IIHHI", data[pos:pos + 16])
        pos += 16
        channels.append({"id": cid, "dep": dep, "flags": flags, "element_size": element_size, "count": count})
    for ch in channels:
        if ch["flags"] & 16:
            (csize,) = struct.unpack("<I", data[pos:pos + 4])
            pos += 4
            ch["data"] = zlib.decompress(data[pos:pos + csize])
            pos += csize
        else:
            n = ch["element_size"] * ch["count"]
            ch["data"] = data[pos:pos + n]
            pos += n
        if len(ch["data"]) != ch["element_size"] * ch["count"]:
            raise SpecError(f"channel {ch['id']}: {len(ch['data'])} bytes, expected "
                            f"{ch['element_size']} x {ch['count']}")
    for ch in channels:
        (ch["stored_checksum"],) = struct.unpack("<I", data[pos:pos + 4])
        pos += 4
        ch["checksum"] = spec_checksum(ch)
    return channels


def spec_checksum(ch: dict) -> int:
    """Sum of the five header fields, every uint32 word of the data and each trailing byte, mod 2**32."""
    raw = ch["data"]
    total = ch["element_size"] + ch["count"] + ch["id"] + ch["dep"] + ch["flags"]
    whole = len(raw) - len(raw) % 4
    for (word,) in struct.iter_unpack("<I", raw[:whole]):
        total += word
    for byte in raw[whole:]:
        total += byte
    return total % 2**32


def by_id(voxel: dict) -> dict[int, dict]:
    return {ch["id"]: ch for ch in voxel["channels"]}


def triples(ch: dict, fmt: str) -> list[tuple]:
    """A 12-byte-element channel as a list of 3-tuples (``fmt`` is ``"f"`` or ``"i"``)."""
    return list(struct.iter_unpack("<3" + fmt, ch["data"]))


def names(ch: dict) -> dict:
    """Channel 8: UV set names, colour set names, the word after them, shader set names."""
    raw, pos = ch["data"], 0

    def word() -> int:
        nonlocal pos
        (v,) = struct.unpack("<I", raw[pos:pos + 4])
        pos += 4
        return v

    def name_list() -> list[str]:
        nonlocal pos
        out = []
        for _ in range(word()):
            n = word()
            out.append(raw[pos:pos + n].decode("utf-8"))
            pos += n
        return out

    result = {"uv": name_list(), "color": name_list(), "word": word(), "shaders": name_list()}
    if pos != len(raw):
        raise SpecError(f"names channel: {len(raw) - pos} bytes left over")
    return result


def corner_values(vox: dict, values_id: int) -> list[tuple]:
    """Per triangle, the three corner values of a vertex channel, through its dep topology
    (dep 1 = the geometry's triangles)."""
    chans = by_id(vox)
    values = triples(chans[values_id], "f")
    topo = triples(chans[chans[values_id]["dep"]], "i")
    return [(values[a], values[b], values[c]) for a, b, c in topo]


def triangles(vox: dict) -> list[dict]:
    """Every triangle of a voxel with its corner positions, normals, map channel values, face info
    and corner velocities: what a renderer would see."""
    chans = by_id(vox)
    corners = corner_values(vox, 0)
    per_tri = [{"pos": c} for c in corners]
    if 4 in chans:
        for t, n in zip(per_tri, corner_values(vox, 4)):
            t["normals"] = n
    for cid in sorted(c for c in chans if 1000 <= c < 2000):
        for t, v in zip(per_tri, corner_values(vox, cid)):
            t.setdefault("maps", {})[cid - 1000] = v
    if 6 in chans:
        for t, info in zip(per_tri, triples(chans[6], "i")):
            t["smoothing"], t["edges"], t["mtl"] = info
    if 7 in chans:
        for t, v in zip(per_tri, corner_values(vox, 7)):
            t["velocity"] = v
    return per_tri
