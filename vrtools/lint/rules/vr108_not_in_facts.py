"""VR108 not-in-facts: a plugin or parameter vrtools' facts do not list, written by V-Ray itself.

Finds plugin types and parameters that the V-Ray plugin facts behind vrtools lack, in a file whose
header says a V-Ray exporter wrote it (or that V-Ray's exporters are known to write). The facts lag
current V-Ray, so this is information, never a problem of the scene: V-Ray wrote it and reads it.

Why: Tells you vrtools did not check that value; nothing for V-Ray to do.

Example: ``SettingsRTEngine { enable_cpu_interop=0; }`` in a V-Ray 4.20 export.
Fix: none needed.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import NOT_IN_FACTS
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(NOT_IN_FACTS.code, NOT_IN_FACTS.name, NOT_IN_FACTS.severity,
      "a plugin or parameter V-Ray wrote that vrtools' facts do not list")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, NOT_IN_FACTS.code)
