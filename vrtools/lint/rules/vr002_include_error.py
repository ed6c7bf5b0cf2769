"""VR002 include-error: an ``#include`` that cannot be followed.

Finds include cycles, includes that leave the allowed root folder and included files that cannot
be read. (A missing included file is VR205 missing-file.)

Why: V-Ray either fails on these or silently renders the scene without the included plugins.
An include outside the allowed root is vrtools' own safety limit, not V-Ray's (V-Ray follows it):
vrtools did not read that file, so it is a warning, and information in a fragment (a file with no
settings or RenderView, meant to be included: lint it through the scene that includes it).

Example: ``a.vrscene`` includes ``b.vrscene`` which includes ``a.vrscene`` again.
Fix: break the cycle, or move the included file below the scene's folder.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ...schema.checker import is_fragment
from ..context import LintContext
from ..rule import Finding, rule


@rule("VR002", "include-error", Severity.ERROR, "an #include cannot be followed")
def check(ctx: LintContext) -> Iterator[Finding]:
    fragment = None
    for err in ctx.scene.errors:
        if err.kind != "include" or "does not exist" in err.message:
            continue
        if "outside the allowed root" in err.message:
            if fragment is None:
                fragment = is_fragment(ctx.scene)
            severity = Severity.INFO if fragment else Severity.WARNING
            yield ctx.finding(f"{err.message}: not followed, so vrtools did not check it (V-Ray follows it)",
                              loc=err.loc, severity=severity)
            continue
        yield ctx.finding(err.message, loc=err.loc)
