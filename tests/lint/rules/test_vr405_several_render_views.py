"""VR405 several-render-views."""

from __future__ import annotations

from ..helpers import lint, where


def test_two_render_cameras() -> None:
    text = ("RenderView front {\n  fov=0.8;\n}\n"
            "RenderView projector {\n  dont_affect_settings=1;\n}\n"
            "RenderView side {\n  fov=0.6;\n}\n")
    d = lint(text, "VR405")
    assert where(d) == [("VR405", 7, 1)]
    assert d[0].message == ("2 'RenderView' plugins are render cameras ('front', 'side'): expected one; "
                            "set 'dont_affect_settings=1' on all but the camera to render")
    assert d[0].fix is None


def test_every_extra_camera_is_reported() -> None:
    text = "RenderView a {\n}\nRenderView b {\n  dont_affect_settings=0;\n}\nRenderView c {\n}\n"
    d = lint(text, "VR405")
    assert where(d) == [("VR405", 3, 1), ("VR405", 6, 1)]
    assert all("3 'RenderView' plugins are render cameras ('a', 'b', 'c')" in x.message for x in d)


def test_one_render_camera() -> None:
    assert lint("RenderView a {\n}\n", "VR405") == []
    assert lint("RenderView a {\n}\nRenderView b {\n  dont_affect_settings=1;\n}\n", "VR405") == []
    assert lint("RenderView a {\n  dont_affect_settings=1;\n}\nRenderView b {\n  dont_affect_settings=1;\n}\n",
                "VR405") == []
    # repeated blocks of one camera (per-frame animation) are one plugin
    assert lint("RenderView a {\n  fov=0.5;\n}\nRenderView a {\n  fov=0.6;\n}\n", "VR405") == []
