"""VR312 endless-sampling: a render that never stops by itself.

Finds a progressive image sampler (``SettingsImageSampler.type=3``) with no stop condition:
``progressive_maxSubdivs``, ``progressive_maxTime`` and ``progressive_threshold`` all 0
(warning); and a ``SettingsRTEngine`` whose ``max_sample_level``, ``max_render_time`` and
``noise_threshold`` are all 0 (information: it applies only when the scene is rendered with the
RT engine, V-Ray GPU or IPR, and V-Ray's exporters write it so for production scenes too).

Why: The guide (6.10): "The render stops when any one of ``max_sample_level``,
``max_render_time`` or ``noise_threshold`` is reached. If all are zero, the sampling goes on
indefinitely." On a farm such a job holds its node until someone kills it. The progressive
sampler's own limits are its max subdivs, its time limit and its noise threshold (guide 6.2).

Example: ``SettingsImageSampler { type=3; progressive_maxSubdivs=0; progressive_maxTime=0;
progressive_threshold=0; }``.
Fix: set a noise threshold (the guide starts at 0.005) or a sample/time limit; no automatic fix
(which limit is right is the artist's choice).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

PROGRESSIVE = ("progressive_maxSubdivs", "progressive_maxTime", "progressive_threshold")
RT_ENGINE = ("max_sample_level", "max_render_time", "noise_threshold")


def _all_zero(ctx: LintContext, plugin, params: tuple[str, ...]) -> bool:
    values = [number(ctx.value(plugin, p)) for p in params]
    return all(v is not None and v == 0 for v in values)


@rule("VR312", "endless-sampling", Severity.WARNING, "a render with no stop condition")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins("SettingsImageSampler"):
        if number(ctx.value(p, "type")) == 3 and _all_zero(ctx, p, PROGRESSIVE):
            yield ctx.finding("the progressive image sampler has no stop condition ('progressive_maxSubdivs', "
                              "'progressive_maxTime' and 'progressive_threshold' are all 0): the render never "
                              "stops; expected a noise threshold (the guide starts at 0.005) or a limit",
                              p, "type")
    for p in ctx.plugins("SettingsRTEngine"):
        if _all_zero(ctx, p, RT_ENGINE):
            yield ctx.finding("'SettingsRTEngine' has 'max_sample_level', 'max_render_time' and "
                              "'noise_threshold' all 0: rendered with the RT engine (V-Ray GPU, IPR) it never "
                              "stops (guide 6.10); production renders do not read it", p,
                              severity=Severity.INFO)
