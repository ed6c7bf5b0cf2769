"""VR404 no-render-view: a scene with objects and render settings but no RenderView.

Finds scenes (the file and everything it includes) that define at least one ``Node`` and at
least one render settings plugin (``SettingsOutput``, ``SettingsGI``, ...) but neither a
``RenderView`` nor a ``BakeView``. Files holding only objects, materials or lights, meant to be
included by a scene, are not reported, nor are scenes with an ``#include`` that could not be
read (the camera may be in it). Reported at the top of the root file.

Why: The guide (2) says you "will always want to create and setup this plugin, exactly one, in
your scenes" (``BakeView`` when baking textures): it is the camera, so without it the scene has
no defined view to render (V-Ray falls back to a default view at the origin, so it is a warning).

Example: a scene with ``Node``, ``GeomStaticMesh`` and ``SettingsOutput`` blocks and no camera.
Fix: add a ``RenderView`` with the camera's ``transform`` and ``fov``.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity, SourceLoc
from ..context import LintContext
from ..rule import Finding, rule


def _is_settings(ctx: LintContext, type_name: str) -> bool:
    spec = ctx.spec(type_name)
    return spec.category == "SETTINGS" if spec is not None else type_name.startswith("Settings")


@rule("VR404", "no-render-view", Severity.WARNING, "a scene with objects and settings has no RenderView")
def check(ctx: LintContext) -> Iterator[Finding]:
    if ctx.plugins("RenderView", "BakeView") or not ctx.plugins("Node"):
        return
    if not any(_is_settings(ctx, p.type) for p in ctx.plugins()):
        return
    if any(not inc.loaded and inc.reason != "already included" for inc in ctx.scene.includes):
        return      # the camera may be in the file that was not read (VR002/VR205 say why)
    nodes = len(ctx.plugins("Node"))
    yield ctx.finding(f"the scene has {nodes} 'Node' object{'s' if nodes != 1 else ''} and render settings "
                      "but no 'RenderView' (nor 'BakeView'): expected exactly one to define the camera",
                      loc=SourceLoc(ctx.path, 1, 1))
