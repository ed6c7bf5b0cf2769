"""VR601 fresnel-off: a reflective BRDFVRayMtl without Fresnel reflections.

Finds ``BRDFVRayMtl`` plugins whose ``reflect`` is a texture or a color that is not black, and
whose ``fresnel`` is 0 or left out (the plugin default is 0, unlike V-Ray for 3ds Max).

Why: "Fresnel reflections are a must for physically plausible materials" (guide 5.): without
them the reflection is as strong head-on as at grazing angles, and a white reflection color
makes a perfect mirror that lets no energy through to the refraction and diffuse layers.

Example: ``BRDFVRayMtl m { reflect=Color(0.3, 0.3, 0.3); }``.
Fix: set ``fresnel=1`` (unsafe fix: the material looks different) and a correct ``fresnel_ior``
(metals have high IORs).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ...parse.values import key_values as keys
from ._settings import is_ref, numbers, recommendation, rgb, show, shown
from ._usage import is_unused

PLUGIN = "BRDFVRayMtl"


def reflects(value: object) -> bool:
    if is_ref(value):
        return True
    return any(c is not None and max(c) > 0 for c in map(rgb, keys(value)))


@rule("VR601", "fresnel-off", Severity.WARNING, "a reflective BRDFVRayMtl without Fresnel reflections",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    wanted = recommendation(PLUGIN, "fresnel")
    for p in ctx.plugins(PLUGIN):
        if is_unused(ctx, p):
            continue                    # VR204 reports it: one cause, one finding
        reflect = ctx.value(p, "reflect")
        fresnel = ctx.value(p, "fresnel")
        if is_ref(fresnel) or not reflects(reflect) or all(wanted.accepts(v) for v in numbers(fresnel)):
            continue
        what_reflect = f"textured ({show(reflect)})" if is_ref(reflect) else show(reflect)
        yield ctx.finding(f"'{p.label}.fresnel' {shown(p, 'fresnel')} while '{p.label}.reflect' is "
                          f"{what_reflect}: the guide says Fresnel reflections are a must for physically "
                          f"plausible materials", p, "fresnel",
                          fix=ctx.set_fix(p, "fresnel", 1, safe=False))
