"""VR302 deprecated-value."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

FIXED = "SettingsImageSampler s {\n  type=0;\n}\n"
SUBDIV = "SettingsImageSampler s {\n  type=2;\n  min_shade_rate=6;\n}\n"
GI = "SettingsGI gi {\n  on=1;\n  primary_engine=1;\n  secondary_engine=1;\n}\n"


def test_fixed_and_adaptive_subdivision_samplers() -> None:
    d = lint(FIXED, "VR302")
    assert where(d) == [("VR302", 2, 8)]
    assert d[0].message == ("'SettingsImageSampler.type' is 0: the fixed image sampler is not recommended "
                            "(guide 6.2); use 1 (adaptive) or 3 (progressive)")
    d = lint(SUBDIV, "VR302")
    assert where(d) == [("VR302", 2, 8)]
    assert d[0].message == ("'SettingsImageSampler.type' is 2: the adaptive subdivision image sampler is "
                            "deprecated (guide 6.2); use 1 (adaptive) or 3 (progressive)")


def test_a_sampler_without_type_gets_the_fixed_default() -> None:
    text = "SettingsImageSampler s {\n  min_shade_rate=6;\n}\n"
    d = lint(text, "VR302")
    assert where(d) == [("VR302", 1, 1)]
    assert d[0].message == ("'SettingsImageSampler.type' is not set (default 0): the fixed image sampler is not "
                            "recommended (guide 6.2); use 1 (adaptive) or 3 (progressive)")
    assert fixed(text, "VR302", unsafe=True) == "SettingsImageSampler s {\n  min_shade_rate=6;\n  type=1;\n}\n"


def test_photon_map_gi_engines_have_no_fix() -> None:
    d = lint(GI, "VR302")
    assert where(d) == [("VR302", 3, 18), ("VR302", 4, 20)]
    assert [x.message for x in d] == [
        "'SettingsGI.primary_engine' is 1: photon map GI is not recommended (guide 6.4); "
        "use 2 (brute force) or 0 (irradiance map)",
        "'SettingsGI.secondary_engine' is 1: photon map GI is not recommended (guide 6.4); "
        "use 3 (light cache) or 2 (brute force)",
    ]
    assert all(x.fix is None for x in d)
    assert fixed(GI, "VR302", unsafe=True) == GI


def test_animated_values_are_checked_key_by_key() -> None:
    text = "SettingsImageSampler s {\n  type=interpolate((0, 1), (10, 2));\n}\n"
    d = lint(text, "VR302")
    assert [x.message for x in d] == [
        "'SettingsImageSampler.type' is interpolate((0, 1), (10, 2)): the adaptive subdivision image sampler "
        "is deprecated (guide 6.2); use 1 (adaptive) or 3 (progressive)"]


def test_a_renderable_scene_without_a_sampler_is_reported_at_the_render_view() -> None:
    text = "Node n {\n}\nRenderView cam {\n  fov=0.8;\n}\n"
    d = lint(text, "VR302")
    assert where(d) == [("VR302", 3, 1)]
    assert d[0].message == ("no 'SettingsImageSampler' in the scene, so 'SettingsImageSampler.type' is the "
                            "default 0: the fixed image sampler is not recommended (guide 6.2); use 1 (adaptive) "
                            "or 3 (progressive)")
    assert d[0].fix is None
    assert lint("Node n {\n}\n", "VR302") == []  # a fragment without a RenderView


@pytest.mark.parametrize("text", [
    "SettingsImageSampler s {\n  type=1;\n}\n",
    "SettingsImageSampler s {\n  type=3;\n}\n",
    "SettingsGI gi {\n  primary_engine=2;\n  secondary_engine=3;\n}\n",
    "SettingsGI gi {\n  primary_engine=0;\n  secondary_engine=0;\n}\n",
    "SettingsGI gi {\n}\nRenderView v {\n}\nSettingsImageSampler s {\n  type=1;\n}\n",
])
def test_recommended_values_are_not_reported(text: str) -> None:
    assert lint(text, "VR302") == []


def test_unsafe_fix_sets_the_adaptive_sampler_and_the_safe_pass_does_nothing() -> None:
    assert fixed(SUBDIV, "VR302") == SUBDIV
    assert fixed(SUBDIV, "VR302", unsafe=True) == "SettingsImageSampler s {\n  type=1;\n  min_shade_rate=6;\n}\n"
