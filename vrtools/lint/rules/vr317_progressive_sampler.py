"""VR317 progressive-sampler: progressive image sampler settings against the guide.

For ``SettingsImageSampler.type=3`` (progressive) finds ``progressive_threshold`` below 0.001
(warning), ``progressive_minSubdivs`` other than 1 and ``progressive_maxSubdivs`` outside 60 to
100 (information). The recommendations come from the schema overlay (``RECOMMENDED``); the other
sampler types ignore these parameters.

Why: The guide (6.2): "``progressive_minSubdivs`` - Keep at value 1", "``progressive_maxSubdivs``
- Use between 60 and 100", "``progressive_threshold`` - ... start at 0.005 and reduce if noise
persists. Don't go below 0.001": below it, the render time grows with no visible gain.

Example: ``SettingsImageSampler { type=3; progressive_threshold=0.0001; }``.
Fix: set the recommended value (unsafe fix: noise and render time change).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...schema.overlay import RECOMMENDED
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

PLUGIN = "SettingsImageSampler"
CHECKED = {"progressive_threshold": Severity.WARNING, "progressive_minSubdivs": Severity.INFO,
           "progressive_maxSubdivs": Severity.INFO}


@rule("VR317", "progressive-sampler", Severity.WARNING, "progressive sampler settings the guide advises against",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    recs = {r.param: r for r in RECOMMENDED if r.plugin == PLUGIN and r.param in CHECKED}
    for p in ctx.plugins(PLUGIN):
        if number(ctx.value(p, "type")) != 3:
            continue
        for param, severity in CHECKED.items():
            rec = recs[param]
            v = number(ctx.value(p, param))
            if v is None or rec.accepts(v):
                continue
            target = rec.value if rec.value is not None else (rec.low if rec.low is not None and v < rec.low else rec.high)
            fix = ctx.set_fix(p, param, target, safe=False) if target is not None and ctx.is_set(p, param) else None
            yield ctx.finding(f"'{PLUGIN}.{param}' is {v:g}: the guide recommends {rec.describe()} ({rec.why})",
                              p, param if ctx.is_set(p, param) else None, fix=fix, severity=severity)
