"""VR310 bitmap-gamma."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

MSG = ("'{name}' reads the 8-bit image '{base}' with {state}, so its colors are not decoded to linear: the guide "
       "says to use color_space=2 (sRGB) or color_space=1 with gamma=0.4545")


def scene(bitmap: str, use: str = "diffuse=t;") -> str:
    """A BitmapBuffer ``b`` (body ``bitmap``) read by TexBitmap ``t``, which a BRDFVRayMtl uses as ``use``."""
    return (f"BitmapBuffer b {{\n{bitmap}}}\n"
            "TexBitmap t {\n  bitmap=b;\n}\n"
            f"BRDFVRayMtl m {{\n  {use}\n}}\n")


def test_defaults_read_an_8_bit_color_texture_undecoded() -> None:
    text = scene('  file="maps/wood.jpg";\n')
    d = lint(text, "VR310")
    assert where(d) == [("VR310", 1, 1)]
    assert d[0].message == MSG.format(name="b", base="wood.jpg", state="color_space 1 (default) and gamma 1 (default)")
    assert fixed(text, "VR310") == text
    assert fixed(text, "VR310", unsafe=True) == scene('  file="maps/wood.jpg";\n  transfer_function=2;\n')


def test_linear_and_wrong_gamma_are_reported_at_the_parameter() -> None:
    d = lint(scene('  file="C:\\\\tex\\\\paint.PNG";\n  color_space=0;\n'), "VR310")
    assert where(d) == [("VR310", 3, 15)]
    assert d[0].message == MSG.format(name="b", base="paint.PNG", state="color_space 0")
    d = lint(scene('  file="a.tga";\n  gamma=2.2;\n'), "VR310")
    assert where(d) == [("VR310", 3, 9)]
    assert d[0].message == MSG.format(name="b", base="a.tga", state="color_space 1 (default) and gamma 2.2")


def test_transfer_function_takes_precedence_and_is_what_the_fix_sets() -> None:
    text = scene('  file="a.bmp";\n  color_space=2;\n  transfer_function=1;\n')
    d = lint(text, "VR310")
    assert where(d) == [("VR310", 4, 21)]
    assert d[0].message == MSG.format(name="b", base="a.bmp", state="transfer_function 1 and gamma 1 (default)")
    assert fixed(text, "VR310", unsafe=True) == scene('  file="a.bmp";\n  color_space=2;\n  transfer_function=2;\n')


def test_a_bitmap_nothing_uses_is_not_reported() -> None:
    assert lint('BitmapBuffer lone {\n  file="x.gif";\n}\n', "VR310") == []


def test_color_use_through_another_texture_is_followed() -> None:
    text = ('BitmapBuffer b {\n  file="a.png";\n}\nTexBitmap t {\n  bitmap=b;\n}\n'
            "TexAColorOp op {\n  color_a=t;\n  mult_a=t::out_alpha;\n}\n"
            "BRDFVRayMtl m {\n  reflect_glossiness=t::out_intensity;\n  diffuse=op::product;\n}\n")
    assert where(lint(text, "VR310")) == [("VR310", 1, 1)]


@pytest.mark.parametrize("text", [
    scene('  file="a.png";\n  color_space=2;\n'),
    scene('  file="a.png";\n  color_space=1;\n  gamma=0.4545;\n'),
    scene('  file="a.png";\n  gamma=0.454545;\n'),                     # color_space default 1
    scene('  file="a.jpeg";\n  transfer_function=3;\n'),               # auto
    scene('  file="a.jpg";\n  transfer_function=2;\n  color_space=0;\n'),
    scene('  file="a.exr";\n'),                                        # float image
    scene('  file="a.tif";\n'),                                        # TIFF: bit depth unknown
    scene('  file="a.png";\n', "bump_map=t;"),                         # data, not color
    scene('  file="a.png";\n', "reflect_glossiness=t::out_intensity;"),
    ('BitmapBuffer b {\n  file="n.png";\n}\nTexBitmap t {\n  bitmap=b;\n}\n'
     "BRDFDiffuse d {\n}\nBRDFBump bump {\n  base_brdf=d;\n  bump_tex_color=t;\n}\n"),
    ('BitmapBuffer b {\n  file="a.png";\n}\nTexBitmap t {\n  bitmap=b;\n}\n'
     "TexMaxGamma g {\n  input=t;\n  color_space=2;\n}\nBRDFVRayMtl m {\n  diffuse=g;\n}\n"),
])
def test_decoded_float_and_data_textures_are_not_reported(text: str) -> None:
    assert lint(text, "VR310") == []
