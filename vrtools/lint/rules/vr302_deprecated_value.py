"""VR302 deprecated-value: a settings value the guide calls deprecated or not recommended.

Finds ``SettingsImageSampler.type`` 0 (fixed sampler, not recommended) and 2 (adaptive
subdivision, deprecated), and ``SettingsGI.primary_engine``/``secondary_engine`` 1 (photon map).
The values come from the schema overlay (``DEPRECATED_VALUES``). A ``SettingsImageSampler``
that leaves ``type`` out gets the plugin default 0, the fixed sampler, and is reported too:
V-Ray's exporters always write the type, and the guide warns that this plugin's defaults are
not optimal (6.2). A renderable scene (one with a ``RenderView``) without any
``SettingsImageSampler`` renders with the same default and is reported once, at the RenderView.

Why: The fixed sampler takes the same number of samples in every pixel, wasting time on clean
areas and leaving noise in hard ones; the adaptive subdivision sampler is deprecated (guide
6.2). Photon map GI is not recommended for either bounce (guide 6.4).

Example: ``SettingsImageSampler { type=2; }`` or ``SettingsGI { primary_engine=1; }``.
Fix: use the adaptive (1) or progressive (3) image sampler (unsafe fix: ``type=1``, which changes
the noise and the render time); pick another GI engine by hand (brute force 2 or light cache 3).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import bad_values, is_ref, numbers, settings, show

SAMPLER, GI = "SettingsImageSampler", "SettingsGI"
ADVICE = {
    (SAMPLER, "type"): "use 1 (adaptive) or 3 (progressive)",
    (GI, "primary_engine"): "use 2 (brute force) or 0 (irradiance map)",
    (GI, "secondary_engine"): "use 3 (light cache) or 2 (brute force)",
}
GOOD_SAMPLER_TYPE = 1


@rule("VR302", "deprecated-value", Severity.WARNING,
      "a settings value the guide calls deprecated or not recommended", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for (ptype, param), advice in ADVICE.items():
        bad = bad_values(ptype, param)
        found, absent_at = settings(ctx, ptype)
        if absent_at is not None:
            default = ctx.spec(ptype).params[param].default  # type: ignore[union-attr]
            if default in bad:
                yield ctx.finding(f"no '{ptype}' in the scene, so '{ptype}.{param}' is the default "
                                  f"{default}: {bad[default]}; {advice}", loc=absent_at)
        for p in found:
            value = ctx.value(p, param)
            hits = [int(v) for v in numbers(value) if v in bad]
            if not hits or is_ref(value):
                continue
            state = f"is {show(value)}" if param in p else f"is not set (default {hits[0]})"
            fix = None
            if (ptype, param) == (SAMPLER, "type"):
                fix = ctx.set_fix(p, param, GOOD_SAMPLER_TYPE, safe=False)
            reasons = "; ".join(dict.fromkeys(bad[h] for h in hits))
            yield ctx.finding(f"'{ptype}.{param}' {state}: {reasons}; {advice}", p, param, fix=fix)
