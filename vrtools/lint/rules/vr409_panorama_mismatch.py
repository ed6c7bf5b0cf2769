"""VR409 panorama-mismatch: a panorama camera whose other settings do not match.

For ``SettingsCamera`` type 9 (spherical panorama) finds: a render ``RenderView`` whose ``fov``
is not 2*pi; a ``SettingsCamera.fov`` that is neither 2*pi nor -1 (-1 takes RenderView's); a
``CameraPhysical`` with ``specify_fov=1`` whose ``fov`` is not 2*pi; and a ``SettingsCamera.height``
(the vertical field of view, in degrees) that is not 180. For type 10 (cubic 6x1) of a mono
render finds a ``SettingsOutput`` image that is not 6:1 (the 12:1 of a stereo cube is VR402's).
One finding per mismatch; animated values are checked at every key.

Why: The guide (6.9) lists what a panorama needs: "Set the field of view to 360 degrees or
rather 2*pi ... with the ``RenderView`` plugin and with ``SettingsCamera`` - both have an ``fov``
parameter. Also if you're using ``CameraPhysical`` with ``specify_fov=1``, set ``fov`` there too",
"Set the vertical field of view to 180 degrees ... through the ``height`` parameter of
``SettingsCamera``", and a 6:1 resolution for a cubic panorama. A mismatch renders a partial or
stretched panorama.

Example: ``SettingsCamera { type=9; height=400; }`` with ``RenderView cam { fov=0.785; }``.
Fix: the unsafe fixes set each ``fov`` to 2*pi and ``height`` to 180 (plain values only). The
image size has no fix: set it where the scene is made (guide 6.1).
"""

from __future__ import annotations

import math
from typing import Iterator

from ...diagnostics import Severity
from ...parse.scene import Plugin
from ...parse.values import Interpolated, keyframes
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import (ANGLE_TOL, CUBE_6X1, SPHERICAL_PANORAMA, TWO_PI, at_time, flag, fmt, image_size,
                      main_settings_camera, number, physical_cameras, ratio_text, render_views, same_ratio,
                      stereo)


def _mismatch(ctx: LintContext, plugin: Plugin, param: str, want: float, tol: float,
              allow_minus_one: bool = False) -> tuple[float, float | None] | None:
    """(value, time) of the first key of ``param`` that is not ``want``, or None."""
    for t, v in keyframes(ctx.value(plugin, param)):
        x = number(v)
        if x is None or (allow_minus_one and abs(x + 1.0) < 1e-6):
            continue
        if abs(x - want) > tol:
            return x, t
    return None


def _fix(ctx: LintContext, plugin: Plugin, param: str, value: float):
    if isinstance(ctx.stored(plugin, param), Interpolated):
        return None
    return ctx.set_fix(plugin, param, value, safe=False)


@rule("VR409", "panorama-mismatch", Severity.ERROR,
      "a panorama camera whose fov, height or image aspect does not match", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    cam = main_settings_camera(ctx)
    if cam is None:
        return
    kind = flag(ctx, cam, "type")
    if kind == SPHERICAL_PANORAMA:
        need = "a spherical panorama ('SettingsCamera.type'=9) needs"
        checks = [(v, "fov", False, "'RenderView.fov'") for v in render_views(ctx)
                  if flag(ctx, v, "orthographic") == 0]
        checks.append((cam, "fov", True, "'SettingsCamera.fov'"))
        checks += [(p, "fov", False, "'CameraPhysical.fov' (with 'specify_fov'=1)") for p in physical_cameras(ctx)
                   if flag(ctx, p, "specify_fov") != 0]
        for plugin, param, minus_one, label in checks:
            bad = _mismatch(ctx, plugin, param, TWO_PI, ANGLE_TOL, minus_one)
            if bad is not None:
                x, t = bad
                also = " (or -1 to take the RenderView's)" if minus_one else ""
                deg = f" ({fmt(math.degrees(x))} degrees)" if 0 < x <= TWO_PI + ANGLE_TOL else ""
                yield ctx.finding(f"{label} is {fmt(x)}{deg}{at_time(t)}: {need} 2*pi (360 degrees){also}",
                                  plugin, param, fix=_fix(ctx, plugin, param, TWO_PI))
        bad = _mismatch(ctx, cam, "height", 180.0, 1e-3)
        if bad is not None:
            x, t = bad
            yield ctx.finding(f"'SettingsCamera.height' is {fmt(x)}{at_time(t)}: {need} a vertical field of "
                              "view of 180 (degrees)", cam, "height", fix=_fix(ctx, cam, "height", 180.0))
    elif kind == CUBE_6X1:
        st = stereo(ctx)
        if st is not None and st.both_views:
            return          # the stereo aspect is VR402's
        size = image_size(ctx)
        if size is None:
            return
        out, w, h = size
        if not same_ratio(w, h, 6, 1):
            yield ctx.finding(f"the image is {w}x{h} ({ratio_text(w, h)}): a cubic panorama "
                              f"('SettingsCamera.type'=10) needs 6:1, e.g. {6 * h}x{h}", out, "img_width")
