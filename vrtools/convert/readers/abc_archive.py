"""Alembic's archive layer on the Ogawa container, read in NumPy (used by :mod:`.abc`).

- Ogawa: a 16-byte header ("Ogawa", a byte that is 0xff once the writer closed the file, the
  version bytes 0 1, the root group's offset as u64), then groups (u64 child count, u64 child
  offsets) and data blocks (u64 size, bytes), all little-endian. A child offset with bit 63 set
  is a data block, else a group; offset 0 is the empty one of either kind.
- AbcCoreOgawa: the root group holds the archive version, the library version, the top object,
  the archive metadata, the time samplings and the indexed metadata. An object group is [its
  properties (a compound), its child objects..., their headers]; a compound group is [one child
  per property..., the property headers]. A scalar sample is one data block, an array sample two
  (values, dimensions); value blocks start with a 16-byte hash (not verified). Leading and
  trailing repeats of a sample are stored once (the headers' first/last changed index).
Bad input raises :class:`MeshError` ``path: message``.
"""

from __future__ import annotations

import logging
import mmap
import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np

from ...vray.mesh import MeshError

log = logging.getLogger(__name__)

OGAWA_MAGIC = b"Ogawa"
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
DATA_BIT = 1 << 63
_OFFSET_MASK = DATA_BIT - 1
ACYCLIC_TIME_PER_CYCLE = float(np.finfo(np.float64).max) / 32.0   # Alembic's acyclic marker

# Alembic PlainOldDataType -> NumPy dtype (12 string, 13 wstring: not numeric)
_POD_DTYPES: dict[int, np.dtype] = {
    0: np.dtype("u1"), 1: np.dtype("u1"), 2: np.dtype("i1"), 3: np.dtype("<u2"), 4: np.dtype("<i2"),
    5: np.dtype("<u4"), 6: np.dtype("<i4"), 7: np.dtype("<u8"), 8: np.dtype("<i8"),
    9: np.dtype("<f2"), 10: np.dtype("<f4"), 11: np.dtype("<f8"),
}
_POD_NAMES = ("bool", "uint8", "int8", "uint16", "int16", "uint32", "int32", "uint64", "int64",
              "float16", "float32", "float64", "string", "wstring")
FLOAT_PODS = (9, 10, 11)
INT_PODS = (1, 2, 3, 4, 5, 6, 7, 8)



# ---------------------------------------------------------------------------------------------
# Ogawa container
# ---------------------------------------------------------------------------------------------

class _Ogawa:
    """The raw container: bounds-checked groups and data blocks of one file's bytes."""

    def __init__(self, buf: bytes | mmap.mmap, where: str) -> None:
        self.buf = buf
        self.size = len(buf)
        self.where = where
        self.root = self._header()

    def fail(self, message: str) -> NoReturn:
        raise MeshError(message, self.where)

    def _header(self) -> int:
        head = bytes(self.buf[:16])
        if head[:8] == HDF5_MAGIC:
            self.fail("HDF5 Alembic is not supported; re-export as Ogawa")
        if len(head) < 16 or head[:5] != OGAWA_MAGIC:
            self.fail("not an Alembic file: the Ogawa header is missing (expected 'Ogawa' at the start)")
        if head[5] != 0xFF:
            self.fail("the Ogawa file was not closed by its writer (incomplete write)")
        version = (head[6] << 8) | head[7]
        if version != 1:
            self.fail(f"unsupported Ogawa version {version} (expected 1)")
        root = struct.unpack_from("<Q", head, 8)[0]
        if root & DATA_BIT:
            self.fail("the root offset points at a data block, not a group")
        return root

    def _u64(self, pos: int, who: str) -> int:
        if pos < 0 or pos + 8 > self.size:
            self.fail(f"{who}: offset {pos} is beyond the end of the file ({self.size} bytes); truncated?")
        return struct.unpack_from("<Q", self.buf, pos)[0]

    def group(self, offset: int, who: str) -> np.ndarray:
        """Child offsets (uint64) of the group at ``offset`` (0: the empty group)."""
        if offset & DATA_BIT:
            self.fail(f"{who}: expected a group, found a data block")
        if offset == 0:
            return np.zeros(0, dtype=np.uint64)
        count = self._u64(offset, who)
        if count > (self.size - offset - 8) // 8:
            self.fail(f"{who}: group at {offset} claims {count} children, more than the file holds; truncated?")
        return np.frombuffer(self.buf, dtype="<u8", count=int(count), offset=offset + 8).astype(np.uint64)

    def data(self, offset: int, who: str) -> memoryview:
        """The bytes of the data block at ``offset`` (with bit 63 set; 0 payload: empty)."""
        if not offset & DATA_BIT:
            self.fail(f"{who}: expected a data block, found a group")
        pos = offset & _OFFSET_MASK
        if pos == 0:
            return memoryview(b"")
        size = self._u64(pos, who)
        if size > self.size - pos - 8:
            self.fail(f"{who}: data block at {pos} claims {size} bytes, more than the file holds; truncated?")
        return memoryview(self.buf)[pos + 8: pos + 8 + size]


