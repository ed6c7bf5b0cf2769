"""VR409 panorama-mismatch."""

from __future__ import annotations

from ..helpers import fixed, lint, where

NEEDS = "a spherical panorama ('SettingsCamera.type'=9) needs"


def test_spherical_panorama_with_default_fovs_and_height() -> None:
    text = ("SettingsCamera {\n  type=9;\n  fov=-1;\n  height=400;\n}\n"
            "RenderView cam {\n  fov=0.785398;\n}\n"
            "CameraPhysical {\n  specify_fov=1;\n  fov=1.5;\n}\n")
    d = lint(text, "VR409")
    assert where(d) == [("VR409", 4, 10), ("VR409", 7, 7), ("VR409", 11, 7)]
    assert [x.message for x in d] == [
        f"'SettingsCamera.height' is 400: {NEEDS} a vertical field of view of 180 (degrees)",
        f"'RenderView.fov' is 0.785398 (45 degrees): {NEEDS} 2*pi (360 degrees)",
        f"'CameraPhysical.fov' (with 'specify_fov'=1) is 1.5 (85.9437 degrees): {NEEDS} 2*pi (360 degrees)"]
    assert fixed(text, "VR409") == text
    assert fixed(text, "VR409", unsafe=True) == (
        "SettingsCamera {\n  type=9;\n  fov=-1;\n  height=180;\n}\n"
        "RenderView cam {\n  fov=6.2831855;\n}\n"
        "CameraPhysical {\n  specify_fov=1;\n  fov=6.2831855;\n}\n")


def test_settings_camera_fov_and_defaults_left_out() -> None:
    text = "SettingsCamera {\n  type=9;\n  fov=3.14159;\n  height=180;\n}\nRenderView cam {\n}\n"
    d = lint(text, "VR409")
    assert where(d) == [("VR409", 3, 7), ("VR409", 6, 1)]
    assert d[0].message == (f"'SettingsCamera.fov' is 3.14159 (180 degrees): {NEEDS} 2*pi (360 degrees) "
                            "(or -1 to take the RenderView's)")
    assert d[1].message == f"'RenderView.fov' is 0.785398 (45 degrees): {NEEDS} 2*pi (360 degrees)"
    assert fixed(text, "VR409", unsafe=True) == (
        "SettingsCamera {\n  type=9;\n  fov=6.2831855;\n  height=180;\n}\nRenderView cam {\n  fov=6.2831855;\n}\n")


def test_degrees_and_animated_values() -> None:
    text = ("SettingsCamera {\n  type=9;\n  height=180;\n  fov=-1;\n}\n"
            "RenderView cam {\n  fov=interpolate((0, 6.283185), (4, 360));\n}\n")
    d = lint(text, "VR409")
    assert [x.message for x in d] == [f"'RenderView.fov' is 360 at time 4: {NEEDS} 2*pi (360 degrees)"]
    assert d[0].fix is None


def test_matching_spherical_panorama() -> None:
    good = ("SettingsCamera {\n  type=9;\n  fov=-1;\n  height=180;\n}\n"
            "RenderView cam {\n  fov=6.28319;\n}\n"
            "RenderView projector {\n  fov=0.5;\n  dont_affect_settings=1;\n}\n"
            "CameraPhysical {\n  specify_fov=0;\n}\n")
    assert lint(good, "VR409") == []
    assert lint(good.replace("fov=-1;", "fov=6.283185;"), "VR409") == []
    assert lint(good.replace("height=180;", "height=180.0005;"), "VR409") == []
    assert lint("SettingsCamera {\n  type=1;\n}\nRenderView cam {\n}\n", "VR409") == []      # spherical, not a panorama
    assert lint("SettingsCamera {\n  type=9;\n  dont_affect_settings=1;\n}\n", "VR409") == []


def test_cube_needs_six_to_one() -> None:
    cube = "SettingsCamera {\n  type=10;\n}\n"
    text = cube + "SettingsOutput {\n  img_width=4000;\n  img_height=1000;\n}\n"
    d = lint(text, "VR409")
    assert where(d) == [("VR409", 5, 13)]
    assert d[0].message == ("the image is 4000x1000 (4:1): a cubic panorama ('SettingsCamera.type'=10) needs 6:1, "
                            "e.g. 6000x1000")
    assert d[0].fix is None
    assert lint(cube + "SettingsOutput {\n  img_width=6000;\n  img_height=1000;\n}\n", "VR409") == []
    assert lint(cube, "VR409") == []                                                      # no SettingsOutput
    # stereo cubes (12:1) are VR402's; a single eye is mono again
    assert lint(text + "VRayStereoscopicSettings {\n}\n", "VR409") == []
    assert where(lint(text + "VRayStereoscopicSettings {\n  view=1;\n}\n", "VR409")) == [("VR409", 5, 13)]
