"""VR307 local-subdivs: local subdivs are in use (SettingsDMCSampler.use_local_subdivs on).

Finds ``SettingsDMCSampler.use_local_subdivs`` on, including when it is left out: its plugin
default is 1. A renderable scene (one with a ``RenderView``) without any ``SettingsDMCSampler``
gets the same default and is reported once, at the RenderView. While local subdivs are on, it
also reports each BRDF or light plugin that overrides a sampling ``*subdivs`` parameter (set in
the file to a value other than its default; e.g. ``BRDFVRayMtl.reflect_subdivs``,
``LightOmni.shadowSubdivs``), one finding per plugin at its first override. ``photonSubdivs``
and ``causticSubdivs`` (photon emission for caustics and photon map GI), ``flake_bin_subdivs``
and ``tex_subdivs`` (flake map sizes) are not sampling rates and are not counted.

Why: The guide recommends disabling local subdivs "so that only the global subdivs settings
are used" (6.3) and leaving the per-light and per-material ``subdivs`` at their defaults (1.7):
the ray count grows with the square of each value, so local overrides make the cost of a
scene hard to predict and balance.

Example: ``SettingsDMCSampler { use_local_subdivs=1; }`` and ``BRDFVRayMtl m { reflect_subdivs=32; }``.
Fix: set ``use_local_subdivs=0`` (unsafe fix: changes the noise and the render time); V-Ray then
ignores the local values, which can be left as they are or removed.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Iterator

from ...diagnostics import Severity
from ...parse.values import values_equal
from ...schema import spec as schema_spec
from ..context import LintContext
from ..rule import Finding, rule
from ...parse.values import key_values as keys
from ._settings import is_ref, numbers, settings, show, shown, what
from ._usage import is_unused

PLUGIN, PARAM = "SettingsDMCSampler", "use_local_subdivs"
NOT_SAMPLING = frozenset({"photonSubdivs", "causticSubdivs", "flake_bin_subdivs", "tex_subdivs"})
CATEGORIES = frozenset({"BRDF", "LIGHT"})


@lru_cache(maxsize=None)
def sampling_subdivs(plugin_type: str) -> frozenset[str]:
    """The sampling ``*subdivs`` parameters (with a known default) of a BRDF or light type."""
    spec = schema_spec(plugin_type)
    if spec is None or spec.category not in CATEGORIES:
        return frozenset()
    return frozenset(name for name, ps in spec.params.items() if ps.default is not None
                     and name.lower().endswith("subdivs") and name not in NOT_SAMPLING)


def overrides(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins():
        wanted = sampling_subdivs(p.type)
        if not wanted or is_unused(ctx, p) or any(v == 0 for v in numbers(ctx.stored(p, "enabled", 1))):
            continue                    # unused (VR204's finding) or a light switched off: nothing samples it
        params = ctx.spec(p).params  # type: ignore[union-attr]  (a type with such parameters is known)
        changed = []
        for name in p.names():
            if name not in wanted:
                continue
            ps = params[name]
            value = ctx.stored(p, name)
            if is_ref(value):
                continue
            if any(not values_equal(v, ps.default) for v in keys(value)):
                changed.append((name, value, ps.default))
        if changed:
            listed = ", ".join(f"'{n}' {show(v)} (default {show(d)})" for n, v, d in changed)
            yield ctx.finding(f"{what(p)} sets {listed} while local subdivs are on: the guide recommends "
                              f"leaving subdivs at their defaults and disabling local subdivs", p, changed[0][0])


@rule("VR307", "local-subdivs", Severity.WARNING,
      "local subdivs are in use (SettingsDMCSampler.use_local_subdivs on)", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    found, absent_at = settings(ctx, PLUGIN)
    local = False
    if absent_at is not None:
        default = ctx.spec(PLUGIN).params[PARAM].default  # type: ignore[union-attr]
        if default:
            local = True
            yield ctx.finding(f"no '{PLUGIN}' in the scene, so '{PLUGIN}.{PARAM}' is the default {default}: the "
                              f"guide recommends 0, so that only the global subdivs are used", loc=absent_at)
    for p in found:
        value = ctx.value(p, PARAM)
        if is_ref(value) or not any(numbers(value)):
            continue
        local = True
        yield ctx.finding(f"'{PLUGIN}.{PARAM}' {shown(p, PARAM)}: the guide recommends 0, so that only the "
                          f"global subdivs are used", p, PARAM, fix=ctx.set_fix(p, PARAM, 0, safe=False))
    if local:
        yield from overrides(ctx)
