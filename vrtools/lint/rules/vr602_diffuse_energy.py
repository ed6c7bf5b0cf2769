"""VR602 diffuse-energy: a diffuse color that reflects all, or nearly all, of the light.

Finds literal ``BRDFVRayMtl.diffuse`` colors and ``BRDFDiffuse`` colors (``color_tex`` when the
file writes it, as V-Ray's Maya exporter does in place of ``color``; else ``color``, whose
default is white) with a red, green or blue component of 1 or more, or with all three above
the ``near_white`` option (default 0.9). Textured diffuse slots are not checked, and neither
is alpha. For ``BRDFVRayMtl`` the check
uses the energy that reaches the diffuse layer: the guide's layering (reflection, then
refraction, then diffuse, each passing on the complement of its color) scales the diffuse color
by ``1 - refract`` and, when Fresnel is off, by ``1 - reflect``, for literal colors; so a white
diffuse under a white refraction (glass) is not reported.

Severity: an error for a component above 1 (energy gain), a warning otherwise.

Why: Diffuse layers should absorb some energy. A component above 1 returns more light than
arrives, which is not physically plausible and can make GI explode; at 1, a channel never loses
energy between bounces. "Having a closed room with pure white diffuse walls is like having a
room of mirrors. V-Ray will bounce light around until it reaches its maximum GI depth and this
may slow rendering down. If the walls were 88% white instead, only 7% of the original energy
will remain after 20 bounces" (guide 5.).

Example: ``BRDFVRayMtl wall { diffuse=Color(0.95, 0.95, 0.95); }``.
Fix: lower the color, e.g. to 0.8-0.88 for white paint (no automatic fix: it changes the look).
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ...parse.scene import Plugin
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, rgb, shown
from ._usage import is_unused
from ...parse.values import key_values as keys


def passed(ctx: LintContext, p: Plugin) -> np.ndarray:
    """Per-channel fraction of the light that reaches a BRDFVRayMtl's diffuse layer (guide 5.)."""
    share = np.ones(3)
    layers = ["refract"] + ([] if any(numbers(ctx.value(p, "fresnel"))) else ["reflect"])
    for layer in layers:
        value = ctx.value(p, layer)
        colors = [c for c in map(rgb, keys(value)) if c is not None]
        if colors and not is_ref(value):
            share *= 1 - np.clip(np.min(np.array(colors), axis=0), 0, 1)
    return share


def slot(p: Plugin) -> str:
    if p.type == "BRDFDiffuse":
        return "color_tex" if "color_tex" in p else "color"
    return "diffuse"


@rule("VR602", "diffuse-energy", Severity.WARNING,
      "a diffuse color that reflects all, or nearly all, of the light", options={"near_white": 0.9})
def check(ctx: LintContext) -> Iterator[Finding]:
    near = float(np.float32(ctx.options.get("near_white", 0.9)))
    for p in ctx.plugins("BRDFVRayMtl", "BRDFDiffuse"):
        if is_unused(ctx, p):
            continue                    # VR204 reports it: one cause, one finding
        param = slot(p)
        value = ctx.value(p, param)
        if is_ref(value):
            continue
        colors = [c for c in map(rgb, keys(value)) if c is not None]
        if p.type == "BRDFVRayMtl" and colors:
            share = passed(ctx, p)
            colors = [tuple(float(x) for x in np.array(c) * share) for c in colors]
        if any(max(c) > 1 for c in colors):
            why = "a component above 1 reflects more light than arrives, which is not physically plausible"
        elif any(min(c) >= 1 for c in colors):
            why = "pure white reflects all the light, so GI bounces lose no energy and render slowly"
        elif any(min(c) > near for c in colors):
            why = (f"all components above {near:g} make GI bounce light many times and render slowly; the "
                   f"guide's example uses 0.88")
        else:
            continue                    # a saturated colour (pure red) absorbs the other channels: not slow
        yield ctx.finding(f"'{p.label}.{param}' {shown(p, param)}: {why}", p, param)
