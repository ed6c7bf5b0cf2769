"""VR303 node-material-not-single-brdf: a Node's material is not a MtlSingleBRDF.

Finds ``Node.material`` referring to a plugin of another type (``MtlMulti``, ``Mtl2Sided``,
``MtlDiffuse``, ...). References to missing plugins are left to VR201, and references to
non-materials (a BRDF, a texture) to VR202.

Why: The guide says to "always connect a MtlSingleBRDF instance to the Node::material slot"
(5.) and that ``Node.material`` "should always be a MtlSingleBRDF" (A.1 Node). Other materials
are meant to be plugged into ``MtlSingleBRDF.brdf``, which accepts any Mtl plugin.

Example: ``Node n { material=multi; }`` with ``MtlMulti multi { ... }``.
Fix: add ``MtlSingleBRDF wrap { brdf=multi; }`` and set ``Node.material=wrap`` (no automatic fix).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ...parse.values import key_values as keys

WANTED = "MtlSingleBRDF"


@rule("VR303", "node-material-not-single-brdf", Severity.WARNING, "a Node's material is not a MtlSingleBRDF")
def check(ctx: LintContext) -> Iterator[Finding]:
    for node in ctx.plugins("Node"):
        if "material" not in node:
            continue
        for v in keys(ctx.stored(node, "material")):
            name = getattr(v, "name", None) or getattr(v, "plugin", None)
            target = ctx.scene.get(name) if isinstance(name, str) else None
            if target is None or target.type == WANTED:
                continue
            spec = ctx.spec(target)
            if spec is None or spec.category != "MATERIAL":
                continue
            yield ctx.finding(f"'{node.label}.material' is '{target.label}', a '{target.type}': the guide "
                              f"says a Node's material should always be a '{WANTED}' (wrap it in "
                              f"'{WANTED}.brdf')", node, "material")
            break
