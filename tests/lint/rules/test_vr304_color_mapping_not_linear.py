"""VR304 color-mapping-not-linear."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

LEGACY = "SettingsColorMapping cm {\n  type=0;\n  gamma=1;\n  adaptation_only=0;\n  linearWorkflow=1;\n}\n"
LINEAR = "SettingsColorMapping cm {\n  type=6;\n  gamma=2.2;\n  adaptation_only=2;\n  linearWorkflow=0;\n}\n"


def test_one_finding_per_bad_parameter() -> None:
    d = lint(LEGACY, "VR304")
    assert where(d) == [("VR304", 3, 9), ("VR304", 4, 19), ("VR304", 5, 18)]
    assert [x.message for x in d] == [
        "'SettingsColorMapping.gamma' is 1: the guide recommends 2.2 for linear workflow",
        "'SettingsColorMapping.adaptation_only' is 0: the guide recommends 2 for linear workflow",
        "'SettingsColorMapping.linearWorkflow' is 1: the guide recommends 0 for linear workflow",
    ]


def test_left_out_parameters_get_the_legacy_defaults() -> None:
    d = lint("SettingsColorMapping cm {\n  type=6;\n}\n", "VR304")
    assert where(d) == [("VR304", 1, 1), ("VR304", 1, 1)]
    assert [x.message for x in d] == [  # same position: sorted by message
        "'SettingsColorMapping.adaptation_only' is not set (default 0): the guide recommends 2 for linear workflow",
        "'SettingsColorMapping.gamma' is not set (default 1): the guide recommends 2.2 for linear workflow",
    ]


def test_other_gammas_are_reported_too() -> None:
    d = lint("SettingsColorMapping cm {\n  gamma=1.8;\n  adaptation_only=2;\n}\n", "VR304")
    assert [x.message for x in d] == [
        "'SettingsColorMapping.gamma' is 1.8: the guide recommends 2.2 for linear workflow"]


def test_a_renderable_scene_without_color_mapping_is_reported_once_at_the_first_render_view() -> None:
    text = "Node n {\n}\nRenderView cam {\n}\nRenderView other {\n}\n"
    d = lint(text, "VR304")
    assert where(d) == [("VR304", 3, 1)]
    assert d[0].message == ("no 'SettingsColorMapping' in the scene, so its defaults apply (gamma 1, "
                            "adaptation_only 0): the guide recommends gamma=2.2, adaptation_only=2 for linear "
                            "workflow")
    assert d[0].fix is None
    assert lint("Node n {\n}\n", "VR304") == []  # not a renderable scene on its own


@pytest.mark.parametrize("text", [
    LINEAR,
    "SettingsColorMapping cm {\n  gamma=2.2;\n  adaptation_only=2;\n}\n",
    "SettingsColorMapping cm {\n  gamma=interpolate((0, 2.2), (5, 2.2));\n  adaptation_only=2;\n}\n",
    "RenderView v {\n}\n" + LINEAR,
])
def test_linear_workflow_is_not_reported(text: str) -> None:
    assert lint(text, "VR304") == []


def test_unsafe_fixes_set_the_recommended_values() -> None:
    assert fixed(LEGACY, "VR304") == LEGACY
    assert fixed(LEGACY, "VR304", unsafe=True) == (
        "SettingsColorMapping cm {\n  type=0;\n  gamma=2.2;\n  adaptation_only=2;\n  linearWorkflow=0;\n}\n")
    assert fixed("SettingsColorMapping cm {\n}\n", "VR304", unsafe=True) == (
        "SettingsColorMapping cm {\n  adaptation_only=2;\n  gamma=2.2;\n}\n")
    assert lint(fixed(LEGACY, "VR304", unsafe=True), "VR304") == []
