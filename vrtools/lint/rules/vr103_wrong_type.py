"""VR103 wrong-type: a value of the wrong type.

Finds values whose kind the parameter's type does not accept (a string for a float, a Color
for a Transform, a non-integral number for an int, a bool that is not 0 or 1), inside
``interpolate`` keys too. Texture slots accept plain values, plugins and ``plugin::output``.

Why: V-Ray rejects the value or reads it as something else.

Example: ``RenderView v { fov="wide"; }``.
Fix: write a value of the parameter's type (see ``vrtool schema PLUGIN``).
"""

from __future__ import annotations

from typing import Iterator

from ...schema.checker import WRONG_TYPE
from ..context import LintContext
from ..rule import Finding, rule
from ._schema import schema_findings


@rule(WRONG_TYPE.code, WRONG_TYPE.name, WRONG_TYPE.severity,
      "a value of the wrong type")
def check(ctx: LintContext) -> Iterator[Finding]:
    yield from schema_findings(ctx, WRONG_TYPE.code)
