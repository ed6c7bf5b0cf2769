"""VR205 missing-file: file parameters and #includes naming files that do not exist."""

from __future__ import annotations

from pathlib import Path

import pytest

from vrtools.diagnostics import Severity
from vrtools.lint import LintConfig, lint_file, lint_text
from vrtools.lint import files as lint_files

from ..helpers import lint, where


@pytest.fixture(autouse=True)
def _no_asset_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("VRAY_ASSETS_PATH", raising=False)
    monkeypatch.setattr(lint_files, "on_windows", lambda: False)


@pytest.fixture
def scene_dir(tmp_path: Path) -> Path:
    for name in ("tex/wood.png", "tex/skin.1001.exr", "tex/seq.0042.png", "tex/anim.0007.exr", "light.ies"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    return tmp_path


def bitmap(name: str, file: str, extra: str = "") -> str:
    return f'BitmapBuffer {name} {{\n  file="{file}";{extra}\n}}\n'


def test_reports_missing_files_relative_to_the_scene(scene_dir: Path) -> None:
    text = (bitmap("a", "tex/wood.png") + bitmap("b", "tex/nope.png")
            + f'LightIES l {{\n  ies_file="{scene_dir}/x.ies";\n}}\n')
    d = lint(text, "VR205", path=str(scene_dir / "s.vrscene"))
    assert where(d) == [("VR205", 5, 8), ("VR205", 8, 12)]
    assert d[0].message == f"'file' names 'tex/nope.png', which does not exist: looked for '{scene_dir}/tex/nope.png'"
    assert d[1].message == f"'ies_file' names '{scene_dir}/x.ies', which does not exist: looked for '{scene_dir}/x.ies'"
    assert d[0].severity is Severity.ERROR and d[0].pointer == "BitmapBuffer@b/file"


def test_existing_files_empty_paths_and_windows_paths_are_not_findings(scene_dir: Path) -> None:
    text = (bitmap("a", "tex/wood.png") + bitmap("b", "tex\\wood.png") + bitmap("c", "")
            + bitmap("d", "C:\\textures\\wood.png") + bitmap("e", "\\\\server\\share\\wood.png")
            + bitmap("f", "  ") + f'LightIES l {{\n  ies_file="{scene_dir}/light.ies";\n}}\n'
            + 'Node n {\n  user_attributes="nope.png";\n}\n')
    assert lint(text, "VR205", path=str(scene_dir / "s.vrscene")) == []


def test_tile_and_frame_tokens_are_patterns(scene_dir: Path) -> None:
    found = ["tex/skin.<UDIM>.exr", "tex/skin.<udim>.exr", "tex/skin.<UVTILE>.exr", "tex/seq.####.png",
             "tex/seq.%04d.png", "tex/anim.<frameNum>.exr", "tex/skin.$U$V.exr"]
    text = "".join(bitmap(f"ok{i}", f) for i, f in enumerate(found)) + bitmap("bad", "tex/hair.<UDIM>.exr")
    d = lint(text, "VR205", path=str(scene_dir / "s.vrscene"))
    assert where(d) == [("VR205", 23, 8)]
    assert d[0].message == (f"'file' names 'tex/hair.<UDIM>.exr', a pattern no file matches: looked for "
                            f"'{scene_dir}/tex/hair.*.exr'")


def test_frame_sequence_bitmaps_match_any_frame(scene_dir: Path) -> None:
    seq = "\n  frame_sequence=1;"
    text = (bitmap("a", "tex/seq.0001.png", seq) + bitmap("b", "tex/other.0001.png", seq)
            + bitmap("c", "tex/seq.0001.png"))
    d = lint(text, "VR205", path=str(scene_dir / "s.vrscene"))
    assert where(d) == [("VR205", 6, 8), ("VR205", 10, 8)]
    assert d[0].message == (f"'file' names 'tex/other.0001.png', and no file of its frame sequence exists: "
                            f"looked for '{scene_dir}/tex/other.*.png'")
    assert d[1].message.endswith(f"which does not exist: looked for '{scene_dir}/tex/seq.0001.png'")


def test_files_v_ray_does_not_read_are_skipped(scene_dir: Path) -> None:
    text = ('SettingsIrradianceMap {\n  mode=0;\n  file="im.vrmap";\n}\n'
            'SettingsLightCache {\n  mode=2;\n  file="lc.vrlmap";\n}\n'
            'CameraPhysical {\n  lens_file="lens.txt";\n}\n'
            + bitmap("b", "off.png", "\n  load_file=0;"))
    d = lint(text, "VR205", path=str(scene_dir / "s.vrscene"))
    assert where(d) == [("VR205", 7, 8)]
    assert d[0].message.startswith("'file' names 'lc.vrlmap', which does not exist")


def test_environment_variables_and_asset_paths(scene_dir: Path, tmp_path_factory: pytest.TempPathFactory,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    assets = tmp_path_factory.mktemp("assets")
    (assets / "stone.png").write_text("")
    monkeypatch.setenv("VRT_TEX", str(scene_dir / "tex"))
    monkeypatch.delenv("VRT_UNSET", raising=False)
    text = (bitmap("a", "${VRT_TEX}/wood.png") + bitmap("b", "${VRT_UNSET}/wood.png")
            + bitmap("c", "maps/stone.png") + bitmap("d", "${VRT_TEX}/nope.png"))
    path = str(scene_dir / "s.vrscene")
    d = lint(text, "VR205", path=path)
    assert where(d) == [("VR205", 8, 8), ("VR205", 11, 8)]
    monkeypatch.setenv("VRAY_ASSETS_PATH", f"/nonexistent:{assets}")
    d = lint(text, "VR205", path=path)
    assert where(d) == [("VR205", 11, 8)]
    assert d[0].message == (f"'file' names '${{VRT_TEX}}/nope.png', which does not exist: looked for "
                            f"'{scene_dir}/tex/nope.png' and in VRAY_ASSETS_PATH")


def test_animated_paths_check_every_key(scene_dir: Path) -> None:
    text = 'BitmapBuffer a {\n  file=interpolate((1, "tex/wood.png"), (2, "tex/gone.png"));\n}\n'
    d = lint(text, "VR205", path=str(scene_dir / "s.vrscene"))
    assert where(d) == [("VR205", 2, 8)]
    assert d[0].message.startswith("'file' names 'tex/gone.png', which does not exist")


def test_missing_includes_and_included_files_folders(scene_dir: Path) -> None:
    sub = scene_dir / "sub"
    sub.mkdir()
    (sub / "near.png").write_text("")
    (sub / "part.vrscene").write_text(bitmap("a", "near.png") + bitmap("b", "far.png"))
    root = scene_dir / "root.vrscene"
    root.write_text('#include "sub/part.vrscene"\n#include "gone.vrscene"\n#include "C:\\lib\\x.vrscene"\n')
    r = lint_file(str(root), LintConfig(select=["VR205"]))
    assert [(d.loc.path, d.loc.line, d.loc.col) for d in r.diagnostics] == [
        (str(root), 2, 11), (str(sub / "part.vrscene"), 5, 8)]
    assert r.diagnostics[0].message == (f"included file 'gone.vrscene' does not exist: looked for "
                                        f"'{scene_dir}/gone.vrscene'")
    assert r.diagnostics[1].message == (f"'file' names 'far.png', which does not exist: looked for "
                                        f"'{scene_dir}/far.png' and '{sub}/far.png'")
    assert lint_file(str(root), LintConfig(select=["VR002"])).diagnostics == []


def test_text_without_a_file_name_skips_relative_paths(scene_dir: Path) -> None:
    text = bitmap("a", "tex/nope.png") + bitmap("b", f"{scene_dir}/nope.png")
    d = lint_text(text, LintConfig(select=["VR205"])).diagnostics
    assert where(d) == [("VR205", 5, 8)]  # the absolute one only
    assert d[0].message.startswith(f"'file' names '{scene_dir}/nope.png', which does not exist")
