"""VR311 dome-tex-resolution: a light's texture is resampled at a low resolution.

Finds textured lights whose ``tex_resolution`` may make the texture look pixelated: a
``LightDome`` with ``use_dome_tex`` on and a texture in ``dome_tex`` whose ``tex_resolution``
(default 512) is below the ``min_resolution`` option (default 2048), and a ``LightRectangle``
(``use_rect_tex``, ``rect_tex``) or ``LightMesh`` (``use_tex``, ``tex``) whose
``tex_resolution`` is at or below its default (512 and 256). A light whose texture switch is
off, or whose texture slot holds a plain color, is not reported.

Why: V-Ray resamples light textures at ``tex_resolution``, "so even if you have a high
resolution image, it may look pixelated if you don't increase this" (guide 3., A.1), which shows
most on a dome seen in the background and reflections. Higher values use more memory.

Example: ``LightDome d { use_dome_tex=1; dome_tex=hdri; }`` (``tex_resolution`` 512).
Fix: raise ``tex_resolution`` towards the texture's own resolution, e.g. 2048 for an HDRI dome.
There is no automatic fix: the right value depends on the image, which the scene does not say.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, show, what

#: light type -> (texture switch, texture slot)
TEXTURED = {"LightDome": ("use_dome_tex", "dome_tex"), "LightRectangle": ("use_rect_tex", "rect_tex"),
            "LightMesh": ("use_tex", "tex")}
PARAM = "tex_resolution"


@rule("VR311", "dome-tex-resolution", Severity.INFO, "a light's texture is resampled at a low resolution",
      options={"min_resolution": 2048})
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins(*TEXTURED):
        switch, slot = TEXTURED[p.type]
        if not any(numbers(ctx.value(p, switch))) or not is_ref(ctx.stored(p, slot)):
            continue
        default = ctx.spec(p).params[PARAM].default  # type: ignore[union-attr]
        if p.type == "LightDome":
            least = int(ctx.options.get("min_resolution", 2048))
            too_low = lambda v: v < least  # noqa: E731
            wanted = f"at least {least}"
        else:
            too_low = lambda v: v <= default  # noqa: E731
            wanted = f"above the default {default}"
        values = numbers(ctx.value(p, PARAM))
        if not values or not any(too_low(v) for v in values):
            continue
        at = show(ctx.value(p, PARAM)) if PARAM in p else f"{default} (the default)"
        yield ctx.finding(f"{what(p)} resamples its texture at '{PARAM}' {at}, which may look "
                          f"pixelated: the guide suggests raising it ({wanted}) for high resolution images",
                          p, PARAM)
