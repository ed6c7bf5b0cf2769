"""Payload codecs of .vrscene hex lists: plain hex, ZIPB (base-41 zlib), ZIPC (base64 zlib), TransformHex.

Every function works on the payload text between the quotes (the pieces of a split payload already
joined) and on raw little-endian bytes. Errors are :class:`CodecError` carrying the character offset
inside the payload text, which the caller maps to a file position.
"""

from __future__ import annotations

import base64
import binascii
import re
import struct
import zlib

import numpy as np

#: Refuse to inflate payloads that declare more than this many bytes (a crafted file must not
#: exhaust memory). 4 GiB covers ~350 M vertices; callers may lower or raise it.
DEFAULT_MAX_PAYLOAD_BYTES = 4 << 30

_HEX_RE = re.compile(r"[0-9A-Fa-f]*")
_B64_RE = re.compile(r"[A-Za-z0-9+/]*={0,2}")
_B41_ALPHABET = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789abcde"
_B41_RE = re.compile(r"[A-Za-e0-9]*")
_HEADER_LEN = 20  # "ZIPx" + 8 hex (raw size) + 8 hex (compressed size)

# Lookup table: character code -> base-41 digit, 255 where the character is not in the alphabet.
_B41_DECODE = np.full(256, 255, dtype=np.uint8)
for _i, _ch in enumerate(_B41_ALPHABET):
    _B41_DECODE[ord(_ch)] = _i
_B41_ENCODE = np.frombuffer(_B41_ALPHABET.encode("ascii"), dtype=np.uint8)


class CodecError(ValueError):
    """A malformed payload; ``offset`` is the character index in the payload text, if known."""

    def __init__(self, message: str, offset: int | None = None) -> None:
        super().__init__(message)
        self.offset = offset


def payload_kind(text: str) -> str:
    """'ZIPB', 'ZIPC' or 'hex', from the payload's first characters."""
    head = text[:4]
    return head if head in ("ZIPB", "ZIPC") else "hex"


def _size_field(text: str, start: int) -> int:
    field = text[start:start + 8]
    if len(field) != 8 or not _HEX_RE.fullmatch(field):
        raise CodecError(f"expected 8 hex digits of a byte count, found {field!r}", start)
    return int.from_bytes(bytes.fromhex(field), "little")


def compressed_header(text: str) -> tuple[int, int]:
    """(raw byte count, compressed byte count) of a ZIPB/ZIPC payload, without inflating it."""
    return _size_field(text, 4), _size_field(text, 12)


def raw_byte_count(text: str) -> int:
    """How many raw bytes a payload holds, read from its header or length: no decoding."""
    if payload_kind(text) == "hex":
        return len(text) // 2
    return compressed_header(text)[0]


_HEX_CHARS = b"0123456789ABCDEFabcdef"
_B64_CHARS = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="
_B41_CHARS = _B41_ALPHABET.encode("ascii")


def _alphabet_ok(text: str, start: int, alphabet: bytes) -> bool:
    """True when every character from ``start`` is in ``alphabet`` (C-speed: bytes.translate)."""
    body = text[start:] if start else text
    return body.isascii() and not body.encode("ascii").translate(None, alphabet)


def check_syntax(text: str) -> None:
    """Cheap validation of a payload's alphabet and header, without decoding (for load time)."""
    kind = payload_kind(text)
    if kind == "hex":
        if not _alphabet_ok(text, 0, _HEX_CHARS):
            bad = _first_mismatch(_HEX_RE, text, 0) or 0
            raise CodecError(f"invalid character {text[bad]!r} in hex payload", bad)
        if len(text) % 2:
            raise CodecError(f"hex payload has an odd number of digits ({len(text)})", len(text))
        return
    compressed_header(text)
    if kind == "ZIPC":
        ok = _alphabet_ok(text, _HEADER_LEN, _B64_CHARS) and text.find("=", _HEADER_LEN, len(text) - 2) == -1
        pattern = _B64_RE
    else:
        ok = _alphabet_ok(text, _HEADER_LEN, _B41_CHARS)
        pattern = _B41_RE
    if not ok:
        bad = _first_mismatch(pattern, text, _HEADER_LEN)
        bad = len(text) - 1 if bad is None else bad
        raise CodecError(f"invalid character {text[bad]!r} in {kind} payload", bad)


def _first_mismatch(pattern: re.Pattern[str], text: str, start: int) -> int | None:
    m = pattern.match(text, start)
    end = m.end() if m else start
    return None if end == len(text) else end


def decode_hex(text: str) -> bytes:
    """Plain upper- or lower-case hex to bytes."""
    try:
        return bytes.fromhex(text)
    except ValueError:
        check_syntax(text)  # raises with the position
        raise CodecError("malformed hex payload", 0) from None


def encode_hex(raw: bytes) -> str:
    """Bytes to upper-case hex, as V-Ray writes it."""
    return raw.hex().upper()


def _b41_to_bytes(body: str, offset: int) -> bytes:
    codes = np.frombuffer(body.encode("latin-1", "replace"), dtype=np.uint8)
    digits = _B41_DECODE[codes]
    bad = np.flatnonzero(digits == 255)
    if bad.size:
        i = int(bad[0])
        raise CodecError(f"invalid character {body[i]!r} in ZIPB payload", offset + i)
    if len(body) % 3:
        raise CodecError(f"ZIPB text length {len(body)} is not a multiple of 3", offset + len(body))
    d = digits.reshape(-1, 3).astype(np.uint32)
    words = d[:, 0] + 41 * d[:, 1] + 1681 * d[:, 2]
    if words.size and int(words.max()) > 0xFFFF:
        i = int(np.argmax(words > 0xFFFF)) * 3
        raise CodecError("ZIPB digit triple encodes a value above 65535", offset + i)
    return words.astype("<u2").tobytes()


