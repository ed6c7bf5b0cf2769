"""VR313 no-image-rendered: the GI prepass only, no image.

Finds ``SettingsOptions.gi_dontRenderImage=1``.

Why: The guide (6.11): "Set to 1 if you're baking a GI prepass (Irradiance Map or Light Cache)
file and want to skip the actual rendering." Left on by accident, a farm job computes GI and
writes no image.

Example: ``SettingsOptions { gi_dontRenderImage=1; }``.
Fix: set it to 0 unless the job is a GI prepass (unsafe fix: the job then renders the image).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

PARAM = "gi_dontRenderImage"


@rule("VR313", "no-image-rendered", Severity.WARNING, "only the GI prepass is rendered, no image", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins("SettingsOptions"):
        if number(ctx.stored(p, PARAM)) == 1:
            yield ctx.finding(f"'SettingsOptions.{PARAM}' is 1: only the GI prepass is computed and no image is "
                              "rendered (guide 6.11); expected 0 unless this job bakes a GI file", p, PARAM,
                              fix=ctx.set_fix(p, PARAM, 0, safe=False))
