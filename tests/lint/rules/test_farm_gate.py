"""The farm-gate rules (VR312-VR317, VR412-VR414): each reports its mistake and stays silent on
the correct or harmless variants (including what V-Ray's exporters write by default)."""

from __future__ import annotations

import pytest

from ..helpers import fixed, lint, where

VIEW = "RenderView v {\n  fov=0.8;\n}\n"


def test_vr312_endless_progressive_sampling_and_rt_engine() -> None:
    endless = ("SettingsImageSampler s {\n  type=3;\n  progressive_maxSubdivs=0;\n  progressive_maxTime=0;\n"
               "  progressive_threshold=0;\n}\n")
    (d,) = lint(endless, "VR312")
    assert d.severity.value == "warning" and "never stops" in d.message
    assert lint(endless.replace("progressive_threshold=0", "progressive_threshold=0.005"), "VR312") == []
    assert lint(endless.replace("type=3", "type=1"), "VR312") == []         # not the progressive sampler
    rt = "SettingsRTEngine e {\n  max_sample_level=0;\n  max_render_time=0;\n  noise_threshold=0;\n}\n"
    (d,) = lint(rt, "VR312")
    assert d.severity.value == "info" and "RT engine" in d.message
    assert lint(rt.replace("noise_threshold=0", "noise_threshold=0.01"), "VR312") == []


def test_vr313_gi_prepass_only() -> None:
    text = "SettingsOptions o {\n  gi_dontRenderImage=1;\n}\n"
    assert where(lint(text, "VR313")) == [("VR313", 2, 22)]
    assert lint(text.replace("=1", "=0"), "VR313") == []
    assert fixed(text, "VR313", unsafe=True) == text.replace("=1", "=0")


@pytest.mark.parametrize("folder, problem", [
    ("C:/Users/me/renders/", "home folder"), ("C:/renders/", "Windows drive"), ("renders/", "relative"),
    ("/home/me/out/", "home folder"), ("~/out/", "home folder")])
def test_vr314_output_folders_a_farm_cannot_use(folder: str, problem: str) -> None:
    text = VIEW + f'SettingsOutput o {{\n  img_file="a.exr";\n  img_dir="{folder}";\n}}\n'
    (d,) = lint(text, "VR314")
    assert problem in d.message and d.loc.line == 6


def test_vr314_good_output_and_missing_file_name() -> None:
    good = VIEW + 'SettingsOutput o {\n  img_file="a.exr";\n  img_dir="/mnt/farm/shot/";\n}\n'
    assert lint(good, "VR314") == []
    assert lint(good.replace(VIEW, ""), "VR314") == []           # not a renderable scene
    (d,) = lint(VIEW + 'SettingsOutput o {\n  img_file="";\n}\n', "VR314")
    assert "saves no image" in d.message
    (d,) = lint(VIEW + 'SettingsOutput o {\n  img_file="D:\\\\out\\\\a.exr";\n}\n', "VR314")
    assert "Windows drive" in d.message                          # the folder part of img_file


def test_vr315_animation_range_and_frame_numbers() -> None:
    anim = 'SettingsOutput o {\n  anim_start=1;\n  anim_end=100;\n  img_file="shot.exr";\n  img_file_needFrameNumber=0;\n}\n'
    (d,) = lint(anim, "VR315")
    assert "overwrites" in d.message
    assert fixed(anim, "VR315", unsafe=True) == anim.replace("img_file_needFrameNumber=0", "img_file_needFrameNumber=1")
    assert lint(anim.replace("needFrameNumber=0", "needFrameNumber=1"), "VR315") == []
    assert lint(anim.replace("shot.exr", "shot.####.exr"), "VR315") == []
    assert lint(anim.replace("anim_end=100", "anim_end=1"), "VR315") == []     # one frame
    (d,) = lint(anim.replace("anim_start=1", "anim_start=200"), "VR315")
    assert "range is empty" in d.message


