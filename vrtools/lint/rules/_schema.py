"""Shared by the schema-backed rules (VR101-VR107, VR201-VR203): the schema check runs once per
scene and each rule keeps its own code."""

from __future__ import annotations

from typing import Iterator

from ..context import LintContext
from ..rule import Finding


def schema_findings(ctx: LintContext, code: str, removable: bool = False) -> Iterator[Finding]:
    for d in ctx.schema_diagnostics:
        if d.code != code:
            continue
        fix = None
        if removable and d.pointer and "/" in d.pointer:
            head, param = d.pointer.split("/", 1)
            plugin = ctx.scene.get(head.split("@", 1)[1])
            if plugin is not None:
                fix = ctx.delete_fix(plugin, param, safe=True)
        yield ctx.finding(d.message, loc=d.loc, pointer=d.pointer, fix=fix)
