"""Shared by the schema-backed rules (VR101-VR109, VR201-VR203): the schema check runs once per
scene and each rule keeps its own code; a finding keeps the severity the checker gave it (a dangling
reference in a fragment is information) unless the configuration sets one."""

from __future__ import annotations

from typing import Iterator

from ..context import LintContext
from ..rule import Finding


def schema_findings(ctx: LintContext, code: str) -> Iterator[Finding]:
    for d in ctx.schema_diagnostics:
        if d.code == code:
            yield ctx.finding(d.message, loc=d.loc, pointer=d.pointer, severity=d.severity)
