"""VR410 physical-camera-conflict."""

from __future__ import annotations

from ..helpers import lint, where


def test_physical_camera_with_motion_blur_and_dof() -> None:
    text = ("CameraPhysical physCam {\n  f_number=8;\n}\n"
            "SettingsMotionBlur {\n  on=1;\n}\n"
            "SettingsCameraDof {\n  on=1;\n  aperture=5;\n}\n")
    d = lint(text, "VR410")
    assert where(d) == [("VR410", 5, 6), ("VR410", 8, 6)]
    assert [x.message for x in d] == [
        "'SettingsMotionBlur.on' is 1 while 'CameraPhysical' 'physCam' is present: the guide says the two conflict; "
        "use 'CameraPhysical.use_moblur' for motion blur",
        "'SettingsCameraDof.on' is 1 while 'CameraPhysical' 'physCam' is present: the guide says the two conflict; "
        "use 'CameraPhysical.use_dof' for depth of field"]
    assert all(x.fix is None for x in d)


def test_no_conflict() -> None:
    off = "SettingsMotionBlur {\n  on=0;\n}\nSettingsCameraDof {\n}\n"
    assert lint("CameraPhysical {\n}\n" + off, "VR410") == []
    on = "SettingsMotionBlur {\n  on=1;\n}\nSettingsCameraDof {\n  on=1;\n}\n"
    assert lint(on, "VR410") == []
    assert lint("CameraPhysical {\n  dont_affect_settings=1;\n}\n" + on, "VR410") == []
    assert where(lint("CameraPhysical {\n}\n" + on, "VR410")) == [("VR410", 4, 6), ("VR410", 7, 6)]
