"""VR605 shadows-off."""

from __future__ import annotations

from ..helpers import fixed, lint, where

TEXT = ("LightOmni lamp {\n  shadows=0;\n}\n"
        "SunLight sun {\n  shadows=interpolate((0, 1), (10, 0));\n}\n"
        "LightRectangle r {\n  enabled=0;\n  shadows=1;\n}\n"
        "BRDFVRayMtl m {\n}\n")


def test_lights_with_shadows_off() -> None:
    d = lint(TEXT, "VR605")
    assert where(d) == [("VR605", 2, 11), ("VR605", 5, 11)]
    assert [x.message for x in d] == [
        "'LightOmni' plugin 'lamp' has 'shadows' 0, so it casts no shadows: the guide does not recommend "
        "turning them off",
        "'SunLight' plugin 'sun' has 'shadows' interpolate((0, 1), (10, 0)), so it casts no shadows: the guide "
        "does not recommend turning them off",
    ]
    assert d[0].severity.value == "info" and all(x.fix is None for x in d)
    assert fixed(TEXT, "VR605", unsafe=True) == TEXT


def test_shadows_on_or_left_out_and_non_lights_are_not_reported() -> None:
    text = "LightOmni a {\n  shadows=1;\n}\nLightSpot b {\n}\nMtlWrapper w {\n  shadows=0;\n}\n"
    assert lint(text, "VR605") == []


def test_fill_lights_beside_a_shadow_casting_key_light_are_not_reported() -> None:
    key_and_fill = "LightRectangle key {\n}\nLightOmni fill {\n  shadows=0;\n}\n"
    assert lint(key_and_fill, "VR605") == []
    # a key light that is switched off does not count; an ambient light is VR301's
    assert where(lint(key_and_fill.replace("key {\n", "key {\n  enabled=0;\n"), "VR605")) == [("VR605", 5, 11)]
    assert lint("LightAmbient a {\n  shadows=0;\n}\n", "VR605") == []
