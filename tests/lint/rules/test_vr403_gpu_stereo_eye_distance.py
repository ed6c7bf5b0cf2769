"""VR403 gpu-stereo-eye-distance."""

from __future__ import annotations

from vrtools.lint import LintConfig, apply_fixes, lint_text
from vrtools.parse.scene import dumps

from ..helpers import fixed, lint, where

GUIDE = "the guide suggests about 6.5 (average human eye distance in centimetres)"


def test_default_eye_distance_left_out() -> None:
    text = "RenderView cam {\n  stereo_on=1;\n}\n"
    d = lint(text, "VR403")
    assert where(d) == [("VR403", 1, 1)]
    assert d[0].message == f"'RenderView.stereo_eye_distance' is not set (default 1) with 'stereo_on'=1: {GUIDE}"
    assert fixed(text, "VR403") == text
    assert fixed(text, "VR403", unsafe=True) == "RenderView cam {\n  stereo_on=1;\n  stereo_eye_distance=6.5;\n}\n"


def test_eye_distance_written_as_one() -> None:
    text = "RenderView cam {\n  stereo_on=2;\n  stereo_eye_distance=1.0;\n  fov=0.8;\n}\n"
    d = lint(text, "VR403")
    assert where(d) == [("VR403", 3, 23)]
    assert d[0].message == f"'RenderView.stereo_eye_distance' is 1 with 'stereo_on'=2: {GUIDE}"
    assert fixed(text, "VR403", unsafe=True) == (
        "RenderView cam {\n  stereo_on=2;\n  stereo_eye_distance=6.5;\n  fov=0.8;\n}\n")


def test_fix_converts_to_scene_units() -> None:
    text = ("SettingsUnitsInfo {\n  meters_scale=1;\n}\n"
            "RenderView cam {\n  stereo_on=1;\n  stereo_eye_distance=1;\n}\n")
    d = lint(text, "VR403")
    assert d[0].message == (f"'RenderView.stereo_eye_distance' is 1 with 'stereo_on'=1: {GUIDE}, "
                            "0.065 in this scene's units")
    assert fixed(text, "VR403", unsafe=True) == text.replace("stereo_eye_distance=1;", "stereo_eye_distance=0.065;")
    cm = text.replace("meters_scale=1;", "meters_scale=0.01;")
    assert fixed(cm, "VR403", unsafe=True) == cm.replace("stereo_eye_distance=1;", "stereo_eye_distance=6.5;")


def test_eye_distance_option() -> None:
    text = "RenderView cam {\n  stereo_on=1;\n  stereo_eye_distance=1;\n}\n"
    result = lint_text(text, LintConfig(select=["VR403"], options={"VR403": {"eye_distance": 6.3}}), "t.vrscene")
    apply_fixes(result, unsafe=True)
    assert dumps(result.scene) == text.replace("stereo_eye_distance=1;", "stereo_eye_distance=6.3;")


def test_no_finding() -> None:
    assert lint("RenderView cam {\n  stereo_on=0;\n}\n", "VR403") == []
    assert lint("RenderView cam {\n}\n", "VR403") == []
    assert lint("RenderView cam {\n  stereo_on=1;\n  stereo_eye_distance=6.5;\n}\n", "VR403") == []
    assert lint("RenderView cam {\n  stereo_on=1;\n  stereo_eye_distance=1.01;\n}\n", "VR403") == []
    assert lint("RenderView p {\n  stereo_on=1;\n  dont_affect_settings=1;\n}\n", "VR403") == []
