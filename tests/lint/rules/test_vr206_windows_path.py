"""VR206 windows-path: Windows absolute paths in file parameters and #includes, seen off Windows."""

from __future__ import annotations

import pytest

from vrtools.diagnostics import Severity
from vrtools.lint import files as lint_files

from ..helpers import lint, where

TEXT = """\
#include "D:/scenes/lib.vrscene"
BitmapBuffer a {
  file="C:\\textures\\wood.png";
}
GeomMeshFile p {
  file="\\\\farm\\assets\\tree.vrmesh";
}
LightIES l {
  ies_file="c:/ies/spot.ies";
}
SettingsIrradianceMap {
  mode=0;
  file="C:\\cache\\im.vrmap";
}
BitmapBuffer ok {
  file=interpolate((1, "tex\\\\wood.png"), (2, "/mnt/tex/wood.png"), (3, "//server/share/x.png"), (4, "C:wood.png"));
}
"""


@pytest.fixture
def posix(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(lint_files, "on_windows", lambda: False)


def test_reports_drive_and_unc_paths_off_windows(posix: None) -> None:
    d = lint(TEXT, "VR206")
    assert where(d) == [("VR206", 1, 11), ("VR206", 3, 8), ("VR206", 6, 8), ("VR206", 9, 12)]
    why = "it will not resolve on Linux or macOS render workers"
    assert [x.message for x in d] == [
        f"'#include' names the Windows path 'D:/scenes/lib.vrscene': {why}",
        f"'file' is the Windows path 'C:\\textures\\wood.png': {why}",
        f"'file' is the Windows path '\\\\farm\\assets\\tree.vrmesh': {why}",
        f"'ies_file' is the Windows path 'c:/ies/spot.ies': {why}",
    ]
    assert {x.severity for x in d} == {Severity.WARNING}
    assert all(x.fix is None for x in d)


def test_missing_file_leaves_them_to_this_rule(posix: None) -> None:
    d = lint(TEXT, "VR205")  # only the look-alikes of block 'ok', which are not Windows absolute paths
    assert where(d) == [("VR205", 16, 8)] * 4
    assert sorted(x.message.split(",")[0] for x in d) == sorted([
        "'file' names 'tex\\\\wood.png'", "'file' names '/mnt/tex/wood.png'",
        "'file' names '//server/share/x.png'", "'file' names 'C:wood.png'"])


def test_nothing_on_windows(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(lint_files, "on_windows", lambda: True)
    assert lint(TEXT, "VR206") == []
