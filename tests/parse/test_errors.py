"""Invalid inputs: each gives its golden message at its position; the recovering reader reports
every error, keeps every readable block and still writes the input back byte for byte."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import vrtools

from ..conftest import INVALID

CASES = sorted(p for p in INVALID.rglob("*.err"))


def test_every_invalid_fixture_has_a_golden_error() -> None:
    scenes = {p.with_suffix("") for p in INVALID.glob("*.vrscene")}
    assert scenes <= {p.with_suffix("") for p in CASES}
    assert len(CASES) >= 20


@pytest.mark.parametrize("golden", CASES, ids=lambda p: str(p.relative_to(INVALID)))
def test_golden_error(golden: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(INVALID)
    scene_path = str(golden.relative_to(INVALID).with_suffix(".vrscene"))
    with pytest.raises(vrtools.VrsceneError) as info:
        vrtools.load(scene_path).decode_all()
    expected = golden.read_text().strip().replace("{dir}", str(INVALID))
    assert str(info.value) == expected
    err = info.value
    assert err.path is not None and err.line >= 1 and err.col >= 1


@pytest.mark.parametrize("golden", CASES, ids=lambda p: str(p.relative_to(INVALID)))
def test_recovering_reader_never_raises_and_keeps_the_text(golden: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(INVALID)
    scene_path = golden.relative_to(INVALID).with_suffix(".vrscene")
    raw = scene_path.read_bytes()
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError:  # no text to recover from: still our own error, never a crash
        with pytest.raises(vrtools.VrsceneError, match="not valid UTF-8"):
            vrtools.load(str(scene_path), recover=True)
        return
    scene = vrtools.load(str(scene_path), recover=True)
    assert scene.errors or _decode_errors(scene)
    assert vrtools.dumps(scene).encode() == raw


def _decode_errors(scene: vrtools.Scene) -> list[vrtools.VrsceneError]:
    errors = []
    for plugin in scene.plugins:
        for name in plugin.names():
            try:
                plugin[name]
            except vrtools.VrsceneError as err:
                errors.append(err)
    return errors


def test_recovery_reports_every_error_and_keeps_every_block() -> None:
    text = (
        "Node a {\n  visible=1\n  objectID=3;\n}\n"       # missing ';'
        "Node b {\n  visible=Colour(1, 2, 3);\n  objectID=4;\n}\n"  # unknown value type
        "garbage here ;\n"                                 # stray top-level text
        "Node c {\n  visible=0;\n}\n"
        "Node d {\n  visible=1;\n"                          # never closed
    )
    scene = vrtools.loads(text, path="x.vrscene", recover=True)
    assert [(e.line, e.col) for e in scene.errors] == [(2, 12), (6, 11), (9, 14), (13, 1)]
    assert [p.name for p in scene.plugins] == ["a", "b", "c", "d"]
    assert scene["a"]["objectID"] == 3          # resumed at the next parameter's line
    assert scene["b"]["objectID"] == 4
    assert "visible" not in scene["b"]          # the broken parameter is not invented
    assert scene["c"]["visible"] == 0 and scene["d"]["visible"] == 1
    assert vrtools.dumps(scene) == text


def test_strict_reader_stops_at_the_first_error() -> None:
    with pytest.raises(vrtools.VrsceneError) as info:
        vrtools.loads("Node a {\n  visible=1\n}\nNode b {\n  x=;\n}\n", path="s.vrscene")
    assert (info.value.line, info.value.col) == (2, 12)


def test_payload_limit_refuses_big_declared_sizes() -> None:
    from vrtools.parse import codecs
    import numpy as np
    payload = codecs.encode_zipc(np.zeros(1000, dtype="<i4").tobytes())
    text = f'GeomStaticMesh m {{\n  faces=ListIntHex("{payload}");\n}}\n'
    scene = vrtools.loads(text, path="big.vrscene", max_payload_bytes=1000)
    with pytest.raises(vrtools.VrsceneError, match="declares 4000 bytes, above the limit of 1000") as info:
        scene["m"]["faces"]
    assert (info.value.line, info.value.col) == (2, 25)  # at the size field
    assert vrtools.loads(text)["m"]["faces"].shape == (1000,)


def test_missing_file_and_folder_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(vrtools.VrsceneError, match="file does not exist"):
        vrtools.load(tmp_path / "nope.vrscene")
    with pytest.raises(vrtools.VrsceneError, match="is a folder"):
        vrtools.load(tmp_path)


def test_error_pickles_with_its_position() -> None:
    import pickle
    err = vrtools.VrsceneError("bad", "f.vrscene", 3, 4)
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == "f.vrscene:3:4: bad" and again.line == 3


def test_include_errors_in_recover_mode_are_collected(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(INVALID)
    scene = vrtools.load(os.path.join("cycle", "a.vrscene"), recover=True)
    assert len(scene.errors) == 1 and "include cycle" in scene.errors[0].message
    assert scene["a"]["visible"] == 1
    assert [i.reason for i in scene.includes] == ["", "include cycle"]
