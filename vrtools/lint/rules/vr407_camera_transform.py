"""VR407 camera-transform: a RenderView transform that is not a rotation plus a translation.

Finds ``RenderView`` transforms (every key of an animated one) whose 3x3 matrix scales (a column
not of length 1, within 1e-3), shears (two columns not at right angles: their dot product above
1e-3) or mirrors (a negative determinant).

Why: The guide (2) defines the camera ``transform`` as "a transformation (rotation +
translation)", +Y up and -Z the view direction. A scaled or sheared camera distorts the image
and its depth of field; a mirrored one renders the scene flipped left to right.

Example: ``RenderView cam { transform=Transform(Matrix(Vector(2, 0, 0), Vector(0, 2, 0),
Vector(0, 0, 2)), Vector(0, 0, 10)); }``.
Fix: export the camera without scale (freeze or remove the scale on the camera and its parents).
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ...parse.values import Transform, keyframes
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import at_time, fmt

TOL = 1e-3


def problem(t: Transform) -> str | None:
    """What keeps the matrix from being a rotation, or None."""
    m = np.asarray(t.matrix.array, dtype=np.float64)
    if not np.all(np.isfinite(m)):
        return "it holds a non-finite number"
    lengths = np.linalg.norm(m, axis=0)
    bad = np.flatnonzero(np.abs(lengths - 1.0) > TOL)
    if bad.size:
        i = int(bad[0])
        return f"column {i + 1} has length {fmt(lengths[i])} (a scale; expected 1)"
    gram = m.T @ m
    for i, j in ((0, 1), (0, 2), (1, 2)):
        if abs(gram[i, j]) > TOL:
            return f"columns {i + 1} and {j + 1} are not at right angles (a shear; dot product {fmt(gram[i, j])})"
    det = float(np.linalg.det(m))
    if det < 0:
        return f"it mirrors the image (determinant {fmt(det)})"
    return None


@rule("VR407", "camera-transform", Severity.WARNING,
      "a RenderView transform with scale, shear or a reflection")
def check(ctx: LintContext) -> Iterator[Finding]:
    for view in ctx.plugins("RenderView"):
        for t, value in keyframes(ctx.value(view, "transform")):
            if not isinstance(value, Transform):
                continue
            why = problem(value)
            if why is not None:
                yield ctx.finding(f"'RenderView.transform' of '{view.label}' is not a rotation{at_time(t)}: "
                                  f"{why}", view, "transform")
                break
