"""VR301 deprecated-plugin: a plugin the guide says not to use.

Finds instances of the plugins the schema overlay lists as deprecated (``LightAmbient``,
``MtlDiffuse``, ``SettingsImageFilter``, ...) and of any plugin whose type ends in ``ASGVIS``,
and says what to use instead.

Why: They exist only so old scenes keep loading (guide 5.: ``MtlDiffuse`` and the ``_ASGVIS``
plugins; 3.: ``LightAmbient`` is a fake effect; 6.2: ``SettingsImageFilter`` is deprecated). New
scenes should use the plugins that replaced them, which V-Ray keeps improving.

Example: ``MtlDiffuse m { diffuse=Color(0.5, 0.5, 0.5); }`` connected to ``Node.material``.
Fix: rebuild the plugin with its replacement (``BRDFDiffuse -> MtlSingleBRDF`` here); there is no
automatic fix, since the replacement's parameters differ.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...schema import overlay
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import what


def deprecation(ctx: LintContext, type_name: str) -> overlay.Deprecation | None:
    spec = ctx.spec(type_name)
    if spec is not None:
        return spec.deprecation
    # an unknown type is reported by VR101; the ASGVIS suffix still marks it as legacy
    return overlay.DEPRECATED_SUFFIX_REASON if type_name.endswith(overlay.DEPRECATED_SUFFIX) else None


@rule("VR301", "deprecated-plugin", Severity.WARNING, "a plugin the guide says not to use")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins():
        dep = deprecation(ctx, p.type)
        if dep is not None:
            yield ctx.finding(f"{what(p)} should not be used: {dep.reason}; use {dep.instead} instead", p)
