"""VR602 diffuse-energy."""

from __future__ import annotations

import pytest

from vrtools.lint import LintConfig, lint_text

from ..helpers import fixed, lint, where

ABOVE = "a component above 1 reflects more light than arrives, which is not physically plausible"
ONE = "pure white reflects all the light, so GI bounces lose no energy and render slowly"
NEAR = "all components above 0.9 make GI bounce light many times and render slowly; the guide's example uses 0.88"

TEXT = ("BRDFVRayMtl hot {\n  diffuse=Color(1.2, 0.5, 0.5);\n}\n"
        "BRDFVRayMtl white {\n  diffuse=AColor(1, 1, 1, 1);\n}\n"
        "BRDFVRayMtl wall {\n  diffuse=Color(0.95, 0.92, 0.91);\n}\n"
        "BRDFDiffuse lambert {\n}\n"
        "BRDFDiffuse maya {\n  color=Color(0, 0, 0);\n  color_tex=AColor(0.93, 0.93, 0.93, 1);\n}\n")


def test_energy_gain_full_and_near_white() -> None:
    d = lint(TEXT, "VR602")
    assert where(d) == [("VR602", 2, 11), ("VR602", 5, 11), ("VR602", 8, 11), ("VR602", 10, 1), ("VR602", 14, 13)]
    assert [x.message for x in d] == [
        f"'hot.diffuse' is Color(1.2, 0.5, 0.5): {ABOVE}",
        f"'white.diffuse' is AColor(1, 1, 1, 1): {ONE}",
        f"'wall.diffuse' is Color(0.95, 0.92, 0.91): {NEAR}",
        f"'lambert.color' is not set (default Color(1, 1, 1)): {ONE}",
        f"'maya.color_tex' is AColor(0.93, 0.93, 0.93, 1): {NEAR}",
    ]
    assert [x.severity.value for x in d] == ["warning"] * 5      # V-Ray renders an energy gain: not an error
    assert all(x.fix is None for x in d)
    assert fixed(TEXT, "VR602", unsafe=True) == TEXT


def test_near_white_option() -> None:
    cfg = LintConfig(select=["VR602"], options={"VR602": {"near_white": 0.95}})
    d = lint_text(TEXT, cfg, "t.vrscene").diagnostics
    assert [x.pointer for x in d] == ["BRDFVRayMtl@hot/diffuse", "BRDFVRayMtl@white/diffuse",
                                      "BRDFDiffuse@lambert/color"]


def test_the_layers_above_diffuse_take_their_share_first() -> None:
    # guide 5.: reflection, then refraction, then diffuse, each passing on the complement of its color
    glass = "BRDFVRayMtl glass {\n  diffuse=Color(1, 1, 1);\n  refract=Color(1, 1, 1);\n}\n"
    mirrorish = "BRDFVRayMtl m {\n  diffuse=Color(1, 0.6, 0.7);\n  reflect=Color(0.28, 0.28, 0.28);\n}\n"
    assert lint(glass, "VR602") == lint(mirrorish, "VR602") == []
    # with Fresnel on the reflection is weak head-on, so it is not counted
    fresnel = mirrorish.replace("\n}", "\n  fresnel=1;\n}")
    assert lint(fresnel, "VR602") == []                   # a saturated colour is not near white
    white = fresnel.replace("Color(1, 0.6, 0.7)", "Color(1, 1, 1)")
    assert [x.message for x in lint(white, "VR602")] == [f"'m.diffuse' is Color(1, 1, 1): {ONE}"]


def test_a_saturated_wire_colour_and_an_unused_material_are_not_reported() -> None:
    assert lint("BRDFDiffuse red {\n  color=Color(1, 0, 0);\n}\n", "VR602") == []
    unused = ("BRDFDiffuse white {\n  color=Color(1, 1, 1);\n}\nBRDFDiffuse grey {\n  color=Color(0.5, 0.5, 0.5);\n}\n"
              "MtlSingleBRDF m {\n  brdf=grey;\n}\nNode n {\n  material=m;\n}\n")
    assert lint(unused, "VR602") == []                    # VR204 reports 'white' once


@pytest.mark.parametrize("text", [
    "BRDFVRayMtl m {\n  diffuse=Color(0.9, 0.9, 0.9);\n}\n",       # not above 0.9
    "BRDFVRayMtl m {\n  diffuse=Color(0.95, 0.95, 0.5);\n}\n",     # not all above
    "BRDFVRayMtl m {\n}\n",                                         # default 0.5 grey
    "BRDFVRayMtl m {\n  diffuse=AColor(0.8, 0.8, 0.8, 2);\n}\n",   # alpha is not energy
    "TexBitmap t {\n}\nBRDFVRayMtl m {\n  diffuse=t;\n}\n",        # textured
    "TexBitmap t {\n}\nBRDFDiffuse d {\n  color=Color(1, 1, 1);\n  color_tex=t;\n}\n",
    "BRDFDiffuse d {\n  color=Color(0.8, 0.8, 0.8);\n}\n",
])
def test_absorbing_or_textured_diffuse_is_not_reported(text: str) -> None:
    assert lint(text, "VR602") == []
