"""VR105 out-of-range: a value outside the parameter's range.

Finds numbers outside a parameter's hard range (the facts' min/max), except documented special
values such as ``SettingsCamera.fov=-1``.

Why: V-Ray clamps such values or produces implausible results.

Example: ``BRDFVRayMtl m { reflect_glossiness=1.5; }``.
Fix: bring the value into range.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import OUT_OF_RANGE
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(OUT_OF_RANGE.code, OUT_OF_RANGE.name, OUT_OF_RANGE.severity,
      "a value outside the parameter's range")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, OUT_OF_RANGE.code)
