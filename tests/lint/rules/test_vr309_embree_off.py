"""VR309 embree-off."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

OFF = "SettingsRaycaster rc {\n  maxLevels=80;\n  embreeUse=0;\n  embreeUseMB=1;\n}\n"


def test_embree_off_is_reported() -> None:
    d = lint(OFF, "VR309")
    assert where(d) == [("VR309", 3, 13)]
    assert d[0].message == "'SettingsRaycaster.embreeUse' is 0: the guide recommends 1, Embree makes ray tracing faster"


@pytest.mark.parametrize("text", [
    "SettingsRaycaster rc {\n  embreeUse=1;\n}\n",
    "SettingsRaycaster rc {\n  maxLevels=80;\n}\n",  # current V-Ray's default is 1
    "RenderView v {\n}\n",
])
def test_embree_on_or_left_out_is_not_reported(text: str) -> None:
    assert lint(text, "VR309") == []


def test_safe_fix_turns_embree_on() -> None:
    after = "SettingsRaycaster rc {\n  maxLevels=80;\n  embreeUse=1;\n  embreeUseMB=1;\n}\n"
    assert fixed(OFF, "VR309") == after
    assert fixed(OFF, "VR309", unsafe=True) == after
