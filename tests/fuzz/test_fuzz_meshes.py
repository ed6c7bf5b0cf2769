"""Fuzz every mesh reader through ``vrtool convert`` (OBJ, PLY ASCII and binary, glTF binary,
.vrmesh), seeded with small files the test writes: each run ends in a converted file or exit 2
with nothing written, never an internal error."""

from __future__ import annotations

import struct
import tempfile
from pathlib import Path

from hypothesis import given

from .harness import FUZZ, assert_clean_exit, mutated, run_cli, write

OBJ = (b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
       b"usemtl a\nf 1/1/1 2/2/1 3/3/1 4/4/1\ns 1\nf 1 3 4\n")
PLY_ASCII = (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             b"element face 2\nproperty list uchar int vertex_indices\nend_header\n"
             b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n")
PLY_BINARY = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
              + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B3i", 3, 0, 1, 2))


def _glb() -> bytes:
    import json
    positions = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    indices = struct.pack("<3H", 0, 1, 2) + b"\0\0"
    gltf = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "buffers": [{"byteLength": len(positions) + len(indices)}],
            "bufferViews": [{"buffer": 0, "byteLength": len(positions)},
                            {"buffer": 0, "byteOffset": len(positions), "byteLength": 6}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                           "min": [0, 0, 0], "max": [1, 1, 0]},
                          {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
    js = json.dumps(gltf).encode()
    js += b" " * (-len(js) % 4)
    body = positions + indices
    chunks = struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(body), b"BIN\0") + body
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _vrmesh() -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        src = write(Path(tmp), "a.obj", OBJ)
        out = Path(tmp) / "a.vrmesh"
        r = run_cli("convert", "-q", str(src), str(out))
        assert r.exit_code == 0, r.output
        return out.read_bytes()


SEEDS = {".obj": [OBJ], ".ply": [PLY_ASCII, PLY_BINARY], ".glb": [_glb()], ".vrmesh": [_vrmesh()]}


def _check(suffix: str, data: bytes) -> None:
    """To .vrmesh repairing dirty data, and to GLB (the own writer) under --strict: exit 0 or 2,
    nothing half-written, and --strict never accepts what the default refuses."""
    with tempfile.TemporaryDirectory() as tmp:
        src = write(Path(tmp), "in" + suffix, data)
        out = Path(tmp) / "out.vrmesh"
        r = run_cli("convert", "-q", str(src), str(out))
        assert_clean_exit(r, f"convert {suffix}", frozenset({0, 2}))
        if r.exit_code != 0:
            assert not out.exists(), "a failed conversion left an output file"
        strict = Path(tmp) / "strict.glb"
        rs = run_cli("convert", "-q", "--strict", str(src), str(strict))
        assert_clean_exit(rs, f"convert --strict {suffix}", frozenset({0, 2}))
        assert rs.exit_code != 0 or r.exit_code == 0, "--strict accepted what the default refused"
        if rs.exit_code != 0:
            assert not strict.exists(), "a failed conversion left an output file"
        left = sorted(p.name for p in Path(tmp).iterdir() if p.name not in ("out.vrmesh", "strict.glb"))
        assert left == ["in" + suffix], "a temporary file was left behind"


@FUZZ
@given(mutated(SEEDS[".obj"]))
def test_obj(data: bytes) -> None:
    _check(".obj", data)


@FUZZ
@given(mutated(SEEDS[".ply"]))
def test_ply(data: bytes) -> None:
    _check(".ply", data)


@FUZZ
@given(mutated(SEEDS[".glb"]))
def test_glb(data: bytes) -> None:
    _check(".glb", data)


@FUZZ
@given(mutated(SEEDS[".vrmesh"]))
def test_vrmesh(data: bytes) -> None:
    _check(".vrmesh", data)
