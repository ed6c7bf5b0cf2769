"""schema.value: the stored value, else the schema default -- asked for explicitly, never behind
``Plugin.get`` (which is the stored value alone, like a dict)."""

from __future__ import annotations

import pytest

import vrtools
from vrtools import schema
from vrtools.schema import default_for, value

SCENE = "RenderView v {\n  orthographic=1;\n}\nFoo f {\n}\nBitmapBuffer b {\n  gamma=interpolate((0, 2.2), (5, 1));\n}\n"


def test_value_is_the_stored_value_else_the_schema_default() -> None:
    scene = vrtools.loads(SCENE)
    view = scene["v"]
    assert value(view, "orthographic") == 1                          # stored
    assert value(view, "fov") == pytest.approx(0.7853982)            # not stored: the schema's default
    assert value(view, "fov") == default_for("RenderView", "fov")
    assert value(view, "no_such_param") is None                      # neither known
    assert value(scene["f"], "anything") is None                     # unknown plugin type
    assert isinstance(value(scene["b"], "gamma"), vrtools.Interpolated)   # animated: as stored


def test_plugin_get_does_not_give_the_schema_default() -> None:
    scene = vrtools.loads(SCENE)
    view = scene["v"]
    assert default_for("RenderView", "fov") is not None
    assert view.get("fov") is None
    assert view.get("fov", 2.0) == 2.0
    assert view.get("orthographic") == 1
    with pytest.raises(KeyError):
        view["fov"]


def test_value_is_exported() -> None:
    assert schema.value is value and "value" in schema.__all__ and "default_for" in schema.__all__
