"""VR402 stereo-resolution."""

from __future__ import annotations

from ..helpers import lint, where

PANO = "SettingsCamera {\n  type=9;\n  fov=6.283185;\n  height=180;\n}\n"
CUBE = "SettingsCamera {\n  type=10;\n}\n"


def output(w: int, h: int, extra: str = "") -> str:
    return f"SettingsOutput {{\n  img_width={w};\n  img_height={h};\n{extra}}}\n"


def test_stereo_spherical_panorama_at_the_mono_size() -> None:
    text = PANO + output(2048, 1024) + "VRayStereoscopicSettings {\n}\n"
    d = lint(text, "VR402")
    assert where(d) == [("VR402", 7, 13)]
    assert d[0].message == ("stereo spherical panorama ('VRayStereoscopicSettings') renders at 2048x1024 (2:1): "
                            "side-by-side stereo needs 4:1, e.g. 4096x1024 (2:1 for each eye)")
    assert d[0].fix is None


def test_gpu_stereo_cube_at_the_mono_size() -> None:
    text = CUBE + output(6000, 1000) + "RenderView cam {\n  stereo_on=1;\n}\n"
    d = lint(text, "VR402")
    assert where(d) == [("VR402", 5, 13)]
    assert d[0].message == ("stereo cubic 6x1 panorama ('RenderView.stereo_on'=1) renders at 6000x1000 (6:1): "
                            "side-by-side stereo needs 12:1, e.g. 12000x1000 (6:1 for each eye)")


def test_top_bottom_doubles_the_height() -> None:
    stereo = "VRayStereoscopicSettings {\n  output_layout=1;\n}\n"
    d = lint(PANO + output(2048, 1024) + stereo, "VR402")
    assert [x.message for x in d] == [
        "stereo spherical panorama ('VRayStereoscopicSettings') renders at 2048x1024 (2:1): top-bottom stereo "
        "needs 1:1, e.g. 2048x2048 (2:1 for each eye)"]
    assert lint(PANO + output(2048, 2048) + stereo, "VR402") == []
    gpu = CUBE + output(3000, 1000) + "RenderView cam {\n  stereo_on=2;\n}\n"
    assert lint(gpu, "VR402") == []


def test_doubled_sizes_pass_to_the_pixel() -> None:
    stereo = "VRayStereoscopicSettings {\n}\n"
    assert lint(PANO + output(4096, 1024) + stereo, "VR402") == []
    assert lint(PANO + output(4097, 1024) + stereo, "VR402") == []
    assert where(lint(PANO + output(4098, 1024) + stereo, "VR402")) == [("VR402", 7, 13)]
    assert lint(CUBE + output(12000, 1000) + stereo, "VR402") == []


def test_only_where_the_mono_aspect_is_known() -> None:
    stereo = "VRayStereoscopicSettings {\n}\n"
    mono = PANO + output(2048, 1024)
    assert lint(mono, "VR402") == []                                               # not stereo
    assert lint(mono + "RenderView cam {\n  stereo_on=0;\n}\n", "VR402") == []
    partial = "SettingsCamera {\n  type=9;\n  fov=6.283185;\n  height=90;\n}\n"
    assert lint(partial + output(2048, 1024) + stereo, "VR402") == []              # not the whole sphere
    assert lint("SettingsCamera {\n  type=0;\n}\n" + output(640, 480) + stereo, "VR402") == []
    assert lint(PANO + stereo, "VR402") == []                                      # no SettingsOutput
    assert lint(PANO + output(2048, 1024, "  img_pixelAspect=2;\n") + stereo, "VR402") == []


def test_not_when_vray_sizes_the_image_or_renders_one_eye() -> None:
    mono = PANO + output(2048, 1024)
    assert lint(mono + "VRayStereoscopicSettings {\n  adjust_resolution=1;\n}\n", "VR402") == []
    assert lint(mono + "VRayStereoscopicSettings {\n  view=1;\n}\n", "VR402") == []
    assert lint(mono + "RenderView cam {\n  stereo_on=1;\n  stereo_view=2;\n}\n", "VR402") == []
    # a projection camera with stereo on does not make the render stereo
    assert lint(mono + "RenderView p {\n  stereo_on=1;\n  dont_affect_settings=1;\n}\n", "VR402") == []


def test_panorama_fov_from_render_view() -> None:
    cam = "SettingsCamera {\n  type=9;\n  fov=-1;\n  height=180;\n}\n"
    view = "RenderView cam {\n  fov=6.28319;\n  stereo_on=1;\n}\n"
    assert where(lint(cam + output(2048, 1024) + view, "VR402")) == [("VR402", 7, 13)]
