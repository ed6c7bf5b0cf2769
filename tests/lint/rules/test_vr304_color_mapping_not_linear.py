"""VR304 color-mapping-not-linear: one finding per SettingsColorMapping, silent when linear."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

LEGACY = "SettingsColorMapping cm {\n  type=0;\n  gamma=1;\n  adaptation_only=0;\n  linearWorkflow=1;\n}\n"
LINEAR = "SettingsColorMapping cm {\n  type=6;\n  gamma=2.2;\n  adaptation_only=2;\n  linearWorkflow=0;\n}\n"
HEAD = "'SettingsColorMapping' differs from the guide's linear-workflow values: "


def test_one_finding_per_plugin_listing_every_difference() -> None:
    d = lint(LEGACY, "VR304")
    assert where(d) == [("VR304", 2, 8)]
    assert d[0].message == HEAD + ("'type' 0 (guide: 6), 'gamma' 1 (guide: 2.2), 'adaptation_only' 0 (guide: 2), "
                                   "'linearWorkflow' 1 (guide: 0)")


def test_left_out_parameters_count_with_their_defaults() -> None:
    (d,) = lint("SettingsColorMapping cm {\n  type=6;\n}\n", "VR304")
    assert d.message == HEAD + ("'gamma' not set (default 1) (guide: 2.2), "
                                "'adaptation_only' not set (default 0) (guide: 2)")


def test_multipliers_and_type_are_compared_too() -> None:
    (d,) = lint("SettingsColorMapping cm {\n  type=6;\n  dark_mult=0.1;\n  bright_mult=0.1;\n  gamma=2.2;\n"
                "  adaptation_only=2;\n}\n", "VR304")
    assert d.message == HEAD + "'dark_mult' 0.1 (guide: 1), 'bright_mult' 0.1 (guide: 1)"
    (d,) = lint("SettingsColorMapping cm {\n  type=6;\n  gamma=1.8;\n  adaptation_only=2;\n}\n", "VR304")
    assert "'gamma' 1.8 (guide: 2.2)" in d.message
    # a linear type that bakes no gamma maps nothing, whatever the display gamma
    assert lint("SettingsColorMapping cm {\n  gamma=1.8;\n  adaptation_only=2;\n}\n", "VR304") == []


def test_a_renderable_scene_without_color_mapping_is_linear_by_default() -> None:
    text = "Node n {\n}\nRenderView cam {\n}\nRenderView other {\n}\n"
    assert lint(text, "VR304") == []          # the plugin defaults map nothing


@pytest.mark.parametrize("text", [
    LINEAR,
    "SettingsColorMapping cm {\n  type=6;\n  gamma=2.2;\n  adaptation_only=2;\n}\n",
    "SettingsColorMapping cm {\n  type=6;\n  gamma=interpolate((0, 2.2), (5, 2.2));\n  adaptation_only=2;\n}\n",
    "RenderView v {\n}\n" + LINEAR,
    # provably linear output: nothing is mapped
    "SettingsColorMapping cm {\n  type=0;\n  gamma=1;\n}\n",
    "SettingsColorMapping cm {\n  type=0;\n  gamma=2.2;\n  adaptation_only=2;\n}\n",
    "SettingsColorMapping cm {\n}\n",
])
def test_linear_workflow_and_linear_output_are_not_reported(text: str) -> None:
    assert lint(text, "VR304") == []


def test_the_unsafe_fix_sets_every_listed_value_at_once() -> None:
    assert fixed(LEGACY, "VR304") == LEGACY
    out = fixed(LEGACY, "VR304", unsafe=True)
    assert out == ("SettingsColorMapping cm {\n  type=6;\n  gamma=2.2;\n  adaptation_only=2;\n"
                   "  linearWorkflow=0;\n}\n")
    assert lint(out, "VR304") == []
