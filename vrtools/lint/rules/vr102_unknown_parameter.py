"""VR102 unknown-parameter: a parameter the plugin does not have.

Finds parameters the plugin type does not have, with the closest real name.

Why: V-Ray ignores unknown parameters, so a misspelt setting silently keeps its default.

Example: ``BRDFVRayMtl m { colour=Color(1, 0, 0); }``.
Fix: use the suggested name.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import UNKNOWN_PARAMETER
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(UNKNOWN_PARAMETER.code, UNKNOWN_PARAMETER.name, UNKNOWN_PARAMETER.severity,
      "a parameter the plugin does not have")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, UNKNOWN_PARAMETER.code)
