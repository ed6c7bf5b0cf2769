"""vrtools.vray.files: a scene's file references (one listing for assets, info and lint) and where
their files are."""

from __future__ import annotations

from pathlib import Path

import pytest

import vrtools
from vrtools.vray import files

SCENE = """\
#include "lib/part.vrscene"
BitmapBuffer wood {
  file="tex/wood.png";
}
BitmapBuffer off {
  file="tex/off.png";
  load_file=0;
}
BitmapBuffer seq {
  file=interpolate((1, "tex/a.0001.png"), (2, 'tex/a.0002.png'), (3, "tex/a.0001.png"));
}
BitmapBuffer empty {
  file="  ";
}
BitmapBuffer tiles {
  file="tex/skin.<UDIM>.exr";
}
Node n {
  user_attributes="tex/wood.png";
}
#include "gone.vrscene"
"""
PART = 'LightIES l {\n  ies_file="spot.ies";\n}\n'


@pytest.fixture(autouse=True)
def _posix(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("VRAY_ASSETS_PATH", raising=False)
    monkeypatch.setattr(files, "on_windows", lambda: False)


@pytest.fixture
def scene(tmp_path: Path) -> vrtools.Scene:
    for name in ("tex/wood.png", "tex/skin.1001.exr", "tex/skin.1002.exr", "lib/spot.ies"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    (tmp_path / "lib" / "part.vrscene").write_text(PART)
    (tmp_path / "s.vrscene").write_text(SCENE)
    return vrtools.load(tmp_path / "s.vrscene", recover=True)


def rows(refs: list[files.FileRef]) -> list[tuple]:
    return [(r.kind, r.label, r.path, f"{Path(r.loc.path).name}:{r.loc.line}:{r.loc.col}", r.read) for r in refs]


def test_file_refs_in_file_order(scene: vrtools.Scene) -> None:
    assert rows(files.file_refs(scene)) == [
        ("#include", "#include", "lib/part.vrscene", "s.vrscene:1:11", True),
        ("BitmapBuffer.file", "wood", "tex/wood.png", "s.vrscene:3:8", True),
        ("BitmapBuffer.file", "seq", "tex/a.0001.png", "s.vrscene:10:24", True),   # each distinct key once
        ("BitmapBuffer.file", "seq", "tex/a.0002.png", "s.vrscene:10:47", True),
        ("BitmapBuffer.file", "tiles", "tex/skin.<UDIM>.exr", "s.vrscene:16:8", True),
        ("#include", "#include", "gone.vrscene", "s.vrscene:21:11", True),
        ("LightIES.ies_file", "l", "spot.ies", "part.vrscene:2:12", True),
    ]   # 'off' is not read (load_file=0), '  ' is no path, Node.user_attributes is no file parameter
    unread = files.file_refs(scene, unread=True, includes=False)
    assert [(r.label, r.read) for r in unread if r.label == "off"] == [("off", False)]
    ref = files.file_refs(scene)[1]
    assert ref.document is scene.root and ref.plugin is scene["wood"] and ref.param == "file"
    assert ref.entry is not None and ref.entry.raw == '"tex/wood.png"' and ref.include is None


def test_locate(scene: vrtools.Scene, tmp_path: Path) -> None:
    found = {r.path: files.locate(r, scene) for r in files.file_refs(scene)}
    assert (found["tex/wood.png"].exists, found["tex/wood.png"].resolved) == (True, str(tmp_path / "tex" / "wood.png"))
    assert found["spot.ies"].resolved == str(tmp_path / "lib" / "spot.ies")   # beside the including file
    udim = found["tex/skin.<UDIM>.exr"]
    assert udim.exists and udim.matches == [str(tmp_path / "tex" / f"skin.{n}.exr") for n in (1001, 1002)]
    gone = found["tex/a.0001.png"]
    assert (gone.exists, gone.reason, gone.looked) == (False, "missing", [str(tmp_path / "tex" / "a.0001.png")])
    assert found["lib/part.vrscene"].resolved == str(tmp_path / "lib" / "part.vrscene")
    assert (found["gone.vrscene"].exists, found["gone.vrscene"].reason) == (False, "missing")


def test_an_edited_include_is_located_as_written_now(scene: vrtools.Scene, tmp_path: Path) -> None:
    inc = scene.includes[1]
    inc.set_path("tex/wood.png")
    ref = next(r for r in files.file_refs(scene) if r.include is inc)
    assert ref.path == "tex/wood.png" and files.locate(ref, scene).resolved == str(tmp_path / "tex" / "wood.png")


def test_edited_values_are_listed_as_they_are_now(scene: vrtools.Scene) -> None:
    scene["wood"]["file"] = "tex/oak.png"
    (ref,) = [r for r in files.file_refs(scene) if r.label == "wood"]
    assert ref.path == "tex/oak.png" and ref.entry is not None and ref.entry.edited
    assert (ref.loc.line, ref.loc.col) == (3, 3)          # an edited value: at its name


def test_read_switches_take_the_schema_default() -> None:
    scene = vrtools.loads('BitmapBuffer b {\n  file="x.png";\n}\n'
                          'SettingsIrradianceMap im {\n  file="gi.vrmap";\n}\n'
                          'SettingsIrradianceMap im2 {\n  file="gi2.vrmap";\n  mode=2;\n}\n')
    assert files.is_read(scene["b"], "file")               # load_file defaults to 1
    assert not files.is_read(scene["im"], "file")          # mode defaults to "Single frame"
    assert files.is_read(scene["im2"], "file")
    assert [r.path for r in files.file_refs(scene)] == ["x.png", "gi2.vrmap"]


def test_resolution_rules(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "a" / "b.png").parent.mkdir()
    (tmp_path / "a" / "b.png").write_text("")
    assert files.resolve("a\\b.png", [str(tmp_path)]) == (True, [str(tmp_path / "a\\b.png"), str(tmp_path / "a" / "b.png")])
    assert files.resolve("a\\b.png", [str(tmp_path)], windows=True) == (False, [str(tmp_path / "a\\b.png")])
    assert files.resolve("b.png", []) is None                      # text without a file
    monkeypatch.delenv("VRT_UNSET", raising=False)
    assert files.locate_path("${VRT_UNSET}/b.png", [str(tmp_path)]).reason == "unset variable"
    monkeypatch.setenv("VRAY_ASSETS_PATH", str(tmp_path / "a"))
    hit = files.locate_path("elsewhere/b.png", [str(tmp_path)])
    assert (hit.exists, hit.resolved) == (True, None)              # VRAY_ASSETS_PATH does not say where
    assert files.is_windows_path("C:/x") and files.is_windows_path("\\\\srv\\share") and not files.is_windows_path("C:x")
    assert files.pattern_of("t.<UDIM>.exr") == "t.*.exr" and files.pattern_of("t.exr") is None


def test_frame_sequences(tmp_path: Path) -> None:
    (tmp_path / "seq.0042.png").write_text("")
    scene = vrtools.loads('BitmapBuffer s {\n  file="seq.0001.png";\n  frame_sequence=1;\n}\n',
                          path=str(tmp_path / "s.vrscene"))
    (ref,) = files.file_refs(scene)
    assert ref.sequence and ref.pattern
    where = files.locate(ref, scene)
    assert where.exists and where.matches == [str(tmp_path / "seq.0042.png")]
