"""VR403 gpu-stereo-eye-distance: GPU stereo with the default eye distance of 1.

Finds render ``RenderView`` plugins with ``stereo_on`` 1 or 2 whose ``stereo_eye_distance`` is 1,
the plugin default (written in the file or left out).

Why: The guide (6.9, GPU stereo) suggests "something like 6.5 (average human), instead of the
default 1.0": one unit (a centimetre in most scenes) between the eyes gives almost no depth.

Example: ``RenderView cam { stereo_on=1; }``.
Fix: set ``stereo_eye_distance`` (unsafe fix: it changes the render). The option ``eye_distance``
(default 6.5) is the distance in centimetres; when the file sets
``SettingsUnitsInfo.meters_scale`` the fix converts it to scene units (0.065 for a scene in
metres).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...parse.values import first_key
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import flag, fmt, number, render_views


def eye_distance(ctx: LintContext) -> float:
    """The option (centimetres) in scene units, when the file says what a scene unit is."""
    cm = float(ctx.options.get("eye_distance", 6.5))
    units = ctx.first("SettingsUnitsInfo")
    scale = number(first_key(ctx.stored(units, "meters_scale"))) if units is not None else None
    if scale is None or scale <= 0:
        return cm
    return float(f"{cm * 0.01 / scale:.6g}")


@rule("VR403", "gpu-stereo-eye-distance", Severity.WARNING,
      "GPU stereo (RenderView.stereo_on) with the default eye distance of 1", fix="unsafe",
      options={"eye_distance": 6.5})
def check(ctx: LintContext) -> Iterator[Finding]:
    for view in render_views(ctx):
        on = flag(ctx, view, "stereo_on")
        if on == 0:
            continue
        distance = number(first_key(ctx.value(view, "stereo_eye_distance")))
        if distance is None or abs(distance - 1.0) > 1e-6:
            continue
        how = "is 1" if ctx.is_set(view, "stereo_eye_distance") else "is not set (default 1)"
        value = eye_distance(ctx)
        cm = float(ctx.options.get("eye_distance", 6.5))
        units = f", {fmt(value)} in this scene's units" if value != cm else ""
        yield ctx.finding(f"'RenderView.stereo_eye_distance' {how} with 'stereo_on'={on}: the guide "
                          f"suggests about 6.5 (average human eye distance in centimetres){units}",
                          view, "stereo_eye_distance",
                          fix=ctx.set_fix(view, "stereo_eye_distance", value, safe=False))
