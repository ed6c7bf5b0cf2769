"""Reading plugin parameters for rendering: first animation key, numbers and colours with fallbacks,
and the de-duplicated warnings that name what the renderer does instead."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..parse import AColor, Color, OutputRef, PluginRef, Transform, TypedList
from ..parse.values import first_key

GREY = np.array([0.5, 0.5, 0.5])


class Warnings:
    """Ordered, de-duplicated warnings naming the plugin and what the renderer does instead."""

    def __init__(self) -> None:
        self.items: list[str] = []

    def add(self, msg: str) -> None:
        if msg not in self.items:
            self.items.append(msg)



def value(plugin: Any, name: str) -> Any:
    """A parameter as the renderer reads it: the first key of an animated value, a ``TypedList``
    unwrapped to its items."""
    val = first_key(plugin.get(name))
    if isinstance(val, TypedList):  # scenes built in memory keep the writer's wrapper
        val = val.items
    return val


def number(plugin: Any, name: str, w: Warnings, fallback: float) -> float:
    val = value(plugin, name)
    if isinstance(val, (PluginRef, OutputRef)):
        w.add(f"{plugin.type} {plugin.name}: '{name}' is a texture ({val}); using {fallback}")
        return fallback
    if val is None:
        return fallback
    try:
        return float(val)
    except (TypeError, ValueError):
        w.add(f"{plugin.type} {plugin.name}: '{name}' = {val!r} is not a number; using {fallback}")
        return fallback


def color(plugin: Any, name: str, w: Warnings, fallback: Any = GREY) -> np.ndarray:
    val = value(plugin, name)
    if isinstance(val, (Color, AColor)):
        return np.asarray(val.array, dtype=np.float64)[:3]
    if isinstance(val, (int, float)):
        return np.full(3, float(val))
    fb = np.asarray(fallback, dtype=np.float64)
    if isinstance(val, (PluginRef, OutputRef)):
        w.add(f"{plugin.type} {plugin.name}: '{name}' is a texture ({val}); textures are not rendered, "
              f"using the constant {tuple(round(float(x), 3) for x in fb)}")
    elif val is not None:
        w.add(f"{plugin.type} {plugin.name}: '{name}' = {val!r} not understood; using {tuple(fb)}")
    return fb


def transform(plugin: Any, name: str = "transform") -> np.ndarray:
    t = value(plugin, name)
    if isinstance(t, Transform):
        return t.to_4x4()
    return np.eye(4)


def referenced(scene: Any, v: Any) -> Any:
    """The plugin a value refers to (PluginRef, OutputRef or a plain name), or None."""
    if isinstance(v, OutputRef):
        v = v.plugin
    elif isinstance(v, PluginRef):
        v = v.name
    if isinstance(v, str) and v and v in scene:
        return scene[v]
    return None