def _bytes_to_b41(data: bytes) -> str:
    if len(data) % 2:
        data += b"\0"
    words = np.frombuffer(data, dtype="<u2").astype(np.uint32)
    digits = np.empty((words.size, 3), dtype=np.uint8)
    digits[:, 0] = words % 41
    digits[:, 1] = (words // 41) % 41
    digits[:, 2] = words // 1681
    return _B41_ENCODE[digits.ravel()].tobytes().decode("ascii")


def _inflate(stream: bytes, raw_size: int, max_bytes: int, kind: str) -> bytes:
    if raw_size > max_bytes:
        raise CodecError(
            f"{kind} payload declares {raw_size} bytes, above the limit of {max_bytes}", 4)
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(stream, raw_size + 1)
    except zlib.error as exc:
        raise CodecError(f"{kind} payload is not a valid zlib stream ({exc})", _HEADER_LEN) from None
    if len(raw) != raw_size or inflater.unconsumed_tail:
        got = "more than" if inflater.unconsumed_tail or len(raw) > raw_size else str(len(raw))
        raise CodecError(
            f"{kind} payload declares {raw_size} bytes but its stream inflates to {got}"
            f"{' that' if got == 'more than' else ''}", 4)
    if not inflater.eof:
        raise CodecError(f"{kind} payload's zlib stream is truncated", _HEADER_LEN)
    return raw


def decode_zip(text: str, *, max_bytes: int = DEFAULT_MAX_PAYLOAD_BYTES) -> bytes:
    """Inflate a ZIPB or ZIPC payload, checking both declared sizes against the stream."""
    kind = payload_kind(text)
    raw_size, packed_size = compressed_header(text)
    body = text[_HEADER_LEN:]
    if kind == "ZIPC":
        try:
            stream = base64.b64decode(body, validate=True)
        except (binascii.Error, ValueError):
            check_syntax(text)
            raise CodecError("ZIPC payload is not valid base64", _HEADER_LEN) from None
    else:
        stream = _b41_to_bytes(body, _HEADER_LEN)
        if len(stream) - packed_size not in (0, 1):
            raise CodecError(
                f"ZIPB payload declares {packed_size} compressed bytes but holds {len(stream)}", 12)
        stream = stream[:packed_size]
    if len(stream) != packed_size:
        raise CodecError(
            f"{kind} payload declares {packed_size} compressed bytes but holds {len(stream)}", 12)
    return _inflate(stream, raw_size, max_bytes, kind)


def _zip_header(kind: str, raw_size: int, packed_size: int) -> str:
    return kind + encode_hex(struct.pack("<II", raw_size, packed_size))


def encode_zipc(raw: bytes, level: int = 6) -> str:
    """Deflate and base64 raw bytes as V-Ray 3.25+ writes them."""
    stream = zlib.compress(raw, level)
    return _zip_header("ZIPC", len(raw), len(stream)) + base64.b64encode(stream).decode("ascii")


def encode_zipb(raw: bytes, level: int = 6) -> str:
    """Deflate raw bytes into the older base-41 ZIPB text."""
    stream = zlib.compress(raw, level)
    return _zip_header("ZIPB", len(raw), len(stream)) + _bytes_to_b41(stream)


def decode_payload(text: str, *, max_bytes: int = DEFAULT_MAX_PAYLOAD_BYTES) -> bytes:
    """Raw bytes of any payload: plain hex, ZIPB or ZIPC."""
    if payload_kind(text) == "hex":
        if len(text) // 2 > max_bytes:
            raise CodecError(f"hex payload holds {len(text) // 2} bytes, above the limit of {max_bytes}", 0)
        return decode_hex(text)
    return decode_zip(text, max_bytes=max_bytes)


TRANSFORM_HEX_LEN = 128
_TRANSFORM = struct.Struct("<9f4x3d")


def decode_transform_hex(text: str) -> tuple[np.ndarray, np.ndarray]:
    """TransformHex text to (3x3 float32 matrix whose columns are the file's vectors, float64 offset)."""
    if len(text) != TRANSFORM_HEX_LEN:
        raise CodecError(f"TransformHex needs {TRANSFORM_HEX_LEN} hex digits, found {len(text)}",
                         min(len(text), TRANSFORM_HEX_LEN))
    raw = decode_hex(text)
    matrix = np.frombuffer(raw, dtype="<f4", count=9).reshape(3, 3).T.astype(np.float32)
    offset = np.frombuffer(raw, dtype="<f8", count=3, offset=40).astype(np.float64)
    return matrix, offset


def encode_transform_hex(matrix: np.ndarray, offset: np.ndarray) -> str:
    """The inverse of :func:`decode_transform_hex`, with the zero padding V-Ray writes."""
    cols = np.asarray(matrix, dtype=np.float32).T.ravel()
    return encode_hex(_TRANSFORM.pack(*cols.tolist(), *np.asarray(offset, dtype=np.float64).tolist()))
