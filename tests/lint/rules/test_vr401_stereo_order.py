"""VR401 stereo-order."""

from __future__ import annotations

from pathlib import Path

from vrtools.lint import LintConfig, lint_file

from ..helpers import lint, where

MSG = ("'VRayStereoscopicSettings' is defined before {}: it has to come after 'SettingsCamera' and "
       "'SettingsOutput' or stereo rendering will not work")


def test_stereo_settings_before_camera_and_output() -> None:
    text = ("VRayStereoscopicSettings {\n  eye_distance=6.5;\n}\n"
            "SettingsCamera {\n  type=9;\n}\n"
            "SettingsOutput {\n  img_width=4096;\n}\n")
    d = lint(text, "VR401")
    assert where(d) == [("VR401", 1, 1)]
    assert d[0].message == MSG.format("'SettingsCamera' (line 4) and 'SettingsOutput' (line 7)")
    assert d[0].fix is None


def test_stereo_settings_between_camera_and_output() -> None:
    text = ("SettingsCamera {\n  type=9;\n}\n"
            "VRayStereoscopicSettings stereo {\n}\n"
            "SettingsOutput {\n}\n")
    d = lint(text, "VR401")
    assert where(d) == [("VR401", 4, 1)]
    assert d[0].message == MSG.format("'SettingsOutput' (line 6)")


def test_a_plugin_counts_at_its_first_block() -> None:
    # a later block of the stereo settings does not move it below the other two ...
    late = ("VRayStereoscopicSettings {\n}\nSettingsCamera {\n}\nSettingsOutput {\n}\n"
            "VRayStereoscopicSettings {\n  eye_distance=6;\n}\n")
    assert where(lint(late, "VR401")) == [("VR401", 1, 1)]
    # ... and a later block of SettingsOutput does not move it below the stereo settings
    early = ("SettingsCamera {\n}\nSettingsOutput {\n}\nVRayStereoscopicSettings {\n}\n"
             "SettingsOutput {\n  img_width=800;\n}\n")
    assert lint(early, "VR401") == []


def test_after_both_or_without_them_is_fine() -> None:
    assert lint("SettingsOutput {\n}\nSettingsCamera {\n}\nVRayStereoscopicSettings {\n}\n", "VR401") == []
    assert lint("VRayStereoscopicSettings {\n}\n", "VR401") == []
    assert lint("SettingsCamera {\n}\nSettingsOutput {\n}\n", "VR401") == []


def test_order_across_includes(tmp_path: Path) -> None:
    (tmp_path / "camera.vrscene").write_text("SettingsCamera {\n  type=9;\n}\n")
    (tmp_path / "output.vrscene").write_text("SettingsOutput {\n}\n")
    root = tmp_path / "root.vrscene"
    root.write_text('#include "output.vrscene"\nVRayStereoscopicSettings {\n}\n#include "camera.vrscene"\n')
    r = lint_file(str(root), LintConfig(select=["VR401"]))
    assert [(d.loc.line, d.loc.col) for d in r.diagnostics] == [(2, 1)]
    assert r.diagnostics[0].message == MSG.format(f"'SettingsCamera' ({tmp_path / 'camera.vrscene'}:1:1)")
    root.write_text('#include "output.vrscene"\n#include "camera.vrscene"\nVRayStereoscopicSettings {\n}\n')
    assert lint_file(str(root), LintConfig(select=["VR401"])).diagnostics == []
