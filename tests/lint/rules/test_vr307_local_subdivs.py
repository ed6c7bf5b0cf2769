"""VR307 local-subdivs."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

ON = "SettingsDMCSampler dmc {\n  use_local_subdivs=1;\n  adaptive_amount=0.85;\n}\n"
OVERRIDES = ("BRDFVRayMtl m {\n  reflect_subdivs=32;\n  refract_subdivs=8;\n}\n"
             "LightOmni l {\n  shadowSubdivs=4;\n  photonSubdivs=100;\n}\n"
             "LightRectangle r {\n  subdivs=8;\n  causticSubdivs=20;\n}\n"
             "SettingsIrradianceMap im {\n  subdivs=80;\n}\n")


def test_local_subdivs_on_and_the_overrides_it_enables() -> None:
    d = lint(ON + OVERRIDES, "VR307")
    assert where(d) == [("VR307", 2, 21), ("VR307", 6, 19), ("VR307", 10, 17)]
    assert [x.message for x in d] == [
        "'SettingsDMCSampler.use_local_subdivs' is 1: the guide recommends 0, so that only the global subdivs "
        "are used",
        "'BRDFVRayMtl' plugin 'm' sets 'reflect_subdivs' 32 (default 8) while local subdivs are on: the guide "
        "recommends leaving subdivs at their defaults and disabling local subdivs",
        "'LightOmni' plugin 'l' sets 'shadowSubdivs' 4 (default 8) while local subdivs are on: the guide "
        "recommends leaving subdivs at their defaults and disabling local subdivs",
    ]
    assert [x.fix is not None for x in d] == [True, False, False]


def test_several_overrides_on_one_plugin_make_one_finding() -> None:
    text = ON + "BRDFVRayMtl m {\n  reflect_subdivs=interpolate((0, 16));\n  refract_subdivs=24;\n}\n"
    d = lint(text, "VR307")
    assert where(d)[1:] == [("VR307", 6, 19)]
    assert d[1].message == ("'BRDFVRayMtl' plugin 'm' sets 'reflect_subdivs' interpolate((0, 16)) (default 8), "
                            "'refract_subdivs' 24 (default 8) while local subdivs are on: the guide recommends "
                            "leaving subdivs at their defaults and disabling local subdivs")


def test_left_out_switch_and_missing_plugin_get_the_default_on() -> None:
    d = lint("SettingsDMCSampler dmc {\n  adaptive_amount=0.85;\n}\n", "VR307")
    assert where(d) == [("VR307", 1, 1)]
    assert d[0].message == ("'SettingsDMCSampler.use_local_subdivs' is not set (default 1): the guide recommends "
                            "0, so that only the global subdivs are used")
    d = lint("RenderView v {\n}\n" + OVERRIDES, "VR307")
    assert where(d) == [("VR307", 1, 1), ("VR307", 4, 19), ("VR307", 8, 17)]
    assert d[0].message == ("no 'SettingsDMCSampler' in the scene, so 'SettingsDMCSampler.use_local_subdivs' is "
                            "the default 1: the guide recommends 0, so that only the global subdivs are used")
    assert d[0].fix is None


@pytest.mark.parametrize("text", [
    "SettingsDMCSampler dmc {\n  use_local_subdivs=0;\n}\n" + OVERRIDES,  # overrides are ignored then
    OVERRIDES,                                                             # a fragment: setting unknown
    "SettingsDMCSampler dmc {\n  use_local_subdivs=interpolate((0, 0));\n}\n",
])
def test_local_subdivs_off_is_not_reported(text: str) -> None:
    assert lint(text, "VR307") == []


def test_unsafe_fix_turns_local_subdivs_off() -> None:
    assert fixed(ON + OVERRIDES, "VR307") == ON + OVERRIDES
    after = fixed(ON + OVERRIDES, "VR307", unsafe=True)
    assert after == ON.replace("use_local_subdivs=1", "use_local_subdivs=0") + OVERRIDES
    assert lint(after, "VR307") == []
    assert fixed("SettingsDMCSampler dmc {\n}\n", "VR307", unsafe=True) == (
        "SettingsDMCSampler dmc {\n  use_local_subdivs=0;\n}\n")
