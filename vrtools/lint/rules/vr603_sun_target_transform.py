"""VR603 sun-target-transform: a SunLight without target_transform.

Finds ``SunLight`` plugins that leave ``target_transform`` out.

Why: The guide says of ``target_transform``: "Currently doesn't make a difference. Don't leave
uninitialized - set an identity transform" (A.1 SunLight). Writing it keeps the scene valid for
V-Ray versions that do use it.

Example: ``SunLight sun { transform=...; }`` with no ``target_transform``.
Fix: set ``target_transform`` to the identity transform (safe fix: the identity is also the
schema default, so the render does not change).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...parse.values import Transform
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import what

PARAM = "target_transform"


@rule("VR603", "sun-target-transform", Severity.INFO, "a SunLight without target_transform", fix="safe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins("SunLight"):
        if PARAM not in p:
            yield ctx.finding(f"{what(p)} has no '{PARAM}': the guide says not to leave it uninitialized and "
                              f"to set an identity transform", p,
                              fix=ctx.set_fix(p, PARAM, Transform(), safe=True,
                                              description=f"set {p.label}.{PARAM} to the identity transform"))
