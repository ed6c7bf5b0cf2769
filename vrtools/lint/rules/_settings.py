"""Shared by the render-settings (VR3xx) and materials/lights (VR6xx) rules: reading scalar,
color and vector values that may be animated, formatting them for messages, and where to report
a settings plugin the scene leaves out."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...diagnostics import SourceLoc
from ...parse.scene import Plugin
from ...parse.values import AColor, Color, Interpolated, OutputRef, PluginRef, Vector, first_key, key_values
from ...parse.writer import format_value
from ...schema import overlay
from ...schema import value as schema_value
from ..context import LintContext


def number(value: Any) -> float | None:
    """A plain int/float (bools count as ints), else None (references, strings, tuples)."""
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    return None


def numbers(value: Any) -> list[float]:
    """The numeric keys of a (possibly animated) value; non-numeric keys are left out."""
    return [n for n in (number(v) for v in key_values(value)) if n is not None]


def is_ref(value: Any) -> bool:
    """A reference to another plugin (a texture, ...), possibly animated."""
    return any(isinstance(v, (PluginRef, OutputRef)) for v in key_values(value))


def rgb(value: Any) -> tuple[float, float, float] | None:
    """The RGB of a literal Color/AColor (alpha ignored), else None."""
    if isinstance(value, (Color, AColor)):
        a = value.array
        return float(a[0]), float(a[1]), float(a[2])
    return None


def vector(value: Any) -> tuple[float, float, float] | None:
    if isinstance(value, Vector):
        a = value.array
        return float(a[0]), float(a[1]), float(a[2])
    return None


def show(value: Any) -> str:
    """A value as the file would write it (animated values as ``interpolate(...)``)."""
    if isinstance(value, Interpolated):
        return "interpolate(" + ", ".join(f"({t:g}, {format_value(v)})" for t, v in value.keys) + ")"
    return format_value(value)


def shown(plugin: Plugin, param: str) -> str:
    """How a message states a parameter's value: ``is 0`` or ``is not set (default 0)``."""
    if param in plugin:
        return f"is {show(plugin[param])}"
    return f"is not set (default {show(schema_value(plugin, param))})"


def recommendation(plugin_type: str, param: str) -> overlay.Recommendation:
    """The guide's recommended value for a parameter (from the schema overlay)."""
    for r in overlay.RECOMMENDED:
        if r.plugin == plugin_type and r.param == param:
            return r
    raise KeyError(f"no recommendation for {plugin_type}.{param}")


def bad_values(plugin_type: str, param: str) -> dict[int, str]:
    """Values the overlay calls deprecated or not recommended: value -> reason."""
    return {b.value: b.reason for b in overlay.DEPRECATED_VALUES if b.plugin == plugin_type and b.param == param}


def anchor(ctx: LintContext) -> SourceLoc | None:
    """Where to report a settings plugin the scene leaves out (so its defaults apply): the first
    RenderView's header. A file without a RenderView is not a renderable scene on its own (guide 2.:
    a scene always has exactly one), e.g. a materials library or an include, so nothing is
    reported for it (None)."""
    views = ctx.plugins("RenderView")
    return views[0].loc if views else None


def settings(ctx: LintContext, plugin_type: str) -> tuple[list[Plugin], SourceLoc | None]:
    """The instances of a settings plugin, and if there are none, where to report its absence."""
    found = ctx.plugins(plugin_type)
    return found, (None if found else anchor(ctx))


def scene_up(ctx: LintContext) -> tuple[tuple[float, float, float] | None, Plugin | None]:
    """``SettingsUnitsInfo.scene_upDir`` (the schema default +Z when absent) and the plugin."""
    units = ctx.first("SettingsUnitsInfo")
    raw = ctx.value(units, "scene_upDir") if units is not None else None
    if raw is None:
        spec = ctx.spec("SettingsUnitsInfo")
        raw = spec.params["scene_upDir"].default if spec is not None else Vector(0, 0, 1)
    return vector(first_key(raw)), units


def what(plugin: Plugin) -> str:
    """A plugin as messages name it: ``'MtlDiffuse' plugin 'm'`` (or ``'Type' plugin`` if unnamed)."""
    if plugin.name is None or plugin.name == plugin.type:
        return f"'{plugin.type}' plugin"
    return f"'{plugin.type}' plugin '{plugin.name}'"
