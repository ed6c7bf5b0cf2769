"""Houdini geometry files below the geometry: the gzip and Blosc (SCF) wrappers, SideFX's binary
JSON encoding (.bgeo) and the text JSON of .geo, decoded to plain Python / NumPy values for
:mod:`.houdini`. Errors raise :class:`MeshError` with the byte offset (binary) or line (text).
"""

from __future__ import annotations

import gzip
import json
import struct
import zlib
from typing import Any, Callable

import numpy as np

from ...vray.mesh import MeshError

# --------------------------------------------------------------------------------------------
# compression wrappers

def unwrap(data: bytes, where: str) -> tuple[bytes, str]:
    """Undo gzip or Blosc (SCF) compression; the suffix says which for the format name."""
    if data[:2] == b"\x1f\x8b":
        try:
            return gzip.decompress(data), ", gzip"
        except (OSError, EOFError, zlib.error) as exc:
            raise MeshError(f"broken gzip stream: {exc}", where) from None
    if data[:4] == b"scf1":
        return _unpack_scf(data, where), ", blosc"
    return data, ""


def _blosc_decompress() -> Callable[[bytes], bytes]:
    try:
        import blosc  # type: ignore[import-not-found]
        return blosc.decompress
    except ImportError:
        pass
    try:
        import blosc2  # type: ignore[import-not-found]
        return blosc2.decompress
    except ImportError:
        raise ImportError from None


def _unpack_scf(data: bytes, where: str) -> bytes:
    """The data of a SideFX "seekable compressed format" file: after the ``scf1`` magic and a
    short header, a chain of Blosc chunks (16-byte Blosc header each: version, versionlz, flags,
    typesize, then little-endian nbytes, blocksize, cbytes), then a block index ending ``1fcs``."""
    try:
        decompress = _blosc_decompress()
    except ImportError:
        raise MeshError("this is a Blosc-compressed (.sc) Houdini file: reading it needs the 'blosc' "
                        "package (pip install blosc), or save it as .bgeo / .bgeo.gz", where) from None
    for start in (12, 4, 8, 16):
        chunks = _scf_chunks(data, start)
        if not chunks:
            continue
        try:
            out = b"".join(decompress(data[a:b]) for a, b in chunks)
        except Exception:   # noqa: BLE001 - blosc raises plain exceptions for bad chunks
            continue
        if out[:1] in (b"\x7f", b"[", b"{", b" ", b"\n", b"\t", b"P"):
            return out
    raise MeshError("broken Blosc (.sc) container: no readable Blosc chunks after the 'scf1' header", where)


def _scf_chunks(data: bytes, start: int) -> list[tuple[int, int]]:
    """Byte ranges of the Blosc chunks chained from ``start`` (empty when none fits there)."""
    chunks: list[tuple[int, int]] = []
    pos = start
    while pos + 16 <= len(data):
        version, nbytes, cbytes = data[pos], *struct.unpack_from("<I4xI", data, pos + 4)
        if version not in (1, 2, 3, 4) or nbytes == 0 or cbytes < 16 or pos + cbytes > len(data):
            break
        chunks.append((pos, pos + cbytes))
        pos += cbytes
    return chunks


# --------------------------------------------------------------------------------------------
# SideFX binary JSON

_J_NULL, _J_MAP, _J_MAP_END, _J_ARRAY, _J_ARRAY_END = 0x00, 0x7B, 0x7D, 0x5B, 0x5D
_J_BOOL, _J_FALSE, _J_TRUE = 0x10, 0x30, 0x31
_J_STRING, _J_TOKENDEF, _J_TOKENREF, _J_TOKENUNDEF = 0x27, 0x2B, 0x26, 0x2D
_J_UNIFORM, _J_MAGIC = 0x40, 0x7F
_J_NUMBERS = {0x11: "i1", 0x12: "i2", 0x13: "i4", 0x14: "i8", 0x21: "u1", 0x22: "u2",
              0x18: "f2", 0x19: "f4", 0x1A: "f8"}
_J_SCALARS = {0x11: "b", 0x12: "h", 0x13: "i", 0x14: "q", 0x21: "B", 0x22: "H", 0x18: "e", 0x19: "f", 0x1A: "d"}
_MAGIC_LE, _MAGIC_BE = b"NSJb", b"bJSN"     # 0x624a534e written little / big endian


def decode_binary_json(data: bytes, where: str = "<bgeo>", *, trailing: bool = False) -> Any:
    """SideFX's binary JSON as Python values: maps -> dict, arrays -> list, uniform arrays of
    numbers -> NumPy arrays (bools -> bool arrays, strings -> lists of str). Bytes after the
    document are an error unless ``trailing``."""
    return _BinaryJson(data, where).document(trailing)


