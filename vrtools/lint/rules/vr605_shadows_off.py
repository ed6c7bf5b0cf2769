"""VR605 shadows-off: a light that casts no shadows.

Finds light plugins (schema category LIGHT) with ``shadows`` 0 in a scene where no other enabled
light casts shadows. The default is 1, so only a value written in the file can trigger it. Not
reported: a shadowless light beside a light that casts shadows (a deliberate fill light, as preview
and template scenes use), a light switched off (``enabled=0``), and ``LightAmbient`` (VR301 already
says not to use it: one cause, one finding).

Why: Lights cast shadows by default; turning them off is "Not recommended" (guide 3.): light
then passes through objects, which no real light does.

Example: ``LightOmni lamp { shadows=0; }``.
Fix: remove ``shadows=0`` or set it to 1, unless the light is a deliberate fill light (no
automatic fix: it changes the image).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, show, what

#: Ambient lights: VR301 tells not to use them at all.
AMBIENT = frozenset({"LightAmbient", "LightAmbientMax"})


@rule("VR605", "shadows-off", Severity.INFO, "a light that casts no shadows")
def check(ctx: LintContext) -> Iterator[Finding]:
    shadowless, casting = [], False
    for p in ctx.plugins():
        spec = ctx.spec(p)
        if spec is None or spec.category != "LIGHT" or "shadows" not in spec.params:
            continue
        if any(v == 0 for v in numbers(ctx.stored(p, "enabled", 1))):
            continue
        value = ctx.stored(p, "shadows", 1)
        if is_ref(value) or all(numbers(value)):
            casting = casting or p.type not in AMBIENT
            continue
        if p.type not in AMBIENT:
            shadowless.append((p, value))
    if casting:
        return                          # the shadowless lights are fills beside a key light
    for p, value in shadowless:
        yield ctx.finding(f"{what(p)} has 'shadows' {show(value)}, so it casts no shadows: the guide does not "
                          f"recommend turning them off", p, "shadows")
