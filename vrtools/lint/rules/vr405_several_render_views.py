"""VR405 several-render-views: more than one RenderView is the render camera.

Finds scenes with two or more ``RenderView`` plugins that do not set ``dont_affect_settings=1``;
each one after the first is reported, and the message names them all.

Why: The guide (2) asks for exactly one ``RenderView``; a scene may hold more cameras (guide
6.11, multiple cameras and texture projection), but all except the render camera must have
``dont_affect_settings`` raised. Otherwise which camera renders is not defined by the file.

Example: ``RenderView front { fov=0.8; }`` and ``RenderView side { fov=0.6; }``.
Fix: set ``dont_affect_settings=1`` on every RenderView but the one to render (by hand: which
one is meant cannot be told from the file).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import render_views


@rule("VR405", "several-render-views", Severity.ERROR,
      "more than one RenderView without dont_affect_settings=1")
def check(ctx: LintContext) -> Iterator[Finding]:
    views = render_views(ctx)
    if len(views) < 2:
        return
    names = ", ".join(f"'{v.label}'" for v in views)
    for view in views[1:]:
        yield ctx.finding(f"{len(views)} 'RenderView' plugins are render cameras ({names}): expected one; "
                          "set 'dont_affect_settings=1' on all but the camera to render", view)
