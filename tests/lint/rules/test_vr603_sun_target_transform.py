"""VR603 sun-target-transform."""

from __future__ import annotations

from ..helpers import fixed, lint, where

SUN = "SunLight sun {\n  intensity_multiplier=0.1;\n}\n"


def test_a_sun_without_target_transform() -> None:
    d = lint(SUN, "VR603")
    assert where(d) == [("VR603", 1, 1)]
    assert d[0].message == ("'SunLight' plugin 'sun' has no 'target_transform': the guide says not to leave it "
                            "uninitialized and to set an identity transform")
    assert d[0].severity.value == "info"


def test_a_sun_with_target_transform_is_not_reported() -> None:
    text = ("SunLight sun {\n  target_transform=Transform(Matrix(Vector(1, 0, 0), Vector(0, 1, 0), "
            "Vector(0, 0, 1)), Vector(0, 0, 0));\n}\nLightDirect d {\n}\n")
    assert lint(text, "VR603") == []


def test_safe_fix_writes_the_identity() -> None:
    after = ("SunLight sun {\n  intensity_multiplier=0.1;\n  target_transform=Transform(Matrix(Vector(1, 0, 0), "
             "Vector(0, 1, 0), Vector(0, 0, 1)), Vector(0, 0, 0));\n}\n")
    assert fixed(SUN, "VR603") == after
    assert lint(after, "VR603") == []
