"""VR412 panorama-aspect: a spherical panorama rendered at the wrong image aspect.

For ``SettingsCamera.type=9`` finds a ``SettingsOutput`` image whose width:height is not the
horizontal field of view over the vertical one (``fov`` in radians, from ``RenderView`` when
``SettingsCamera.fov`` is -1; ``height`` in degrees): 2:1 for a full 360x180 panorama, twice that
for a side-by-side stereo render (``VRayStereoscopicSettings``). More than 1% off is reported.

Why: The guide (6.9) sets the panorama's horizontal and vertical fields of view; an image of
another aspect stretches every pixel (a 360x180 panorama at 4:3 is squeezed sideways), and the
result cannot be mapped back onto a sphere.

Example: ``SettingsCamera { type=9; height=180; }``, ``RenderView { fov=6.283185; }``,
``SettingsOutput { img_width=800; img_height=600; }``.
Fix: render at the aspect given (set where the scene is made, guide 6.1); no automatic fix.
"""

from __future__ import annotations

import math
from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

TOLERANCE = 0.01


@rule("VR412", "panorama-aspect", Severity.WARNING, "a spherical panorama at the wrong image aspect")
def check(ctx: LintContext) -> Iterator[Finding]:
    cams = [c for c in ctx.plugins("SettingsCamera") if number(ctx.value(c, "type")) == 9
            and number(ctx.value(c, "dont_affect_settings")) != 1]
    outputs = ctx.plugins("SettingsOutput")
    if not cams or not outputs:
        return
    cam, out = cams[0], outputs[0]
    fov = number(ctx.value(cam, "fov"))
    if fov is None or fov < 0:
        views = ctx.plugins("RenderView")
        fov = number(ctx.value(views[0], "fov")) if views else None
    height = number(ctx.value(cam, "height"))
    width_px, height_px = number(ctx.value(out, "img_width")), number(ctx.value(out, "img_height"))
    if not fov or not height or not width_px or not height_px or fov <= 0 or height <= 0:
        return
    expected = math.degrees(fov) / height
    stereo = bool(ctx.plugins("VRayStereoscopicSettings"))
    if stereo:
        expected *= 2
    actual = width_px / height_px
    if abs(actual / expected - 1) > TOLERANCE:
        what = f"{math.degrees(fov):.0f}x{height:g} degree{' stereo' if stereo else ''} panorama"
        yield ctx.finding(f"the {what} is rendered at {width_px:g}x{height_px:g} ({actual:.3g}:1): expected an "
                          f"aspect of {expected:.3g}:1, or every pixel is stretched", out,
                          "img_width" if ctx.is_set(out, "img_width") else None)
