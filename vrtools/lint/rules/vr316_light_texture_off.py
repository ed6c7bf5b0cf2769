"""VR316 light-texture-off: a light's texture is set but switched off.

Finds ``LightRectangle`` whose ``rect_tex`` is a texture (a plugin or its output) with
``use_rect_tex=0``, and ``LightDome`` whose ``dome_tex`` is one with ``use_dome_tex=0``: the
texture is ignored and the light emits its plain colour. A plain colour in the slot (exporters
write ``rect_tex=AColor(1, 1, 1, 1)`` by default) is no texture and not reported.

Why: The guide (A.1 LightRectangle, LightDome) pairs each texture slot with its ``use_*`` switch:
the texture is used only when the switch is on. An HDRI dome that renders as a flat colour is a
classic wasted farm night.

Example: ``LightDome dome { dome_tex=hdri; use_dome_tex=0; }``.
Fix: set the switch to 1 (unsafe fix: the lighting changes).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ...parse.values import OutputRef, PluginRef, first_key
from ._plain import number

PAIRS = {"LightRectangle": ("rect_tex", "use_rect_tex"), "LightDome": ("dome_tex", "use_dome_tex")}


@rule("VR316", "light-texture-off", Severity.WARNING, "a light's texture is set but switched off", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for type_name, (tex, use) in PAIRS.items():
        for p in ctx.plugins(type_name):
            if isinstance(first_key(ctx.stored(p, tex)), (PluginRef, OutputRef)) and number(ctx.value(p, use)) == 0:
                yield ctx.finding(f"'{p.label}.{tex}' is set but '{use}' is 0, so the light ignores the texture "
                                  f"and emits its plain colour; expected {use}=1", p, use,
                                  fix=ctx.set_fix(p, use, 1, safe=False))
