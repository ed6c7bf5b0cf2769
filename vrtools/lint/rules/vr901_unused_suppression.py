"""VR901 unused-suppression: a ``// vrtool: noqa`` or ``disable`` comment that suppresses nothing.

Finds suppression comments whose codes no finding on their line (or in their region) has.

Why: stale suppressions hide the next real problem on that line.

Example: ``fov=0.8;  // vrtool: noqa VR406`` after the fov was fixed.
Fix: delete the comment.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule


@rule("VR901", "unused-suppression", Severity.WARNING, "a suppression comment that suppresses nothing")
def check(ctx: LintContext) -> Iterator[Finding]:
    return iter(())  # the engine reports these after applying suppressions
