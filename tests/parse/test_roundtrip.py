"""Every valid fixture reads, decodes and writes back byte for byte."""

from __future__ import annotations

from pathlib import Path

import pytest

import vrtools
from vrtools.parse.scene import read_text
from vrtools.parse.writer import emit_document

from ..conftest import VALID

VALID_FILES = sorted(VALID.rglob("*.vrscene"))


def test_fixture_set_is_not_empty() -> None:
    assert len(VALID_FILES) >= 6


@pytest.mark.parametrize("path", VALID_FILES, ids=lambda p: str(p.relative_to(VALID)))
def test_fixture_round_trips_byte_for_byte(path: Path) -> None:
    scene = vrtools.load(path, include_root=VALID)  # sub/geometry.vrscene includes its parent folder
    assert scene.decode_all() > 0
    for doc in scene.documents:
        assert emit_document(doc) == read_text(doc.path)
    assert vrtools.dumps(scene).encode("utf-8") == path.read_bytes()


def test_crlf_is_kept() -> None:
    path = VALID / "crlf.vrscene"
    assert b"\r\n" in path.read_bytes()
    scene = vrtools.load(path)
    assert vrtools.dumps(scene).encode() == path.read_bytes()
    assert scene["box@mtl"]["brdf"] == vrtools.PluginRef("box@brdf")


def test_dump_writes_identical_file(tmp_path: Path) -> None:
    src = VALID / "constructs.vrscene"
    out = tmp_path / "copy.vrscene"
    vrtools.dump(vrtools.load(src), out)
    assert out.read_bytes() == src.read_bytes()
    assert [p.name for p in tmp_path.iterdir()] == ["copy.vrscene"]  # no temporary left behind
