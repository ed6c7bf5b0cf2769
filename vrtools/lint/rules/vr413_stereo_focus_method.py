"""VR413 stereo-focus-method: a stereo focus method other than the guide's for the camera.

Finds ``VRayStereoscopicSettings.focus_method`` (CPU stereo) and, with ``RenderView.stereo_on=1``
(GPU stereo), ``RenderView.stereo_focus_method`` other than 1 for a panorama camera
(``SettingsCamera.type`` 9 or 10) or 2 for a normal camera.

Why: The guide (6.9): "It's recommended to change the ``VRayStereoscopicSettings::focus_method``
parameter to 1 for panorama or 2 for normal camera", and the same for
``RenderView::stereo_focus_method`` on the GPU. Other methods converge the eyes in ways that
are uncomfortable to view.

Example: ``VRayStereoscopicSettings { focus_method=0; }`` with a perspective camera.
Fix: set the recommended method (unsafe fix: the stereo image changes).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

PANORAMA_TYPES = (9, 10)


@rule("VR413", "stereo-focus-method", Severity.INFO, "a stereo focus method other than the guide's", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    cams = [c for c in ctx.plugins("SettingsCamera") if number(ctx.value(c, "dont_affect_settings")) != 1]
    kind = number(ctx.value(cams[0], "type")) if cams else 0
    want = 1 if kind in PANORAMA_TYPES else 2
    camera = "panorama" if want == 1 else "normal"
    targets = [(p, "focus_method") for p in ctx.plugins("VRayStereoscopicSettings")]
    targets += [(p, "stereo_focus_method") for p in ctx.plugins("RenderView")
                if number(ctx.value(p, "stereo_on")) == 1]
    for p, param in targets:
        v = number(ctx.value(p, param))
        if v is not None and v != want:
            yield ctx.finding(f"'{p.type}.{param}' is {v:g}: the guide recommends {want} for a {camera} camera",
                              p, param if ctx.is_set(p, param) else None,
                              fix=ctx.set_fix(p, param, want, safe=False))
