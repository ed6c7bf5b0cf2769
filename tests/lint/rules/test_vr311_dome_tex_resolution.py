"""VR311 dome-tex-resolution."""

from __future__ import annotations

import pytest

from vrtools.lint import LintConfig, lint_text

from ..helpers import fixed, lint, where

TEX = "TexBitmap hdri {\n}\n"
DOME = TEX + "LightDome dome {\n  use_dome_tex=1;\n  dome_tex=hdri;\n  tex_resolution=1024;\n}\n"


def test_a_dome_below_min_resolution_is_reported() -> None:
    d = lint(DOME, "VR311")
    assert where(d) == [("VR311", 6, 18)]
    assert d[0].message == ("'LightDome' plugin 'dome' resamples its texture at 'tex_resolution' 1024, which may "
                            "look pixelated: the guide suggests raising it (at least 2048) for high resolution images")
    assert d[0].severity.value == "info"
    assert fixed(DOME, "VR311", unsafe=True) == DOME


def test_left_out_resolution_and_rect_and_mesh_lights_at_their_defaults() -> None:
    text = (TEX + "LightDome dome {\n  use_dome_tex=1;\n  dome_tex=hdri::color;\n}\n"
            "LightRectangle rect {\n  use_rect_tex=1;\n  rect_tex=hdri;\n  tex_resolution=512;\n}\n"
            "LightMesh mesh {\n  use_tex=1;\n  tex=hdri;\n}\n")
    d = lint(text, "VR311")
    assert where(d) == [("VR311", 3, 1), ("VR311", 10, 18), ("VR311", 12, 1)]
    assert [x.message for x in d] == [
        "'LightDome' plugin 'dome' resamples its texture at 'tex_resolution' 512 (the default), which may look "
        "pixelated: the guide suggests raising it (at least 2048) for high resolution images",
        "'LightRectangle' plugin 'rect' resamples its texture at 'tex_resolution' 512, which may look pixelated: "
        "the guide suggests raising it (above the default 512) for high resolution images",
        "'LightMesh' plugin 'mesh' resamples its texture at 'tex_resolution' 256 (the default), which may look "
        "pixelated: the guide suggests raising it (above the default 256) for high resolution images",
    ]


def test_min_resolution_option() -> None:
    cfg = LintConfig(select=["VR311"], options={"VR311": {"min_resolution": 1024}})
    assert lint_text(DOME, cfg, "t.vrscene").diagnostics == []
    cfg = LintConfig(select=["VR311"], options={"VR311": {"min_resolution": 4096}})
    assert len(lint_text(DOME.replace("1024", "2048"), cfg, "t.vrscene").diagnostics) == 1


@pytest.mark.parametrize("text", [
    DOME.replace("1024", "2048"),
    DOME.replace("use_dome_tex=1", "use_dome_tex=0"),
    TEX + "LightDome dome {\n  dome_tex=hdri;\n}\n",                                   # switch off by default
    "LightDome dome {\n  use_dome_tex=1;\n  dome_tex=AColor(1, 1, 1, 1);\n}\n",       # a plain color
    TEX + "LightRectangle r {\n  use_rect_tex=1;\n  rect_tex=hdri;\n  tex_resolution=513;\n}\n",
    TEX + "LightMesh m {\n  use_tex=1;\n  tex=hdri;\n  tex_resolution=1024;\n}\n",
])
def test_high_enough_or_untextured_lights_are_not_reported(text: str) -> None:
    assert lint(text, "VR311") == []
