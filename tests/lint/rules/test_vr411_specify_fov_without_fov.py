"""VR411 specify-fov-without-fov."""

from __future__ import annotations

from ..helpers import lint, where


def test_specify_fov_without_fov() -> None:
    text = "RenderView cam {\n  fov=0.6;\n}\nCameraPhysical {\n  specify_fov=1;\n  focal_length=40;\n}\n"
    d = lint(text, "VR411")
    assert where(d) == [("VR411", 5, 15)]
    assert d[0].message == ("'CameraPhysical.specify_fov' is 1 but 'fov' is not set: V-Ray uses the default fov "
                            "(1.5708, 90 degrees) instead of the 'RenderView' fov 0.6; set 'fov' or 'specify_fov=0'")
    assert d[0].fix is None
    alone = lint("CameraPhysical {\n  specify_fov=1;\n}\n", "VR411")
    assert [x.message for x in alone] == ["'CameraPhysical.specify_fov' is 1 but 'fov' is not set: V-Ray uses the "
                                          "default fov (1.5708, 90 degrees); set 'fov' or 'specify_fov=0'"]


def test_fov_set_or_not_specified() -> None:
    assert lint("CameraPhysical {\n  specify_fov=1;\n  fov=0.6;\n}\n", "VR411") == []
    assert lint("CameraPhysical {\n  specify_fov=1;\n  fov=interpolate((0, 0.6), (1, 0.7));\n}\n", "VR411") == []
    assert lint("CameraPhysical {\n  specify_fov=0;\n}\n", "VR411") == []
    assert lint("CameraPhysical {\n}\n", "VR411") == []
