"""VR406 fov-units: a field of view that is not a positive angle in radians.

Checks ``fov`` on ``RenderView`` (unless ``orthographic=1``), ``SettingsCamera`` and
``CameraPhysical`` (when ``specify_fov=1``), every key of an animated value. Reported: a fov of 0
or less (``SettingsCamera.fov=-1``, which V-Ray's exporters write to mean "take the fov from
RenderView", is fine); a fov more than 0.01 above 2*pi, which is degrees written where radians
are expected (a value just above 2*pi is reported as too wide); and a fov above pi (180 degrees)
on a perspective camera (``SettingsCamera`` type 0 or 8), which no pinhole camera can show.
Panorama and the other wide camera types may go up to 2*pi. A perspective camera renders with
``RenderView.fov``: a ``SettingsCamera.fov`` up to 2*pi beside a RenderView that sets its own fov
(V-Ray for SketchUp writes 2*pi there) is not what renders, so it is information only.

Why: The guide (2) says ``fov`` is "the horizontal field of view in radians" and (6.9) that a
360 degree panorama needs "2*pi, because the ``fov`` parameter is in radians". A fov of 45 is
read as 45 radians: the render is garbage or fails.

Example: ``RenderView cam { fov=45; }``.
Fix: write the angle in radians. For a plain value from 2*pi + 0.01 to 360 the unsafe fix
converts it from degrees (45 -> 0.7853982).
"""

from __future__ import annotations

import math
from typing import Iterator

from ...diagnostics import Severity
from ...parse.scene import Plugin
from ...parse.values import Interpolated, keyframes
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import (ANGLE_TOL, PERSPECTIVE_TYPES, TWO_PI, at_time, camera_type, flag, fmt, number)


def _cameras(ctx: LintContext) -> Iterator[tuple[Plugin, int]]:
    """Each plugin whose fov is used, with the SettingsCamera type it renders with."""
    main_type = camera_type(ctx)
    for p in ctx.plugins("RenderView", "SettingsCamera", "CameraPhysical"):
        if p.type == "RenderView" and flag(ctx, p, "orthographic") != 0:
            continue
        if p.type == "CameraPhysical" and flag(ctx, p, "specify_fov") == 0:
            continue
        yield p, flag(ctx, p, "type") if p.type == "SettingsCamera" else main_type


def _view_sets_fov(ctx: LintContext) -> bool:
    """A RenderView writes its own fov (the one a perspective camera renders with)."""
    return any("fov" in p for p in ctx.plugins("RenderView"))


#: Above 2*pi by more than this, a fov is taken for degrees (just above is a rounded 2*pi).
DEGREES_FROM = 0.01


@rule("VR406", "fov-units", Severity.ERROR, "a fov that is not a positive angle in radians", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for plugin, kind in _cameras(ctx):
        value = ctx.value(plugin, "fov")
        animated = isinstance(value, Interpolated)
        for t, v in keyframes(value):
            x = number(v)
            if x is None:
                continue
            name = f"'{plugin.type}.fov' is {fmt(x)}{at_time(t)}"
            if plugin.type == "SettingsCamera" and abs(x + 1.0) < 1e-6:
                continue
            if x <= 0:
                also = " (or -1 to take it from 'RenderView')" if plugin.type == "SettingsCamera" else ""
                yield ctx.finding(f"{name}: expected a positive angle in radians{also}", plugin, "fov")
            elif x > TWO_PI + DEGREES_FROM:
                fix = None
                if x <= 360 and not animated:
                    fix = ctx.set_fix(plugin, "fov", math.radians(x), safe=False,
                                      description=f"convert {plugin.label}.fov from degrees to radians")
                yield ctx.finding(f"{name}: above 2*pi, so it looks like degrees; expected radians "
                                  f"({fmt(math.radians(x))} for {fmt(x)} degrees)", plugin, "fov", fix=fix)
            elif x > TWO_PI + ANGLE_TOL:
                yield ctx.finding(f"{name}: above 2*pi (360 degrees), the widest a camera can see; expected "
                                  "radians up to 6.283185", plugin, "fov")
            elif x > math.pi + ANGLE_TOL and kind in PERSPECTIVE_TYPES:
                if plugin.type == "SettingsCamera" and _view_sets_fov(ctx):
                    yield ctx.finding(f"{name}: above pi (180 degrees), but a perspective camera "
                                      f"('SettingsCamera' type {kind}) renders with 'RenderView.fov', "
                                      "which this scene sets", plugin, "fov", severity=Severity.INFO)
                else:
                    yield ctx.finding(f"{name}: above pi (180 degrees), more than a perspective camera "
                                      f"('SettingsCamera' type {kind}) can show; expected radians below pi",
                                      plugin, "fov")
            else:
                continue
            break   # one finding per plugin
