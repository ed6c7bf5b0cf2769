"""VR002 include-error: an ``#include`` that cannot be followed.

Finds include cycles, includes that leave the allowed root folder and included files that cannot
be read. (A missing included file is VR205 missing-file.)

Why: V-Ray either fails on these or silently renders the scene without the included plugins.

Example: ``a.vrscene`` includes ``b.vrscene`` which includes ``a.vrscene`` again.
Fix: break the cycle, or move the included file below the scene's folder.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule


@rule("VR002", "include-error", Severity.ERROR, "an #include cannot be followed")
def check(ctx: LintContext) -> Iterator[Finding]:
    for err in ctx.scene.errors:
        if err.kind == "include" and "does not exist" not in err.message:
            yield ctx.finding(err.message, loc=err.loc)
