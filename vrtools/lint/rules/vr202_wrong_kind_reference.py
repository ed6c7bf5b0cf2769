"""VR202 wrong-kind-reference: a reference to a plugin of the wrong kind.

Finds references to plugins of a kind the slot does not take: a BRDF in ``Node.material``, a
material in ``Node.geometry``, a non-UVWGen in a ``uvwgen`` slot, ...

Why: V-Ray rejects the connection.

Example: ``Node n { material=brdf1; }`` where ``brdf1`` is a BRDFDiffuse.
Fix: insert the missing link, e.g. a MtlSingleBRDF around the BRDF.
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import WRONG_KIND_REFERENCE
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(WRONG_KIND_REFERENCE.code, WRONG_KIND_REFERENCE.name, WRONG_KIND_REFERENCE.severity,
      "a reference to a plugin of the wrong kind")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, WRONG_KIND_REFERENCE.code)
