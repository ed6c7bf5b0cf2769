"""VR309 embree-off: the Embree ray tracer is turned off.

Finds ``SettingsRaycaster.embreeUse`` written as 0. The guide (6.11) gives the plugin default
as 0, but the schema of current V-Ray has 1, so a file that leaves ``embreeUse`` out is not
reported.

Why: Embree "increases raytracing performance" (guide 6.11); with it off every ray costs more
for the same image.

Example: ``SettingsRaycaster { embreeUse=0; }``.
Fix: set ``embreeUse=1`` (safe fix: it changes how fast rays are traced, not what they hit).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, show

PLUGIN, PARAM = "SettingsRaycaster", "embreeUse"


@rule("VR309", "embree-off", Severity.WARNING, "the Embree ray tracer is turned off", fix="safe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins(PLUGIN):
        if PARAM not in p:
            continue
        value = ctx.stored(p, PARAM)
        if is_ref(value) or all(numbers(value)):
            continue
        yield ctx.finding(f"'{PLUGIN}.{PARAM}' is {show(value)}: the guide recommends 1, Embree makes ray "
                          f"tracing faster", p, PARAM, fix=ctx.set_fix(p, PARAM, 1, safe=True))
