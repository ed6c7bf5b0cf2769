"""VR203 unknown-output: a ``plugin::output`` the plugin does not have.

Finds output references naming an output (or parameter) the target plugin does not have.

Why: V-Ray cannot connect the output and the slot gets its default.

Example: ``diffuse=Checker::colour;``.
Fix: use one of the listed outputs.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import UNKNOWN_OUTPUT
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(UNKNOWN_OUTPUT.code, UNKNOWN_OUTPUT.name, UNKNOWN_OUTPUT.severity,
      "a plugin::output the plugin does not have")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, UNKNOWN_OUTPUT.code)
