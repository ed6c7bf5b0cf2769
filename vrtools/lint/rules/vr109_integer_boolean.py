"""VR109 integer-boolean: a boolean parameter holding an integer other than 0 or 1.

Finds BOOL parameters written as 2, 3, ...: V-Ray's booleans are integers, and several are modes in
current V-Ray (``SettingsOptions.light_doDefaultLights=2``, ``SettingsRTEngine.stereo_mode=2``) even
where the facts still call them booleans.

Why: Usually deliberate (V-Ray's exporters write such values); worth a look only in hand-edited files.

Example: ``SettingsOptions { light_doDefaultLights=2; }``.
Fix: none needed when V-Ray wrote it; otherwise write 0 or 1.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import INTEGER_BOOLEAN
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(INTEGER_BOOLEAN.code, INTEGER_BOOLEAN.name, INTEGER_BOOLEAN.severity,
      "a boolean parameter holding an integer other than 0 or 1")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, INTEGER_BOOLEAN.code)
