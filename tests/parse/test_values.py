"""Decoded values of the constructs fixture: every value type, names, quotes, animation merging."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools import AColor, Color, Interpolated, OutputRef, PluginRef, String, Transform, Vector

from ..conftest import VALID


@pytest.fixture(scope="module")
def scene() -> vrtools.Scene:
    return vrtools.load(VALID / "constructs.vrscene")


def test_nameless_block_is_found_by_type(scene: vrtools.Scene) -> None:
    out = scene.of_type("SettingsOutput")[0]
    assert out.name is None
    assert scene["SettingsOutput"] is out
    assert out["img_width"] == 640 and isinstance(out["img_width"], int)
    assert out["frames"] == [1]


def test_negative_zero_and_three_digit_exponent(scene: vrtools.Scene) -> None:
    assert scene["SettingsOutput"]["film_offset_y"] == 0
    units = scene["vraySettingsUnitsInfo"]
    assert units["photometric_scale"] == pytest.approx(1.01351e-6)
    assert units["meters_scale"] == pytest.approx(0.01)
    assert units["scene_upDir"] == Vector(0, 1, 0)


def test_names_with_namespace_pipe_and_at(scene: vrtools.Scene) -> None:
    view = scene["ns:camera|cameraShape1@renderView"]
    assert view.type == "RenderView"
    t = view["transform"]
    assert isinstance(t, Transform)
    np.testing.assert_array_equal(t.offset, [0, 1.5, 10.25])
    assert t.offset.dtype == np.float64
    assert view["fov"] == pytest.approx(0.785398)


def test_colors_alpha_last_and_output_refs(scene: vrtools.Scene) -> None:
    tex = scene["checker@tex"]
    assert tex["white_color"] == AColor(1, 0.5, 0.25, 1)
    assert tex["white_color"].a == 1.0 and tex["white_color"].b == 0.25
    assert tex["black_color"] == Color(0.1, 0.2, 0.3)
    brdf = scene["lambert1@brdf"]
    assert brdf["diffuse"] == OutputRef("checker@tex", "color")
    assert brdf["bump_tex_float"] == OutputRef("checker@tex", "out_intensity")


def test_strings_keep_quote_style(scene: vrtools.Scene) -> None:
    brdf = scene["lambert1@brdf"]
    state = brdf["vfb_state"]
    assert isinstance(state, String) and state.quote == "'"
    assert state.startswith('{"Version":1')
    assert brdf["comment"] == "double quoted" and brdf["comment"].quote == '"'
    assert scene["plane@node"]["user_attributes"] == ["a=1", "b=2"]
    assert [s.quote for s in scene["plane@node"]["user_attributes"]] == ['"', "'"]


def test_text_lists_become_arrays(scene: vrtools.Scene) -> None:
    mesh = scene["plane@mesh"]
    v = mesh["vertices"]
    assert v.dtype == np.float32 and v.shape == (4, 3)
    np.testing.assert_array_equal(v[2], [1, 0, 1])
    f = mesh["faces"]
    assert f.dtype == np.int32 and f.tolist() == [0, 1, 2, 0, 2, 3]
    assert mesh["normals"].shape == (4, 3)  # the list with a comment inside
    assert mesh["faceNormals"].tolist() == [0, 1, 2, 0, 2, 3]
    assert mesh["map_channels"] == []
    np.testing.assert_allclose(mesh["face_mtlIDs"], [0, 5, 0.001], rtol=1e-7)
    assert mesh.count("vertices") == 4 and mesh.count("faces") == 6


def test_plugin_lists_are_references(scene: vrtools.Scene) -> None:
    assert scene["plane@node"]["lights"] == [PluginRef("light@omni"), PluginRef("light@rect")]


def test_repeated_blocks_merge_keyframes_in_order(scene: vrtools.Scene) -> None:
    omni = scene["light@omni"]
    assert len(omni.blocks) == 3
    intensity = omni["intensity"]
    assert isinstance(intensity, Interpolated)
    assert intensity.keys == ((1, 30), (2, 45), (3, 60))
    assert intensity.at(2.5) == 45
    assert omni["decay"] == 1  # a later plain value overrides
    assert omni["color"].times == [1, 10]
    assert isinstance(omni["transform"].first(), Transform)


def test_several_params_on_one_line(scene: vrtools.Scene) -> None:
    rect = scene["light@rect"]
    assert (rect["u_size"], rect["v_size"], rect["intensity"]) == (1, 0.5, 10)


def test_unknown_block_types_are_kept(scene: vrtools.Scene) -> None:
    assert scene["Material"].type == "Asset"


def test_plugin_knows_its_position(scene: vrtools.Scene) -> None:
    loc = scene["light@rect"].loc
    assert loc.path.endswith("constructs.vrscene")
    assert (loc.line, loc.col) == (83, 1)
    assert scene["light@rect"].param_loc("v_size").col == 13
    assert [p.label for p in scene.plugins][:2] == ["SettingsOutput", "vraySettingsUnitsInfo"]


def test_animated_or_plain_values_read_one_way() -> None:
    """first_key / key_at / keyframes / key_values / key_times: the same call whether a value is an
    ``interpolate`` or not; key_at is stepped (the last key at or before the time)."""
    from vrtools.parse.values import first_key, key_at, key_times, key_values, keyframes
    anim = Interpolated(((2, "b"), (1, "a"), (5, "c")))    # file order is not time order
    assert anim.values == ["b", "a", "c"]
    assert first_key(anim) == "b" and first_key(7) == 7
    assert [key_at(anim, t) for t in (None, 0, 1, 1.5, 2, 4.9, 5, 9)] == ["b", "b", "a", "a", "b", "b", "c", "c"]
    assert key_at(7, 3.0) == 7
    assert keyframes(anim) == [(2.0, "b"), (1.0, "a"), (5.0, "c")] and keyframes(7) == [(None, 7)]
    assert all(isinstance(t, float) for t, _ in keyframes(anim))
    assert key_values(anim) == ["b", "a", "c"] and key_values(7) == [7]
    assert key_times([anim, 7, Interpolated(((3, 0), (5, 1)))]) == [1.0, 2.0, 3.0, 5.0]
    assert key_times([7, None]) == []