class _BinaryJson:
    def __init__(self, data: bytes, where: str) -> None:
        self.data, self.where, self.pos = memoryview(data), where, 0
        self.tokens: dict[int, str] = {}
        self.order = "<"

    def fail(self, message: str, at: int | None = None) -> MeshError:
        return MeshError(f"binary JSON at byte {self.pos if at is None else at}: {message}", self.where)

    def document(self, trailing: bool = False) -> Any:
        if len(self.data) < 5 or self.data[0] != _J_MAGIC:
            raise self.fail("not a binary JSON file (no 0x7f magic byte)", 0)
        magic = bytes(self.data[1:5])
        if magic == _MAGIC_LE:
            self.order = "<"
        elif magic == _MAGIC_BE:
            self.order = ">"
        else:
            raise self.fail(f"bad magic number {magic!r}: expected b'NSJb' (or b'bJSN')", 1)
        self.pos = 5
        value = self.value(self.token())
        while self.pos < len(self.data) and self.data[self.pos] in (_J_TOKENDEF, _J_TOKENUNDEF):
            self.token_definition(self.data[self.pos])
        if self.pos != len(self.data) and not trailing:
            raise self.fail(f"{len(self.data) - self.pos} bytes after the end of the document")
        return value

    def need(self, n: int) -> int:
        at = self.pos
        if at + n > len(self.data):
            raise self.fail(f"the file ends inside a value ({n} bytes wanted, {len(self.data) - at} left)")
        self.pos = at + n
        return at

    def scalar(self, code: str) -> Any:
        size = struct.calcsize(code)
        return struct.unpack_from(self.order + code, self.data, self.need(size))[0]

    def length(self) -> int:
        lead = self.data[self.need(1)]
        if lead < 0xF1:
            return int(lead)
        codes = {0xF2: "H", 0xF4: "I", 0xF8: "Q"}
        if lead not in codes:
            raise self.fail(f"bad length prefix 0x{lead:02x}", self.pos - 1)
        return int(self.scalar(codes[lead]))

    def string(self) -> str:
        n = self.length()
        at = self.need(n)
        return bytes(self.data[at:at + n]).decode("utf-8", errors="replace")

    def token_definition(self, kind: int) -> None:
        self.pos += 1
        ident = self.length()
        if kind == _J_TOKENDEF:
            self.tokens[ident] = self.string()
        else:
            self.tokens.pop(ident, None)

    def token(self) -> int:
        """The next value token, after any token (string table) definitions."""
        while True:
            kind = self.data[self.need(1)]
            if kind in (_J_TOKENDEF, _J_TOKENUNDEF):
                self.pos -= 1
                self.token_definition(kind)
                continue
            return kind

    def tokenref(self) -> str:
        ident = self.length()
        if ident not in self.tokens:
            raise self.fail(f"reference to undefined string token {ident}")
        return self.tokens[ident]

    def value(self, kind: int) -> Any:
        if kind == _J_ARRAY:
            out: list[Any] = []
            while (k := self.token()) != _J_ARRAY_END:
                out.append(self.value(k))
            return out
        if kind == _J_STRING:
            return self.string()
        if kind == _J_TOKENREF:
            return self.tokenref()
        if kind in _J_SCALARS:
            return self.scalar(_J_SCALARS[kind])
        if kind == _J_UNIFORM:
            return self.uniform()
        if kind == _J_MAP:
            d: dict[str, Any] = {}
            while (k := self.token()) != _J_MAP_END:
                if k == _J_STRING:
                    key = self.string()
                elif k == _J_TOKENREF:
                    key = self.tokenref()
                else:
                    raise self.fail(f"a map key must be a string, got token 0x{k:02x}", self.pos - 1)
                d[key] = self.value(self.token())
            return d
        if kind == _J_TRUE:
            return True
        if kind == _J_FALSE:
            return False
        if kind == _J_BOOL:
            return self.data[self.need(1)] != 0
        if kind == _J_NULL:
            return None
        raise self.fail(f"unknown token 0x{kind:02x}", self.pos - 1)

    def uniform(self) -> Any:
        kind = self.data[self.need(1)]
        n = self.length()
        if kind in _J_NUMBERS:
            dtype = np.dtype(self.order + _J_NUMBERS[kind])
            at = self.need(n * dtype.itemsize)
            return np.frombuffer(self.data, dtype, n, at).astype(dtype.newbyteorder("="))
        if kind == _J_BOOL:
            words = (n + 31) // 32
            w = np.frombuffer(self.data, np.dtype(self.order + "u4"), words, self.need(4 * words))
            bits = (w[:, None] >> np.arange(32, dtype=np.uint32)) & 1
            return bits.reshape(-1)[:n].astype(bool)
        if kind == _J_STRING:
            return [self.string() for _ in range(n)]
        if kind == _J_TOKENREF:
            return [self.tokenref() for _ in range(n)]
        raise self.fail(f"uniform array of unknown type 0x{kind:02x}", self.pos - 1)


def decode_text_json(data: bytes, where: str, trailing: bool = False) -> Any:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeshError(f"not a Houdini geometry file: neither JSON text, binary JSON (0x7f) nor "
                        f"PGEOMETRY (byte {exc.start} is not UTF-8)", where) from None
    if not text.lstrip().startswith(("[", "{")):
        raise MeshError("not a Houdini geometry file: expected a JSON array, binary JSON or PGEOMETRY", where)
    try:
        return json.JSONDecoder().raw_decode(text.lstrip())[0] if trailing else json.loads(text)
    except json.JSONDecodeError as exc:
        raise MeshError(f"bad JSON: {exc.msg} (column {exc.colno})", where, exc.lineno) from None
