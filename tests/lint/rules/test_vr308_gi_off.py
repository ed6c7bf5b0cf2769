"""VR308 gi-off."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

OFF = "SettingsGI gi {\n  on=0;\n  primary_engine=2;\n}\n"


def test_gi_off_is_reported() -> None:
    d = lint(OFF, "VR308")
    assert where(d) == [("VR308", 2, 6)]
    assert d[0].message == ("'SettingsGI.on' is 0, so global illumination is off: the guide says any "
                            "photorealistic render needs GI")


def test_left_out_and_missing_get_the_default_off() -> None:
    d = lint("SettingsGI gi {\n  primary_engine=2;\n}\n", "VR308")
    assert where(d) == [("VR308", 1, 1)]
    assert d[0].message == ("'SettingsGI.on' is not set (default 0), so global illumination is off: the guide "
                            "says any photorealistic render needs GI")
    d = lint("Node n {\n}\nRenderView v {\n}\n", "VR308")
    assert where(d) == [("VR308", 3, 1)]
    assert d[0].message == ("no 'SettingsGI' in the scene, so global illumination is off (the default): the guide "
                            "says any photorealistic render needs GI")
    assert d[0].fix is not None and not d[0].fix.safe      # adds SettingsGI { on=1; }


@pytest.mark.parametrize("text", [
    "SettingsGI gi {\n  on=1;\n}\n",
    "SettingsGI gi {\n  on=interpolate((0, 1), (10, 1));\n}\n",
    "Node n {\n}\n",  # not a renderable scene on its own
])
def test_gi_on_is_not_reported(text: str) -> None:
    assert lint(text, "VR308") == []


def test_unsafe_fix_turns_gi_on() -> None:
    assert fixed(OFF, "VR308") == OFF
    assert fixed(OFF, "VR308", unsafe=True) == "SettingsGI gi {\n  on=1;\n  primary_engine=2;\n}\n"
    assert fixed("SettingsGI gi {\n}\n", "VR308", unsafe=True) == "SettingsGI gi {\n  on=1;\n}\n"


def test_unsafe_fix_adds_the_missing_settings_gi() -> None:
    text = "RenderView v {\n}\nNode n {\n}\nSettingsOutput o {\n}\n"
    out = fixed(text, "VR308", unsafe=True)
    assert out.startswith(text) and "SettingsGI settingsGI {\n  on=1;\n}" in out
    assert lint(out, "VR308") == []
