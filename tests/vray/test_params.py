"""vrtools.vray.params: one typed view of a plugin -- stored value, else the schema default, else the
caller's fallback; animated values at the view's time; a bad value reported once as a Diagnostic at
its place in the file and replaced by the fallback, never raised."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools.diagnostics import Diagnostic, Severity
from vrtools.schema import default_for
from vrtools.schema.checker import Code
from vrtools.vray.params import PluginView

CODE = Code("VRT01", "test-bad-value", Severity.WARNING)

SCENE = """\
RenderView cam {
  fov=interpolate((0, 0.5), (10, 0.9));
  orthographic=1;
  transform=Transform(Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)), Vector(1, 2, 3));
}
LightOmni lamp {
  intensity=tex;
  color=Color(1, 0.5, 0.25);
  decay=1e999;
  shadowRadius="wide";
  units=2.7;
}
SettingsOutput out {
  img_width=1e999;
  img_height=5e9;
  img_file="a.png";
}
TexChecker tex {
  white_color=AColor(1, 1, 1, 1);
}
MtlMulti mm {
  mtls_list=List(a, b);
  ids_list=ListInt(1, 2);
}
Node n {
  geometry=tex::out_color;
  material=missing;
  transform=1;
}
"""


class Collect:
    def __init__(self) -> None:
        self.got: list[Diagnostic] = []

    def report(self, diagnostic: Diagnostic) -> None:
        self.got.append(diagnostic)


@pytest.fixture()
def scene() -> vrtools.Scene:
    return vrtools.loads(SCENE, path="s.vrscene")


def view(scene: vrtools.Scene, name: str, time: float | None = None) -> tuple[PluginView, Collect]:
    c = Collect()
    return PluginView(scene[name], time, c, CODE), c


def test_stored_value_then_schema_default_then_fallback(scene) -> None:
    v, c = view(scene, "cam")
    assert v.flag("orthographic", 0) is True
    default = default_for("RenderView", "orthographicWidth")
    assert default is not None and "orthographicWidth" not in v
    assert v.number("orthographicWidth", -5.0) == float(default)       # the schema's, asked for explicitly
    assert v.number("no_such_param", 2.5) == 2.5                        # neither: the fallback
    assert v.stored("orthographicWidth") is None and v.value("orthographicWidth") == default
    np.testing.assert_array_equal(v.transform()[:3, 3], [1, 2, 3])
    assert v.pointer("fov") == "RenderView@cam/fov" and v.loc("fov").line == 2
    assert c.got == []


def test_animated_values_at_the_view_time(scene) -> None:
    v, _ = view(scene, "cam")
    assert v.number("fov", 0) == 0.5                  # no time: the first key
    assert v.at(10).number("fov", 0) == 0.9
    assert v.at(3).number("fov", 0) == 0.5            # the key in force at t=3


def test_bad_values_fall_back_and_are_reported_where_they_are(scene) -> None:
    v, c = view(scene, "lamp")
    assert v.number("intensity", 1.0) == 1.0                       # a texture where a number is needed
    assert v.number("decay", 2.0) == 2.0                           # 1e999 reads as inf: not finite
    assert v.number("shadowRadius", 0.0) == 0.0                    # the wrong kind
    assert v.integer("units", 0) == 2                              # a float is truncated, as V-Ray reads it
    np.testing.assert_array_equal(v.color("color"), [1, 0.5, 0.25])
    assert [d.message for d in c.got] == [
        "LightOmni lamp: 'intensity' is a texture (tex); using 1.0",
        "LightOmni lamp: 'decay' = inf is not finite; using 2.0",
        "LightOmni lamp: 'shadowRadius' = String('wide', quote='\"') is not a number; using 0.0"]
    assert [(d.code, d.name, d.severity, d.pointer, d.loc.line) for d in c.got] == [
        ("VRT01", "test-bad-value", Severity.WARNING, "LightOmni@lamp/intensity", 7),
        ("VRT01", "test-bad-value", Severity.WARNING, "LightOmni@lamp/decay", 9),
        ("VRT01", "test-bad-value", Severity.WARNING, "LightOmni@lamp/shadowRadius", 10)]
    assert c.got[0].loc.path == "s.vrscene"


def test_integers_out_of_range_and_infinite_do_not_raise(scene) -> None:
    v, c = view(scene, "out")
    assert v.integer("img_width", 640) == 640                      # int(inf) would raise OverflowError
    assert v.integer("img_height", 480) == 480                     # more than 32 bits
    assert v.flag("img_width", 0) is False
    assert v.string("img_file") == "a.png"
    assert [d.message for d in c.got][:2] == [
        "SettingsOutput out: 'img_width' = inf is not finite; using 640",
        "SettingsOutput out: 'img_height' = 5000000000.0 is out of range for an integer; using 480"]


def test_references_and_kinds(scene) -> None:
    v, c = view(scene, "n")
    assert v.ref("geometry") == vrtools.OutputRef("tex", "out_color")
    assert v.follow("geometry") is scene["tex"]                    # the plugin behind an output reference
    assert v.follow("material") is None and v.ref("material") == vrtools.PluginRef("missing")
    np.testing.assert_array_equal(v.transform(), np.eye(4))        # 1 is not a transform
    assert v.texture("transform") is None
    assert [d.message for d in c.got] == ["Node n: 'transform' = 1 is not a transform; using the identity"]
    lamp, c = view(scene, "lamp")
    np.testing.assert_array_equal(lamp.color("intensity", (0, 0, 0)), [0, 0, 0])
    assert c.got[0].message == ("LightOmni lamp: 'intensity' is a texture (tex); textures are not rendered, "
                                "using the constant (0.0, 0.0, 0.0)")


def test_lists(scene) -> None:
    v, c = view(scene, "mm")
    assert v.elements("mtls_list") == [vrtools.PluginRef("a"), vrtools.PluginRef("b")]
    assert [int(i) for i in v.elements("ids_list")] == [1, 2]
    assert v.elements("no_such_list") == [] and c.got == []


def test_typed_reads_follow_the_schema(scene) -> None:
    v, _ = view(scene, "cam")
    assert v.param_type("fov") == "FLOAT" and v.typed("fov") == 0.5
    assert v.typed("orthographic") == 1 and isinstance(v.typed("orthographic"), int)
    assert v.typed("transform").shape == (4, 4)
    out, _ = view(scene, "out")
    assert out.typed("img_file") == "a.png"


def test_a_view_without_a_collector_is_silent(scene) -> None:
    v = PluginView(scene["lamp"])
    assert v.number("intensity", 3.0) == 3.0 and v.number("decay", 2.0) == 2.0
    with pytest.raises(TypeError):
        PluginView(scene["lamp"], None, Collect())                 # a reporting view needs its code


def test_a_scene_built_in_memory_has_pointers_but_no_places() -> None:
    s = vrtools.loads("")
    s.add("LightOmni", "l", {"intensity": vrtools.PluginRef("t")})
    v, c = view(s, "l")
    assert v.number("intensity", 1.0) == 1.0
    assert c.got[0].pointer == "LightOmni@l/intensity" and c.got[0].loc is None
