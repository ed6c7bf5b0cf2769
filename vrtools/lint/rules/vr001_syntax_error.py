"""VR001 syntax-error: the file is not valid .vrscene text.

Finds every error the recovering reader meets (missing ``;``, unclosed block, unknown value
type, bad payload alphabet, ...); the text around it is still linted.

Why: V-Ray stops loading at the first such error (``Error in file "x.vrscene", line 12``), so the
render fails on the farm or, worse, renders without the plugins after the error.

Example: ``visible=1`` with no ``;`` before the next parameter.
Fix: correct the text at the reported position.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule


@rule("VR001", "syntax-error", Severity.ERROR, "the file is not valid .vrscene text")
def check(ctx: LintContext) -> Iterator[Finding]:
    for err in ctx.scene.errors:
        if err.kind == "syntax":
            yield ctx.finding(err.message, loc=err.loc)
