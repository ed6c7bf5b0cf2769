"""VR308 gi-off: global illumination is off.

Finds ``SettingsGI.on`` 0, including an ``on`` left out (the plugin default is 0). A renderable
scene (one with a ``RenderView``) without any ``SettingsGI`` renders without GI, since that is
the default, and is reported once, at the RenderView.

Why: "By default global illumination (GI) is disabled in an empty scene ... Any photorealistic
render needs GI, so apart from some kind of debugging, you will always want to enable GI"
(guide 6.4): without it there is no bounced light, only direct lighting.

Example: ``SettingsGI { on=0; primary_engine=2; secondary_engine=3; }``.
Fix: set ``on=1`` (unsafe fix: changes the image and the render time); add
``SettingsGI { on=1; }`` when the scene has none.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, Fix, rule
from ._settings import is_ref, numbers, settings, shown

PLUGIN, PARAM = "SettingsGI", "on"


@rule("VR308", "gi-off", Severity.WARNING, "global illumination is off", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    found, absent_at = settings(ctx, PLUGIN)
    if absent_at is not None:
        yield ctx.finding(f"no '{PLUGIN}' in the scene, so global illumination is off (the default): the guide "
                          f"says any photorealistic render needs GI", loc=absent_at, fix=_add_fix(ctx))
    for p in found:
        value = ctx.value(p, PARAM)
        if is_ref(value) or all(numbers(value)):
            continue
        yield ctx.finding(f"'{PLUGIN}.{PARAM}' {shown(p, PARAM)}, so global illumination is off: the guide says "
                          f"any photorealistic render needs GI", p, PARAM, fix=ctx.set_fix(p, PARAM, 1, safe=False))


def _add_fix(ctx: LintContext) -> Fix:
    """Add ``SettingsGI { on=1; }`` (a unique name) to the root file."""
    name = "settingsGI"
    while name in ctx.scene:
        name += "_"

    def apply() -> None:
        ctx.scene.add(PLUGIN, name, {PARAM: 1})
    return Fix(f"add {PLUGIN} {name} with {PARAM}=1", apply, safe=False)