def test_vr316_light_texture_switched_off() -> None:
    text = ("TexBitmap hdri {\n}\nLightDome dome {\n  dome_tex=hdri;\n  use_dome_tex=0;\n}\n")
    (d,) = lint(text, "VR316")
    assert d.loc.line == 5 and "ignores the texture" in d.message
    assert fixed(text, "VR316", unsafe=True) == text.replace("use_dome_tex=0", "use_dome_tex=1")
    # exporters write a plain colour in the slot by default: no texture, nothing to report
    assert lint("LightRectangle l {\n  rect_tex=AColor(1, 1, 1, 1);\n  use_rect_tex=0;\n}\n", "VR316") == []


def test_vr317_progressive_sampler_recommendations() -> None:
    text = "SettingsImageSampler s {\n  type=3;\n  progressive_threshold=0.0001;\n  progressive_maxSubdivs=400;\n}\n"
    found = {(d.loc.line, d.severity.value) for d in lint(text, "VR317")}
    assert found == {(3, "warning"), (4, "info")}
    assert lint(text.replace("type=3", "type=1"), "VR317") == []
    good = "SettingsImageSampler s {\n  type=3;\n  progressive_threshold=0.005;\n  progressive_maxSubdivs=100;\n}\n"
    assert lint(good, "VR317") == []


PANO = ("SettingsCamera c {\n  type=9;\n  fov=-1;\n  height=180;\n}\nRenderView v {\n  fov=6.283185;\n}\n"
        "SettingsOutput o {\n  img_width=800;\n  img_height=600;\n}\n")


def test_vr412_panorama_aspect() -> None:
    (d,) = lint(PANO, "VR412")
    assert "expected an aspect of 2:1" in d.message
    assert lint(PANO.replace("img_height=600", "img_height=400"), "VR412") == []
    assert lint(PANO + "VRayStereoscopicSettings st {\n}\n", "VR412") != []
    side_by_side = PANO.replace("img_width=800", "img_width=1600").replace("img_height=600", "img_height=400")
    assert lint(side_by_side + "VRayStereoscopicSettings st {\n}\n", "VR412") == []


def test_vr413_stereo_focus_method() -> None:
    text = "VRayStereoscopicSettings st {\n  focus_method=0;\n}\n"
    (d,) = lint(text, "VR413")
    assert "recommends 2 for a normal camera" in d.message
    (d,) = lint(text + "SettingsCamera c {\n  type=9;\n}\n", "VR413")
    assert "recommends 1 for a panorama camera" in d.message
    assert lint(text.replace("focus_method=0", "focus_method=2"), "VR413") == []


def _view(up: tuple[float, float, float], back: tuple[float, float, float]) -> str:
    right = (up[1] * back[2] - up[2] * back[1], up[2] * back[0] - up[0] * back[2], up[0] * back[1] - up[1] * back[0])
    vec = lambda v: f"Vector({v[0]}, {v[1]}, {v[2]})"   # noqa: E731
    return f"RenderView v {{\n  transform=Transform(Matrix({vec(right)}, {vec(up)}, {vec(back)}), Vector(0, 0, 0));\n}}\n"


def test_vr414_camera_rolled_against_the_up_axis() -> None:
    z_up_camera = _view((0, 0, 1), (0, -1, 0))      # looks along +Y, up +Z
    y_up_camera = _view((0, 1, 0), (1, 0, 0))       # looks along -X, up +Y (a Y-up app's camera)
    assert lint(z_up_camera, "VR414") == []
    (d,) = lint(y_up_camera, "VR414")
    assert "rolled 90 degrees" in d.message and "no scene_upDir" in d.message
    assert lint(y_up_camera + "SettingsUnitsInfo u {\n  scene_upDir=Vector(0, 1, 0);\n}\n", "VR414") == []
    looking_down = _view((0, 1, 0), (0, 0, 1))      # straight down the Z axis: roll is free
    assert lint(looking_down, "VR414") == []
