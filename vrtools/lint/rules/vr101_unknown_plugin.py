"""VR101 unknown-plugin: a plugin type V-Ray does not know.

Finds blocks whose type is not a V-Ray plugin vrtools knows (a typo, a third-party plugin, or
non-V-Ray blocks some exporters write, such as Blender's ``Asset``).

Why: V-Ray skips unknown plugin types with a warning: whatever the block was meant to do is lost.

Example: ``BRDFVrayMtl m { ... }`` (lower-case r).
Fix: correct the type name; ignore the rule for files that carry known third-party plugins.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import UNKNOWN_PLUGIN
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(UNKNOWN_PLUGIN.code, UNKNOWN_PLUGIN.name, UNKNOWN_PLUGIN.severity,
      "a plugin type V-Ray does not know")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, UNKNOWN_PLUGIN.code)
