"""VR104 bad-enum: an enum value the parameter does not have.

Finds enum parameters set to a value outside their list (bit-flag enums accept combinations).

Why: V-Ray falls back to a default or misbehaves.

Example: ``SettingsImageSampler { type=7; }``.
Fix: use one of the listed values.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import BAD_ENUM
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(BAD_ENUM.code, BAD_ENUM.name, BAD_ENUM.severity,
      "an enum value the parameter does not have")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, BAD_ENUM.code)