def is_data(offset: int) -> bool:
    return bool(int(offset) & DATA_BIT)


# ---------------------------------------------------------------------------------------------
# Alembic archive: time samplings, metadata, objects, properties
# ---------------------------------------------------------------------------------------------

@dataclass
class TimeSampling:
    """Alembic's time sampling: uniform (one stored time, ``time_per_cycle`` apart), cyclic
    (several stored times repeating every ``time_per_cycle``) or acyclic (every time stored)."""

    time_per_cycle: float
    times: np.ndarray            # stored times (float64)
    max_sample: int = 0

    @property
    def kind(self) -> str:
        if self.time_per_cycle >= ACYCLIC_TIME_PER_CYCLE * 0.999:
            return "acyclic"
        return "uniform" if self.times.shape[0] == 1 else "cyclic"

    def sample_times(self, n: int, who: str = "", where: str | None = None) -> np.ndarray:
        """The times of samples 0..n-1."""
        i = np.arange(n, dtype=np.int64)
        m = self.times.shape[0]
        if self.kind == "acyclic":
            if n > m:
                raise MeshError(f"{who}: {n} samples but its acyclic time sampling lists {m} times", where)
            return self.times[:n].astype(np.float64)
        return self.times[i % m] + (i // m) * self.time_per_cycle

    def frame_time(self) -> float | None:
        """Seconds per frame when the sampling is uniform or cyclic (one cycle per frame)."""
        if self.kind == "acyclic" or not np.isfinite(self.time_per_cycle) or self.time_per_cycle <= 0:
            return None
        return float(self.time_per_cycle)


def parse_metadata(text: str) -> dict[str, str]:
    """Alembic metadata: ``key=value`` pairs separated by ';'."""
    out: dict[str, str] = {}
    for item in text.split(";"):
        if not item:
            continue
        key, _, value = item.partition("=")
        out[key] = value
    return out


def parse_time_samplings(raw: bytes, where: str) -> list[TimeSampling]:
    """Child 4 of the root: (u32 max sample, f64 time per cycle, u32 count, count f64) repeated."""
    out: list[TimeSampling] = []
    pos, size = 0, len(raw)
    while pos < size:
        if pos + 16 > size:
            raise MeshError("time samplings: truncated entry", where)
        max_sample, tpc, count = struct.unpack_from("<IdI", raw, pos)
        pos += 16
        if count * 8 > size - pos:
            raise MeshError(f"time samplings: {count} times do not fit in the block", where)
        times = np.frombuffer(raw, dtype="<f8", count=count, offset=pos).astype(np.float64)
        pos += 8 * count
        if count == 0:
            raise MeshError("time samplings: an entry lists no times", where)
        out.append(TimeSampling(float(tpc), times, int(max_sample)))
    if not out:   # Alembic always writes index 0; be lenient with writers that did not
        out.append(TimeSampling(1.0, np.zeros(1)))
    return out


def parse_indexed_metadata(raw: bytes, where: str) -> list[dict[str, str]]:
    """Child 5 of the root: (u8 size, string) repeated; index 0 is the empty metadata."""
    out: list[dict[str, str]] = [{}]
    pos = 0
    while pos < len(raw):
        n = raw[pos]
        pos += 1
        if pos + n > len(raw):
            raise MeshError("indexed metadata: truncated entry", where)
        out.append(parse_metadata(raw[pos:pos + n].decode("utf-8", "replace")))
        pos += n
    return out


@dataclass
class PropertyHeader:
    """One property of a compound, as its header describes it."""

    name: str
    kind: str                    # "compound", "scalar" or "array"
    offset: int                  # the property's group in the file
    meta: dict[str, str]
    pod: int = 0
    extent: int = 1
    num_samples: int = 0
    first_changed: int = 0
    last_changed: int = 0
    time_sampling: int = 0
    homogeneous: bool = True

    @property
    def pod_name(self) -> str:
        return _POD_NAMES[self.pod] if 0 <= self.pod < len(_POD_NAMES) else f"pod{self.pod}"

    def stored_index(self, index: int) -> int:
        """Which stored sample holds sample ``index`` (repeats at both ends are stored once)."""
        if index < self.first_changed or (self.first_changed == 0 and self.last_changed == 0):
            return 0
        if index >= self.last_changed:
            return self.last_changed - self.first_changed + 1
        return index - self.first_changed + 1


def _uint_with_hint(raw: bytes, pos: int, hint: int, where: str) -> tuple[int, int]:
    """A u8, u16 or u32 (size hint 0, 1, 2) at ``pos``; the value and the next position."""
    if hint > 2:
        raise MeshError("property headers: bad size hint 3", where)
    width = (1, 2, 4)[hint]
    if pos + width > len(raw):
        raise MeshError("property headers: truncated", where)
    return int.from_bytes(raw[pos:pos + width], "little"), pos + width


def parse_property_headers(raw: bytes, children: np.ndarray, indexed: list[dict[str, str]],
                           where: str, who: str) -> list[PropertyHeader]:
    """The last child of a compound group: one header per property, in child order."""
    out: list[PropertyHeader] = []
    pos = 0
    while pos < len(raw):
        if pos + 4 > len(raw):
            raise MeshError(f"{who}: truncated property header", where)
        info = struct.unpack_from("<I", raw, pos)[0]
        pos += 4
        ptype = info & 0x3
        hint = (info >> 2) & 0x3
        if len(out) >= children.shape[0] - 1:
            raise MeshError(f"{who}: more property headers than property groups", where)
        h = PropertyHeader("", "compound" if ptype == 0 else "scalar" if ptype == 1 else "array",
                           int(children[len(out)]), {})
        if h.kind != "compound":
            h.pod = (info >> 4) & 0xF
            if h.pod > 13:
                raise MeshError(f"{who}: unknown data type {h.pod}", where)
            h.extent = (info >> 12) & 0xFF
            h.homogeneous = bool(info & 0x400)
            h.num_samples, pos = _uint_with_hint(raw, pos, hint, where)
            if info & 0x200:
                h.first_changed, pos = _uint_with_hint(raw, pos, hint, where)
                h.last_changed, pos = _uint_with_hint(raw, pos, hint, where)
            elif info & 0x800:
                h.first_changed = h.last_changed = 0
            else:
                h.first_changed, h.last_changed = 1, max(h.num_samples - 1, 0)
            if info & 0x100:
                h.time_sampling, pos = _uint_with_hint(raw, pos, hint, where)
        n_name, pos = _uint_with_hint(raw, pos, hint, where)
        if pos + n_name > len(raw):
            raise MeshError(f"{who}: truncated property name", where)
        h.name = bytes(raw[pos:pos + n_name]).decode("utf-8", "replace")
        pos += n_name
        meta_index = (info >> 20) & 0xFF
        if meta_index == 0xFF:
            n_meta, pos = _uint_with_hint(raw, pos, hint, where)
            if pos + n_meta > len(raw):
                raise MeshError(f"{who}: truncated metadata of property '{h.name}'", where)
            h.meta = parse_metadata(bytes(raw[pos:pos + n_meta]).decode("utf-8", "replace"))
            pos += n_meta
        elif meta_index < len(indexed):
            h.meta = indexed[meta_index]
        else:
            raise MeshError(f"{who}: property '{h.name}' refers to metadata {meta_index}, "
                            f"but {len(indexed)} are indexed", where)
        out.append(h)
    return out


@dataclass
class AbcObject:
    """One object of the hierarchy: its name, full path, metadata and group."""

    name: str
    path: str
    meta: dict[str, str]
    offset: int

    @property
    def schema(self) -> str:
        return self.meta.get("schema", "")


class Archive:
    """An opened Ogawa Alembic file: objects, compounds and samples, every read bounds-checked."""

    def __init__(self, path: str | Path) -> None:
        self.where = str(path)
        buf = _map_file(path)
        self.ogawa = _Ogawa(buf, self.where)
        root = self.ogawa.group(self.ogawa.root, "root group")
        kinds = [is_data(c) for c in root[:6]]
        if root.shape[0] < 6 or kinds != [True, True, False, True, True, True]:
            self.fail("not an Alembic archive: the root group does not have the archive layout")
        version = self.data(int(root[0]), "archive version")
        if len(version) != 4 or struct.unpack("<i", version)[0] != 0:
            self.fail("unsupported Alembic archive version")
        lib = self.data(int(root[1]), "library version")
        self.library_version = struct.unpack("<i", lib)[0] if len(lib) == 4 else 0
        self.top_offset = int(root[2])
        self.metadata = parse_metadata(bytes(self.data(int(root[3]), "archive metadata")).decode("utf-8", "replace"))
        self.time_samplings = parse_time_samplings(bytes(self.data(int(root[4]), "time samplings")), self.where)
        self.indexed_metadata = parse_indexed_metadata(bytes(self.data(int(root[5]), "indexed metadata")), self.where)
        self._compounds: dict[int, dict[str, PropertyHeader]] = {}

    def fail(self, message: str) -> NoReturn:
        raise MeshError(message, self.where)

    def data(self, offset: int, who: str) -> memoryview:
        return self.ogawa.data(offset, who)

    @property
    def top(self) -> AbcObject:
        return AbcObject("ABC", "/", self.metadata, self.top_offset)

    def children(self, obj: AbcObject) -> list[AbcObject]:
        """Child objects, in file order."""
        kids = self.ogawa.group(obj.offset, f"object {obj.path}")
        if kids.shape[0] == 0 or not is_data(kids[-1]):
            return []
        raw = bytes(self.data(int(kids[-1]), f"object {obj.path}: child headers"))
        if len(raw) <= 32:
            return []
        raw = raw[:-32]                  # properties hash and children hash
        out: list[AbcObject] = []
        pos = 0
        while pos < len(raw):
            if pos + 4 > len(raw):
                self.fail(f"object {obj.path}: truncated child header")
            n = struct.unpack_from("<I", raw, pos)[0]
            pos += 4
            if pos + n + 1 > len(raw):
                self.fail(f"object {obj.path}: truncated child name")
            name = raw[pos:pos + n].decode("utf-8", "replace")
            pos += n
            meta_index = raw[pos]
            pos += 1
            if meta_index == 0xFF:
                if pos + 4 > len(raw):
                    self.fail(f"object {obj.path}: truncated child metadata")
                m = struct.unpack_from("<I", raw, pos)[0]
                pos += 4
                if pos + m > len(raw):
                    self.fail(f"object {obj.path}: truncated child metadata")
                meta = parse_metadata(raw[pos:pos + m].decode("utf-8", "replace"))
                pos += m
            elif meta_index < len(self.indexed_metadata):
                meta = self.indexed_metadata[meta_index]
            else:
                self.fail(f"object {obj.path}: child '{name}' refers to metadata {meta_index}, "
                          f"but {len(self.indexed_metadata)} are indexed")
            slot = len(out) + 1
            if slot >= kids.shape[0] - 1 or is_data(kids[slot]):
                self.fail(f"object {obj.path}: child '{name}' has no object group")
            child_path = (obj.path.rstrip("/") + "/" + name)
            out.append(AbcObject(name, child_path, meta, int(kids[slot])))
        return out

    def properties(self, obj: AbcObject) -> dict[str, PropertyHeader]:
        """The object's top compound of properties."""
        kids = self.ogawa.group(obj.offset, f"object {obj.path}")
        if kids.shape[0] == 0 or is_data(kids[0]):
            return {}
        return self._compound(int(kids[0]), f"object {obj.path}")

    def compound(self, header: PropertyHeader, who: str) -> dict[str, PropertyHeader]:
        if header.kind != "compound":
            self.fail(f"{who}: property '{header.name}' is a {header.kind}, expected a compound")
        return self._compound(header.offset, f"{who}/{header.name}")

    def _compound(self, offset: int, who: str) -> dict[str, PropertyHeader]:
        cached = self._compounds.get(offset)
        if cached is not None:
            return cached
        kids = self.ogawa.group(offset, who)
        out: dict[str, PropertyHeader] = {}
        if kids.shape[0] and is_data(kids[-1]):
            raw = bytes(self.data(int(kids[-1]), f"{who}: property headers"))
            for h in parse_property_headers(raw, kids, self.indexed_metadata, self.where, who):
                out[h.name] = h
        self._compounds[offset] = out
        return out

    def sampling(self, header: PropertyHeader, who: str) -> TimeSampling:
        if header.time_sampling >= len(self.time_samplings):
            self.fail(f"{who}: time sampling {header.time_sampling} does not exist "
                      f"({len(self.time_samplings)} in the file)")
        return self.time_samplings[header.time_sampling]

    def sample_times(self, header: PropertyHeader, who: str) -> np.ndarray:
        return self.sampling(header, who).sample_times(header.num_samples, who, self.where)

    def index_at(self, header: PropertyHeader, time: float | None, who: str) -> int:
        """Alembic's floor index: the last sample at or before ``time`` (sample 0 when None)."""
        if header.num_samples == 0:
            self.fail(f"{who}: the property has no samples")
        if time is None or header.num_samples == 1:
            return 0
        times = self.sample_times(header, who)
        i = int(np.searchsorted(times, time + 1e-9 * max(1.0, abs(time)), side="right")) - 1
        return min(max(i, 0), header.num_samples - 1)

    def read(self, header: PropertyHeader, index: int, who: str) -> np.ndarray:
        """Sample ``index`` of a numeric scalar or array property: (count, extent) for arrays,
        (extent,) for scalars, in the stored dtype."""
        if header.kind == "compound":
            self.fail(f"{who}: is a compound, not a value")
        if header.pod not in _POD_DTYPES:
            self.fail(f"{who}: {header.pod_name} values are not numeric")
        if not 0 <= index < header.num_samples:
            self.fail(f"{who}: sample {index} requested, the property has {header.num_samples}")
        if header.extent == 0:
            self.fail(f"{who}: extent 0")
        kids = self.ogawa.group(header.offset, who)
        stored = header.stored_index(index)
        dtype = _POD_DTYPES[header.pod]
        slot = stored if header.kind == "scalar" else 2 * stored
        if slot >= kids.shape[0]:
            self.fail(f"{who}: sample {index} is not stored (the property group has {kids.shape[0]} children)")
        raw = self.data(int(kids[slot]), who)
        if len(raw) == 0:
            values = np.zeros(0, dtype=dtype)
        else:
            if len(raw) < 16:
                self.fail(f"{who}: sample {index} is shorter than its 16-byte key")
            payload = raw[16:]
            point = dtype.itemsize * header.extent
            if len(payload) % point:
                self.fail(f"{who}: sample {index} has {len(payload)} bytes, not a whole number of "
                          f"{header.pod_name}[{header.extent}] values")
            values = np.frombuffer(payload, dtype=dtype)
        if header.kind == "scalar":
            if values.shape[0] != header.extent:
                self.fail(f"{who}: scalar sample {index} has {values.shape[0]} values, expected {header.extent}")
            return values.copy()
        values = values.reshape(-1, header.extent)
        if slot + 1 < kids.shape[0]:
            dims_raw = self.data(int(kids[slot + 1]), f"{who}: dimensions")
            if len(dims_raw):
                if len(dims_raw) % 8:
                    self.fail(f"{who}: dimensions of sample {index} are not u64 values")
                dims = np.frombuffer(dims_raw, dtype="<u8")
                if int(np.prod(dims.astype(object))) != values.shape[0]:
                    self.fail(f"{who}: sample {index} has dimensions {dims.tolist()} for "
                              f"{values.shape[0]} values")
        return values.copy()


def _map_file(path: str | Path) -> bytes | mmap.mmap:
    """The file's bytes (memory-mapped when large)."""
    where = str(path)
    if not os.path.isfile(path):
        raise MeshError("no such file", where)
    size = os.path.getsize(path)
    if size < 16:
        with open(path, "rb") as f:
            head = f.read()
        if head.startswith(HDF5_MAGIC):
            raise MeshError("HDF5 Alembic is not supported; re-export as Ogawa", where)
        raise MeshError(f"not an Alembic file: {size} bytes, shorter than the 16-byte Ogawa header", where)
    if size < (1 << 24):
        return Path(path).read_bytes()
    with open(path, "rb") as f:
        return mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)


# ---------------------------------------------------------------------------------------------
# Xforms
# ---------------------------------------------------------------------------------------------
