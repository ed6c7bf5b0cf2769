"""VR106 duplicate-singleton: a singleton settings plugin defined twice.

Finds settings plugins that V-Ray expects once (SettingsGI, SettingsOutput, ...) defined under
several names.

Why: Only one instance is used, and which one is not obvious.

Example: ``SettingsGI a {on=1;}`` and ``SettingsGI b {on=0;}``.
Fix: keep one instance.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import DUPLICATE_SINGLETON
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(DUPLICATE_SINGLETON.code, DUPLICATE_SINGLETON.name, DUPLICATE_SINGLETON.severity,
      "a singleton settings plugin defined twice")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, DUPLICATE_SINGLETON.code)
