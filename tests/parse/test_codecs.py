"""Payload codecs against known vectors from real V-Ray files and the format notes."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from vrtools.parse import codecs


def test_plain_hex_is_little_endian_float32() -> None:
    assert np.frombuffer(codecs.decode_hex("0000803F"), "<f4").tolist() == [1.0]
    assert codecs.encode_hex(struct.pack("<f", 1.0)) == "0000803F"


def test_vray_empty_zipc_list() -> None:
    # the empty list as V-Ray writes it (zlib header 78 01)
    assert codecs.decode_zip("ZIPC0000000008000000eAEDAAAAAAE=") == b""
    assert codecs.raw_byte_count("ZIPC0000000008000000eAEDAAAAAAE=") == 0


@pytest.mark.parametrize("n", [0, 1, 7, 1000, 33333])
def test_zipc_and_zipb_round_trip(n: int) -> None:
    raw = np.random.default_rng(n).integers(0, 50, n, dtype=np.int32).tobytes() + b"\x07" * (n % 2)
    for encode in (codecs.encode_zipc, codecs.encode_zipb):
        text = encode(raw)
        assert codecs.decode_payload(text) == raw
        assert codecs.raw_byte_count(text) == len(raw)
        codecs.check_syntax(text)


def test_zipb_stream_starts_with_the_zlib_header_as_e7x() -> None:
    text = codecs.encode_zipb(b"\0" * 100)
    assert text[20:23] == "e7X"  # zlib 78 9C read as the little-endian word 0x9C78
    w = 0x9C78
    alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789abcde"
    assert text[20:23] == alphabet[w % 41] + alphabet[(w // 41) % 41] + alphabet[w // 1681]


def test_zip_header_sizes_are_checked() -> None:
    good = codecs.encode_zipc(b"abcdefgh" * 10)
    bad_raw = "ZIPC" + codecs.encode_hex(struct.pack("<I", 81)) + good[12:]
    with pytest.raises(codecs.CodecError, match="declares 81 bytes but its stream inflates to 80"):
        codecs.decode_zip(bad_raw)
    bad_packed = good[:12] + codecs.encode_hex(struct.pack("<I", 3)) + good[20:]
    with pytest.raises(codecs.CodecError, match="declares 3 compressed bytes"):
        codecs.decode_zip(bad_packed)
    with pytest.raises(codecs.CodecError, match="above the limit"):
        codecs.decode_zip(good, max_bytes=79)


def test_zip_bomb_is_refused_before_inflating() -> None:
    stream = zlib.compress(b"\0" * 10_000_000)
    text = "ZIPC" + codecs.encode_hex(struct.pack("<II", 100, len(stream)))
    import base64
    text += base64.b64encode(stream).decode()
    with pytest.raises(codecs.CodecError, match="declares 100 bytes but its stream inflates to more than"):
        codecs.decode_zip(text)


def test_truncated_stream() -> None:
    stream = zlib.compress(b"x" * 1000)[:-6]
    import base64
    text = "ZIPC" + codecs.encode_hex(struct.pack("<II", 1000, len(stream))) + base64.b64encode(stream).decode()
    with pytest.raises(codecs.CodecError):
        codecs.decode_zip(text)


def test_check_syntax_finds_the_bad_character() -> None:
    with pytest.raises(codecs.CodecError) as info:
        codecs.check_syntax("00FF0G")
    assert info.value.offset == 5
    with pytest.raises(codecs.CodecError, match="odd number"):
        codecs.check_syntax("00F")
    with pytest.raises(codecs.CodecError, match="8 hex digits"):
        codecs.check_syntax("ZIPC12")


def test_transform_hex_layout_and_identity() -> None:
    identity = ("0000803F" + "00000000" * 3 + "0000803F" + "00000000" * 3 + "0000803F" + "00000000"
                + "0000000000000000" * 3)
    m, off = codecs.decode_transform_hex(identity)
    np.testing.assert_array_equal(m, np.eye(3))
    assert m.dtype == np.float32 and off.dtype == np.float64
    assert codecs.encode_transform_hex(m, off) == identity


def test_transform_hex_columns_and_double_offset() -> None:
    cols = np.array([[1, 2, 3], [4, 5, 6], [7, 8, 9]], dtype=np.float32)  # rows here = file vectors
    offset = np.array([0.1, -260.5543, 1e10])
    text = codecs.encode_transform_hex(cols.T, offset)
    m, off = codecs.decode_transform_hex(text)
    np.testing.assert_array_equal(m[:, 0], [1, 2, 3])  # first vector written is the first column
    np.testing.assert_array_equal(off, offset)         # float64 kept exactly
    assert len(text) == 128 and text[72:80] == "00000000"  # the 4 padding bytes
