"""VR604 up-axis-mismatch."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

Y_UP = "SettingsUnitsInfo units {\n  scene_upDir=Vector(0, 1, 0);\n}\n"
SUN = "SunLight sun {\n  intensity_multiplier=0.1;\n}\n"
FIX_ADVICE = "the sun's elevation is measured against the wrong up axis; set both to the scene's up axis"


def test_a_y_up_scene_with_a_default_sun() -> None:
    d = lint(Y_UP + SUN, "VR604")
    assert where(d) == [("VR604", 4, 1)]
    assert d[0].message == ("'SunLight' plugin 'sun' has 'up_vector' Vector(0, 0, 1) (default) but "
                            f"'SettingsUnitsInfo.scene_upDir' is Vector(0, 1, 0): {FIX_ADVICE}")
    assert fixed(Y_UP + SUN, "VR604") == Y_UP + SUN
    after = Y_UP + "SunLight sun {\n  intensity_multiplier=0.1;\n  up_vector=Vector(0, 1, 0);\n}\n"
    assert fixed(Y_UP + SUN, "VR604", unsafe=True) == after
    assert lint(after, "VR604") == []


def test_a_y_up_sun_in_a_scene_without_scene_up_dir_has_no_fix() -> None:
    text = "SunLight sun {\n  up_vector=Vector(0, 1, 0);\n}\n"
    d = lint(text, "VR604")
    assert where(d) == [("VR604", 2, 13)]
    assert d[0].message == ("'SunLight' plugin 'sun' has 'up_vector' Vector(0, 1, 0) but "
                            f"'SettingsUnitsInfo.scene_upDir' is Vector(0, 0, 1) (default): {FIX_ADVICE}")
    assert d[0].fix is None


def test_a_half_dome_is_reported_only_beside_a_disagreeing_sun() -> None:
    dome = "LightDome dome {\n  dome_spherical=0;\n}\nLightDome sphere {\n  dome_spherical=1;\n}\n"
    d = lint(Y_UP + SUN + dome, "VR604")
    assert where(d) == [("VR604", 4, 1), ("VR604", 8, 18)]
    assert d[1].message == ("'LightDome' plugin 'dome' is a half dome centered on the scene up axis "
                            "('SettingsUnitsInfo.scene_upDir' is Vector(0, 1, 0)), but 'SunLight' plugin 'sun' has "
                            "'up_vector' Vector(0, 0, 1) (default): set 'scene_upDir' to the scene's real up axis, "
                            "or make the dome spherical")
    assert d[1].fix is None
    assert lint(Y_UP + dome, "VR604") == []
    assert lint(dome, "VR604") == []


@pytest.mark.parametrize("text", [
    Y_UP + "SunLight sun {\n  up_vector=Vector(0, 1, 0);\n}\n",
    Y_UP + "SunLight sun {\n  up_vector=Vector(0, 2, 0.05);\n}\n",       # same axis, not normalized, 1.4 deg off
    SUN,                                                                  # both default +Z
    "SettingsUnitsInfo u {\n  scene_upDir=Vector(0, 0, 1);\n}\n" + SUN,
    Y_UP + "SunLight sun {\n  up_vector=interpolate((0, Vector(0, 1, 0)));\n}\n",
])
def test_agreeing_up_axes_are_not_reported(text: str) -> None:
    assert lint(text, "VR604") == []


def test_a_sun_tilted_beyond_the_tolerance_is_reported() -> None:
    text = Y_UP + "SunLight sun {\n  up_vector=Vector(0, 1, 0.1);\n}\n"  # about 5.7 degrees off
    assert where(lint(text, "VR604")) == [("VR604", 5, 13)]
