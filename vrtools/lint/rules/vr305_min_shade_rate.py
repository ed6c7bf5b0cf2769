"""VR305 min-shade-rate: SettingsImageSampler.min_shade_rate outside 6 to 8.

Finds a ``min_shade_rate`` below 6 or above 8 (range from the schema overlay, ``RECOMMENDED``),
including one left out, whose plugin default (0) is far below. A renderable scene (one with a
``RenderView``) without any ``SettingsImageSampler`` gets the same default and is reported
once, at the RenderView.

Why: The guide lists ``min_shade_rate`` among the image sampler defaults that "are not
optimal" and says to use a value between 6 and 8 (6.2): it sets how many shading samples
(lights, GI, glossy) are taken per camera ray, so low values spend the time on antialiasing
rays instead and leave shading noise.

Example: ``SettingsImageSampler { type=1; min_shade_rate=1; }``.
Fix: set ``min_shade_rate=6`` (unsafe fix: changes the noise and the render time).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, recommendation, settings, shown

PLUGIN, PARAM = "SettingsImageSampler", "min_shade_rate"
FIXED = 6


@rule("VR305", "min-shade-rate", Severity.WARNING, "SettingsImageSampler.min_shade_rate outside 6 to 8",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    r = recommendation(PLUGIN, PARAM)
    found, absent_at = settings(ctx, PLUGIN)
    if absent_at is not None:
        default = ctx.spec(PLUGIN).params[PARAM].default  # type: ignore[union-attr]
        if not r.accepts(default):
            yield ctx.finding(f"no '{PLUGIN}' in the scene, so '{PLUGIN}.{PARAM}' is the default {default}: "
                              f"the guide recommends {r.describe()}", loc=absent_at)
    for p in found:
        value = ctx.value(p, PARAM)
        if is_ref(value) or all(r.accepts(v) for v in numbers(value)):
            continue
        yield ctx.finding(f"'{PLUGIN}.{PARAM}' {shown(p, PARAM)}: the guide recommends {r.describe()}",
                          p, PARAM, fix=ctx.set_fix(p, PARAM, FIXED, safe=False))
