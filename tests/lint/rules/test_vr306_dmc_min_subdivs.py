"""VR306 dmc-min-subdivs."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

HIGH = "SettingsImageSampler s {\n  type=1;\n  dmc_minSubdivs=4;\n  dmc_maxSubdivs=24;\n}\n"


def test_above_1_with_the_adaptive_sampler_is_reported() -> None:
    d = lint(HIGH, "VR306")
    assert where(d) == [("VR306", 3, 18)]
    assert d[0].message == ("'SettingsImageSampler.dmc_minSubdivs' is 4: the guide recommends keeping it at 1 "
                            "to avoid unnecessary sampling")
    d = lint("SettingsImageSampler s {\n  type=1;\n  dmc_minSubdivs=2;\n}\n", "VR306")
    assert [x.message for x in d] == ["'SettingsImageSampler.dmc_minSubdivs' is 2: the guide recommends keeping "
                                      "it at 1 to avoid unnecessary sampling"]


@pytest.mark.parametrize("text", [
    "SettingsImageSampler s {\n  type=1;\n  dmc_minSubdivs=1;\n}\n",
    "SettingsImageSampler s {\n  type=1;\n}\n",                       # default 1
    "SettingsImageSampler s {\n  type=3;\n  dmc_minSubdivs=4;\n}\n",  # progressive ignores it
    "SettingsImageSampler s {\n  dmc_minSubdivs=4;\n}\n",             # default type 0, fixed
    "RenderView v {\n}\n",
])
def test_one_or_another_sampler_is_not_reported(text: str) -> None:
    assert lint(text, "VR306") == []


def test_unsafe_fix_sets_1() -> None:
    assert fixed(HIGH, "VR306") == HIGH
    assert fixed(HIGH, "VR306", unsafe=True) == (
        "SettingsImageSampler s {\n  type=1;\n  dmc_minSubdivs=1;\n  dmc_maxSubdivs=24;\n}\n")
