"""VR305 min-shade-rate."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

LOW = "SettingsImageSampler s {\n  type=1;\n  min_shade_rate=2;\n}\n"


def test_outside_6_to_8_is_reported() -> None:
    d = lint(LOW, "VR305")
    assert where(d) == [("VR305", 3, 18)]
    assert d[0].message == "'SettingsImageSampler.min_shade_rate' is 2: the guide recommends 6 to 8"
    d = lint("SettingsImageSampler s {\n  min_shade_rate=9;\n}\n", "VR305")
    assert [x.message for x in d] == ["'SettingsImageSampler.min_shade_rate' is 9: the guide recommends 6 to 8"]


def test_left_out_gets_the_plugin_default() -> None:
    d = lint("SettingsImageSampler s {\n  type=1;\n}\n", "VR305")
    assert where(d) == [("VR305", 1, 1)]
    assert d[0].message == ("'SettingsImageSampler.min_shade_rate' is not set (default 0): the guide "
                            "recommends 6 to 8")


def test_a_renderable_scene_without_a_sampler_is_reported_at_the_render_view() -> None:
    d = lint("RenderView v {\n}\n", "VR305")
    assert where(d) == [("VR305", 1, 1)]
    assert d[0].message == ("no 'SettingsImageSampler' in the scene, so 'SettingsImageSampler.min_shade_rate' "
                            "is the default 0: the guide recommends 6 to 8")
    assert d[0].fix is None
    assert lint("Node n {\n}\n", "VR305") == []


@pytest.mark.parametrize("rate", ["6", "7", "8", "interpolate((0, 6), (9, 8))"])
def test_6_to_8_is_not_reported(rate: str) -> None:
    assert lint(f"SettingsImageSampler s {{\n  min_shade_rate={rate};\n}}\n", "VR305") == []


def test_unsafe_fix_sets_6() -> None:
    assert fixed(LOW, "VR305") == LOW
    assert fixed(LOW, "VR305", unsafe=True) == "SettingsImageSampler s {\n  type=1;\n  min_shade_rate=6;\n}\n"
