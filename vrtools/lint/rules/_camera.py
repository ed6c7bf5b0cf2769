"""Shared by the camera and stereo rules (VR401-VR411): which cameras render, numbers out of
(possibly animated: ``vrtools.parse.values``) values, the stereo set-up and the image size. Nothing
here decodes a payload."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...parse.scene import Plugin
from ...parse.values import first_key
from ..context import LintContext

TWO_PI = 2.0 * math.pi
#: Tolerance on angles in radians (exporters write 2*pi as 6.28319 or 6.283185).
ANGLE_TOL = 1e-4
#: SettingsCamera types that project like a pinhole: their horizontal fov is below pi.
PERSPECTIVE_TYPES = (0, 8)
SPHERICAL_PANORAMA = 9
CUBE_6X1 = 10


def number(value: Any) -> float | None:
    """A plain number as a float (bools and NumPy scalars too); None for anything else."""
    if isinstance(value, (bool, int, float, np.integer, np.floating, np.bool_)):
        x = float(value)
        return x if math.isfinite(x) else None
    return None


def at_time(t: float | None) -> str:
    """' at time 3' for a key of an animated value, '' for a plain value."""
    return "" if t is None else f" at time {fmt(t)}"


def fmt(x: float) -> str:
    """A number for a message: up to 6 significant digits, integers without '.0'."""
    return f"{float(x):.6g}"


def flag(ctx: LintContext, plugin: Plugin, param: str) -> int:
    """An integer switch (BOOL/ENUM) as the file (or else the schema) says; 0 when unreadable."""
    x = number(first_key(ctx.value(plugin, param)))
    return int(x) if x is not None else 0


def affects_settings(ctx: LintContext, plugin: Plugin) -> bool:
    """False for the extra cameras exported with ``dont_affect_settings=1`` (guide 6.11)."""
    return number(first_key(ctx.stored(plugin, "dont_affect_settings", 0))) != 1


def render_views(ctx: LintContext) -> list[Plugin]:
    """The RenderView plugins that are render cameras (not ``dont_affect_settings=1``)."""
    return [p for p in ctx.plugins("RenderView") if affects_settings(ctx, p)]


def main_view(ctx: LintContext) -> Plugin | None:
    views = render_views(ctx)
    return views[0] if views else None


def main_settings_camera(ctx: LintContext) -> Plugin | None:
    """The SettingsCamera that drives the render (the first without ``dont_affect_settings=1``)."""
    cams = [p for p in ctx.plugins("SettingsCamera") if affects_settings(ctx, p)]
    return cams[0] if cams else None


def camera_type(ctx: LintContext) -> int:
    """The render's SettingsCamera type (0, standard, without a SettingsCamera)."""
    cam = main_settings_camera(ctx)
    return flag(ctx, cam, "type") if cam is not None else 0


def physical_cameras(ctx: LintContext) -> list[Plugin]:
    return [p for p in ctx.plugins("CameraPhysical") if affects_settings(ctx, p)]


@dataclass(frozen=True)
class Stereo:
    """How the scene renders stereo: the plugin that turns it on and the output layout."""

    plugin: Plugin
    param: str              # the switch that turns stereo on (for messages)
    top_bottom: bool
    both_views: bool        # False when only the left or the right eye is rendered
    adjusts_resolution: bool


def stereo(ctx: LintContext) -> Stereo | None:
    """VRayStereoscopicSettings (CPU, guide 6.9) if present, else a render RenderView with
    ``stereo_on`` (GPU); None for a mono render."""
    settings = ctx.first("VRayStereoscopicSettings")
    if settings is not None:
        return Stereo(settings, "", flag(ctx, settings, "output_layout") == 1,
                      flag(ctx, settings, "view") == 0, flag(ctx, settings, "adjust_resolution") == 1)
    for view in render_views(ctx):
        on = flag(ctx, view, "stereo_on")
        if on != 0:
            return Stereo(view, "stereo_on", on == 2, flag(ctx, view, "stereo_view") == 0, False)
    return None


def image_size(ctx: LintContext) -> tuple[Plugin, int, int] | None:
    """SettingsOutput and its img_width/img_height, when they define the image's aspect: None
    without SettingsOutput, with non-square pixels or a camera that overrides the resolution."""
    out = ctx.first("SettingsOutput")
    if out is None:
        return None
    w, h = number(first_key(ctx.value(out, "img_width"))), number(first_key(ctx.value(out, "img_height")))
    aspect = number(first_key(ctx.value(out, "img_pixelAspect")))
    if w is None or h is None or w <= 0 or h <= 0 or aspect is None or abs(aspect - 1.0) > 1e-6:
        return None
    cam = main_settings_camera(ctx)
    if cam is not None and flag(ctx, cam, "override_resolution") != 0:
        return None
    return out, int(w), int(h)


def fov_of(ctx: LintContext, cam: Plugin) -> float | None:
    """The horizontal fov a SettingsCamera renders with (RenderView's when it says -1)."""
    fov = number(first_key(ctx.value(cam, "fov")))
    if fov is not None and abs(fov + 1.0) < 1e-6:
        view = main_view(ctx)
        fov = number(first_key(ctx.value(view, "fov"))) if view is not None else None
    return fov


def is_full_panorama(ctx: LintContext, cam: Plugin) -> bool:
    """A spherical panorama of the whole sphere: fov 2*pi by height 180 degrees (a 2:1 image)."""
    fov = fov_of(ctx, cam)
    height = number(first_key(ctx.value(cam, "height")))
    return (fov is not None and abs(fov - TWO_PI) <= ANGLE_TOL
            and height is not None and abs(height - 180.0) <= 1e-3)


def mono_aspect(ctx: LintContext) -> tuple[int, str] | None:
    """The width:height ratio a mono render must have, where the camera type fixes it: 2 for a
    full spherical panorama, 6 for a 6x1 cube; None otherwise."""
    cam = main_settings_camera(ctx)
    if cam is None:
        return None
    kind = flag(ctx, cam, "type")
    if kind == SPHERICAL_PANORAMA and is_full_panorama(ctx, cam):
        return 2, "spherical panorama"
    if kind == CUBE_6X1:
        return 6, "cubic 6x1 panorama"
    return None


def ratio_text(w: int, h: int) -> str:
    g = math.gcd(w, h)
    return f"{w // g}:{h // g}"


def same_ratio(w: int, h: int, num: int, den: int) -> bool:
    """w:h is num:den to within one pixel of width."""
    return abs(w * den - h * num) <= den


def where(plugin: Plugin, relative_to: Plugin) -> str:
    """'line 12' (same file as ``relative_to``) or 'path:12:1' for a plugin's first block."""
    loc = plugin.loc
    if plugin.path == relative_to.path:
        return f"line {loc.line}"
    return str(loc)
