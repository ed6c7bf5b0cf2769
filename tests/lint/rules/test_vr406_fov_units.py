"""VR406 fov-units."""

from __future__ import annotations

from ..helpers import fixed, lint, where


def test_fov_in_degrees() -> None:
    text = "RenderView cam {\n  fov=45;\n}\n"
    d = lint(text, "VR406")
    assert where(d) == [("VR406", 2, 7)]
    assert d[0].message == ("'RenderView.fov' is 45: above 2*pi, so it looks like degrees; expected radians "
                            "(0.785398 for 45 degrees)")
    assert fixed(text, "VR406") == text
    assert fixed(text, "VR406", unsafe=True) == "RenderView cam {\n  fov=0.7853982;\n}\n"


def test_every_camera_plugin_is_checked() -> None:
    text = ("SettingsCamera {\n  fov=60;\n}\n"
            "CameraPhysical {\n  specify_fov=1;\n  fov=90;\n}\n")
    d = lint(text, "VR406")
    assert where(d) == [("VR406", 2, 7), ("VR406", 6, 7)]
    assert d[1].message == ("'CameraPhysical.fov' is 90: above 2*pi, so it looks like degrees; expected radians "
                            "(1.5708 for 90 degrees)")
    assert fixed(text, "VR406", unsafe=True) == ("SettingsCamera {\n  fov=1.0471976;\n}\n"
                                                 "CameraPhysical {\n  specify_fov=1;\n  fov=1.5707964;\n}\n")


def test_fov_not_positive() -> None:
    d = lint("SettingsCamera {\n  fov=0;\n}\nRenderView cam {\n  fov=-0.5;\n}\n", "VR406")
    assert where(d) == [("VR406", 2, 7), ("VR406", 5, 7)]
    assert [x.message for x in d] == [
        "'SettingsCamera.fov' is 0: expected a positive angle in radians (or -1 to take it from 'RenderView')",
        "'RenderView.fov' is -0.5: expected a positive angle in radians"]
    assert all(x.fix is None for x in d)


def test_above_pi_on_a_perspective_camera() -> None:
    text = "SettingsCamera {\n  type=0;\n}\nRenderView cam {\n  fov=4;\n}\n"
    d = lint(text, "VR406")
    assert where(d) == [("VR406", 5, 7)]
    assert d[0].message == ("'RenderView.fov' is 4: above pi (180 degrees), more than a perspective camera "
                            "('SettingsCamera' type 0) can show; expected radians below pi")
    assert d[0].fix is None
    assert where(lint("RenderView cam {\n  fov=3.2;\n}\n", "VR406")) == [("VR406", 2, 7)]   # no SettingsCamera
    assert lint("RenderView cam {\n  fov=3.1416;\n}\n", "VR406") == []                       # pi, rounded


def test_panoramas_may_be_wide() -> None:
    pano = "SettingsCamera {\n  type=9;\n  fov=6.28319;\n}\nRenderView cam {\n  fov=6.283185;\n}\n"
    assert lint(pano, "VR406") == []
    assert lint("SettingsCamera {\n  type=5;\n}\nRenderView cam {\n  fov=4;\n}\n", "VR406") == []
    # just above 2*pi: too wide, but not degrees
    d = lint("SettingsCamera {\n  type=9;\n}\nRenderView cam {\n  fov=6.29;\n}\n", "VR406")
    assert [x.message for x in d] == ["'RenderView.fov' is 6.29: above 2*pi (360 degrees), the widest a camera "
                                      "can see; expected radians up to 6.283185"]
    assert d[0].fix is None
    assert where(lint("SettingsCamera {\n  type=9;\n}\nRenderView cam {\n  fov=360;\n}\n", "VR406")) == [
        ("VR406", 5, 7)]


def test_values_that_are_not_used_or_mean_something_else() -> None:
    assert lint("SettingsCamera {\n  fov=-1;\n}\n", "VR406") == []
    assert lint("RenderView cam {\n  orthographic=1;\n  fov=45;\n}\n", "VR406") == []
    assert lint("CameraPhysical {\n  specify_fov=0;\n  fov=90;\n}\n", "VR406") == []
    assert lint("RenderView cam {\n  fov=0.785398;\n}\nCameraPhysical {\n}\n", "VR406") == []


def test_animated_fov_is_checked_at_every_key() -> None:
    text = "RenderView cam {\n  fov=interpolate((0, 0.8), (10, 50));\n}\n"
    d = lint(text, "VR406")
    assert where(d) == [("VR406", 2, 7)]
    assert d[0].message == ("'RenderView.fov' is 50 at time 10: above 2*pi, so it looks like degrees; "
                            "expected radians (0.872665 for 50 degrees)")
    assert d[0].fix is None


def test_settings_camera_fov_beside_a_render_view_fov_is_information() -> None:
    # V-Ray for SketchUp writes SettingsCamera fov=2*pi with type 0; the perspective camera renders
    # with RenderView.fov, so the SettingsCamera value is not what renders
    text = "SettingsCamera c {\n  type=0;\n  fov=6.283185;\n}\nRenderView v {\n  fov=0.957709;\n}\n"
    (d,) = lint(text, "VR406")
    assert d.severity.value == "info" and "renders with 'RenderView.fov'" in d.message
    (d,) = lint(text.replace("  fov=0.957709;\n", ""), "VR406")
    assert d.severity.value == "error"
