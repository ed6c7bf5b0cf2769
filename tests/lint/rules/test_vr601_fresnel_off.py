"""VR601 fresnel-off."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

GREY = "BRDFVRayMtl m {\n  reflect=Color(0.3, 0.3, 0.3);\n  fresnel=0;\n}\n"
WHY = "the guide says Fresnel reflections are a must for physically plausible materials"


def test_reflective_material_without_fresnel() -> None:
    d = lint(GREY, "VR601")
    assert where(d) == [("VR601", 3, 11)]
    assert d[0].message == f"'m.fresnel' is 0 while 'm.reflect' is Color(0.3, 0.3, 0.3): {WHY}"


def test_left_out_fresnel_textured_and_animated_reflection() -> None:
    text = ("TexBitmap t {\n}\n"
            "BRDFVRayMtl a {\n  reflect=t::color;\n}\n"
            "BRDFVRayMtl b {\n  reflect=interpolate((20, AColor(0, 0, 0, 1)), (30, AColor(0, 0.1, 0, 1)));\n"
            "  fresnel=interpolate((20, 0));\n}\n")
    d = lint(text, "VR601")
    assert where(d) == [("VR601", 3, 1), ("VR601", 8, 11)]
    assert [x.message for x in d] == [
        f"'a.fresnel' is not set (default 0) while 'a.reflect' is textured (t::color): {WHY}",
        "'b.fresnel' is interpolate((20, 0)) while 'b.reflect' is interpolate((20, AColor(0, 0, 0, 1)), "
        f"(30, AColor(0, 0.1, 0, 1))): {WHY}",
    ]


@pytest.mark.parametrize("text", [
    "BRDFVRayMtl m {\n  reflect=Color(0.3, 0.3, 0.3);\n  fresnel=1;\n}\n",
    "BRDFVRayMtl m {\n  diffuse=Color(0.5, 0.5, 0.5);\n}\n",              # default reflect is black
    "BRDFVRayMtl m {\n  reflect=AColor(0, 0, 0, 1);\n  fresnel=0;\n}\n",  # black: no reflection layer
    "BRDFMirror m {\n  color=Color(1, 1, 1);\n}\n",
])
def test_fresnel_on_or_no_reflection_is_not_reported(text: str) -> None:
    assert lint(text, "VR601") == []


def test_unsafe_fix_turns_fresnel_on() -> None:
    assert fixed(GREY, "VR601") == GREY
    assert fixed(GREY, "VR601", unsafe=True) == GREY.replace("fresnel=0", "fresnel=1")
    assert fixed("BRDFVRayMtl m {\n  reflect=Color(1, 1, 1);\n}\n", "VR601", unsafe=True) == (
        "BRDFVRayMtl m {\n  reflect=Color(1, 1, 1);\n  fresnel=1;\n}\n")
