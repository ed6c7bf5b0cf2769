"""VR107 legacy-parameter: a parameter only older V-Ray versions know.

Finds parameters that V-Ray's own older exporters write and current V-Ray no longer has.

Why: Harmless, but the setting has no effect in current V-Ray.

Example: ``SettingsImageSampler { dmc_show_samples=0; }``.
Fix: remove it (safe fix).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule("VR107", "legacy-parameter", Severity.INFO, "a parameter only older V-Ray versions know", fix="safe")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, "VR107", removable=True)
