"""VR407 camera-transform."""

from __future__ import annotations

from ..helpers import lint, where


def view(matrix: str, offset: str = "Vector(0, 0, 10)") -> str:
    return f"RenderView cam {{\n  fov=0.8;\n  transform=Transform(Matrix({matrix}), {offset});\n}}\n"


def message(d: list) -> list[str]:
    return [x.message for x in d]


def test_scaled_camera() -> None:
    d = lint(view("Vector(2, 0, 0), Vector(0, 2, 0), Vector(0, 0, 2)"), "VR407")
    assert where(d) == [("VR407", 3, 13)]
    assert message(d) == ["'RenderView.transform' of 'cam' is not a rotation: column 1 has length 2 "
                          "(a scale; expected 1)"]
    assert d[0].fix is None
    d = lint(view("Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1.01)"), "VR407")
    assert message(d) == ["'RenderView.transform' of 'cam' is not a rotation: column 3 has length 1.01 "
                          "(a scale; expected 1)"]


def test_sheared_camera() -> None:
    d = lint(view("Vector(1, 0, 0), Vector(0.6, 0.8, 0), Vector(0, 0, 1)"), "VR407")
    assert message(d) == ["'RenderView.transform' of 'cam' is not a rotation: columns 1 and 2 are not at right "
                          "angles (a shear; dot product 0.6)"]


def test_mirrored_camera() -> None:
    d = lint(view("Vector(-1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)"), "VR407")
    assert where(d) == [("VR407", 3, 13)]
    assert message(d) == ["'RenderView.transform' of 'cam' is not a rotation: it mirrors the image "
                          "(determinant -1)"]


def test_every_key_of_an_animated_transform() -> None:
    ok = "Transform(Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)), Vector(0, 0, 0))"
    bad = "Transform(Matrix(Vector(1, 0, 0), Vector(0, 3, 0), Vector(0, 0, 1)), Vector(0, 0, 0))"
    text = f"RenderView cam {{\n  transform=interpolate((0, {ok}), (5, {bad}));\n}}\n"
    d = lint(text, "VR407")
    assert where(d) == [("VR407", 2, 13)]
    assert message(d) == ["'RenderView.transform' of 'cam' is not a rotation at time 5: column 2 has length 3 "
                          "(a scale; expected 1)"]
    assert lint(f"RenderView cam {{\n  transform=interpolate((0, {ok}), (5, {ok}));\n}}\n", "VR407") == []


def test_rotations_pass() -> None:
    assert lint(view("Vector(0, 0, -1), Vector(0, 1, 0), Vector(1, 0, 0)"), "VR407") == []        # 90 deg about Y
    assert lint(view("Vector(1.0005, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)"), "VR407") == []    # within 1e-3
    assert lint(view("Vector(1, 0, 0), Vector(0.0009, 1, 0), Vector(0, 0, 1)"), "VR407") == []
    assert lint("RenderView cam {\n  fov=0.8;\n}\n", "VR407") == []                               # the default
    # the camera of a real Maya export (TransformHex)
    hexed = ("RenderView cam {\n  transform=TransformHex(\"5C607FBF000000007BDC8E3D7BDC8EBD000080255C607FBF000000A3"
             "000080BF0000000000000000980D192C287B3CC029A8F28770296C40571BADB456FF6EC0\");\n}\n")
    assert lint(hexed, "VR407") == []
