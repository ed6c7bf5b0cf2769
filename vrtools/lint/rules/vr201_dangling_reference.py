"""VR201 dangling-reference: a reference to a plugin that is not defined.

Finds references (``geometry=Mesh_1;``, ``List(a, b)``, ``Tex::out``) to names no block defines,
with the closest defined name.

Why: V-Ray drops the connection: black materials, missing objects.

Example: ``Node n { geometry=mesh_01; }`` with only ``mesh_1`` defined.
Fix: correct the name or add the missing plugin (an #include?).
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import DANGLING_REFERENCE
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(DANGLING_REFERENCE.code, DANGLING_REFERENCE.name, DANGLING_REFERENCE.severity,
      "a reference to a plugin that is not defined")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, DANGLING_REFERENCE.code)
