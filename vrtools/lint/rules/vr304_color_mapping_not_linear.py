"""VR304 color-mapping-not-linear: SettingsColorMapping is not set up for linear workflow.

Finds, one finding per parameter, ``SettingsColorMapping.gamma`` other than 2.2 (including a
``gamma`` left out, whose plugin default is 1), ``adaptation_only`` other than 2 (default 0)
and ``linearWorkflow`` 1. The recommended values come from the schema overlay (``RECOMMENDED``).
A renderable scene (one with a ``RenderView``) without any ``SettingsColorMapping`` renders
with the plugin defaults (gamma 1, adaptation_only 0); that is reported once, at the first
RenderView, since V-Ray's exporters always write this plugin and a missing one means the scene
was built by hand with the legacy defaults. A file without a RenderView (a materials library,
an include) is not checked for the missing plugin.

Why: "In order for V-Ray to perform mathematically correct calculations, input and output color
data should be linear", converted for display only (guide 6.8.1), which needs these three
parameters at the values of guide 6.8: ``adaptation_only=2`` applies the color mapping without
baking the gamma into the image, and ``linearWorkflow`` exists only for old scenes "and should
not be set to 1, despite its misleading name".

Example: ``SettingsColorMapping { gamma=1; adaptation_only=0; }``.
Fix: set ``gamma=2.2``, ``adaptation_only=2`` and ``linearWorkflow=0`` (unsafe fixes: the image
looks different); add a ``SettingsColorMapping`` with these values when the scene has none.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, numbers, recommendation, settings, shown

PLUGIN = "SettingsColorMapping"
PARAMS = ("gamma", "adaptation_only", "linearWorkflow")


@rule("VR304", "color-mapping-not-linear", Severity.WARNING,
      "SettingsColorMapping is not set up for linear workflow", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    found, absent_at = settings(ctx, PLUGIN)
    if absent_at is not None:
        spec = ctx.spec(PLUGIN)
        bad = [(param, spec.params[param].default, recommendation(PLUGIN, param))  # type: ignore[union-attr]
               for param in PARAMS]
        bad = [(param, d, r) for param, d, r in bad if not r.accepts(d)]
        if bad:
            defaults = ", ".join(f"{param} {d:g}" for param, d, _ in bad)
            wanted = ", ".join(f"{param}={r.describe()}" for param, _, r in bad)
            yield ctx.finding(f"no '{PLUGIN}' in the scene, so its defaults apply ({defaults}): the guide "
                              f"recommends {wanted} for linear workflow", loc=absent_at)
    for p in found:
        for param in PARAMS:
            r = recommendation(PLUGIN, param)
            value = ctx.value(p, param)
            if is_ref(value) or all(r.accepts(v) for v in numbers(value)):
                continue
            target = r.value if param == "gamma" else int(r.value)  # type: ignore[arg-type]
            yield ctx.finding(f"'{PLUGIN}.{param}' {shown(p, param)}: the guide recommends "
                              f"{r.describe()} for linear workflow", p, param,
                              fix=ctx.set_fix(p, param, target, safe=False))
