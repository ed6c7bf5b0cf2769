"""VR306 dmc-min-subdivs: SettingsImageSampler.dmc_minSubdivs above 1.

Finds an adaptive image sampler minimum above 1 (the limit comes from the schema overlay,
``RECOMMENDED``) when the sampler is the adaptive one (``type=1``); the other samplers ignore
it. The plugin default is 1, so only values written in the file can trigger it.

Why: "In general, keep at value 1 to avoid unnecessary sampling" (guide 6.2): every pixel gets
at least ``dmc_minSubdivs`` squared samples, even flat ones. (Some cases such as fog may need
more; suppress the finding there.)

Example: ``SettingsImageSampler { type=1; dmc_minSubdivs=4; }``.
Fix: set ``dmc_minSubdivs=1`` (unsafe fix: changes the noise and the render time).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, recommendation, shown

PLUGIN, PARAM = "SettingsImageSampler", "dmc_minSubdivs"
FIXED = 1
ADAPTIVE = 1  # SettingsImageSampler.type


@rule("VR306", "dmc-min-subdivs", Severity.WARNING, "SettingsImageSampler.dmc_minSubdivs above 1",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    r = recommendation(PLUGIN, PARAM)
    for p in ctx.plugins(PLUGIN):
        if ADAPTIVE not in numbers(ctx.value(p, "type")):
            continue
        value = ctx.value(p, PARAM)
        if is_ref(value) or all(r.accepts(v) for v in numbers(value)):
            continue
        yield ctx.finding(f"'{PLUGIN}.{PARAM}' {shown(p, PARAM)}: the guide recommends keeping it at "
                          f"{FIXED} to avoid unnecessary sampling", p, PARAM,
                          fix=ctx.set_fix(p, PARAM, FIXED, safe=False))
