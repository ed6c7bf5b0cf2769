"""VR414 camera-roll: the camera's up direction disagrees with the scene's up axis.

The scene's up axis is ``SettingsUnitsInfo.scene_upDir`` (+Z when left out, guide 6.6). Finds a
render ``RenderView`` whose up direction (its transform's second axis) is rolled more than 45
degrees away from the scene's up axis as seen through the lens. Cameras looking almost straight
along the up axis (within about 18 degrees), where roll is a free choice, are not checked.

Why: The guide (1.6, 6.6) warns that scenes from Y-up applications need the up axis set. A camera
from a Y-up app in a scene left at V-Ray's Z-up default renders the frame on its side, and a sun
or half dome (VR604) lights it from the side.

Example: ``SettingsUnitsInfo { scene_upDir=Vector(0, 0, 1); }`` with a RenderView whose up is +X.
Fix: set ``scene_upDir`` to the app's up axis, or fix the camera; no automatic fix.
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ...parse.values import Transform, Vector, first_key
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number

MAX_ROLL_DEG = 45.0
ALONG_UP = 0.95          # |cos| between view and up axis above which roll is not checked


def _scene_up(ctx: LintContext) -> np.ndarray:
    for p in ctx.plugins("SettingsUnitsInfo"):
        v = first_key(ctx.stored(p, "scene_upDir"))
        if isinstance(v, Vector):
            return np.asarray(tuple(v), dtype=np.float64)
    return np.array([0.0, 0.0, 1.0])


@rule("VR414", "camera-roll", Severity.WARNING, "the camera is rolled against the scene's up axis")
def check(ctx: LintContext) -> Iterator[Finding]:
    up = _scene_up(ctx)
    if not np.isfinite(up).all() or np.linalg.norm(up) == 0:
        return
    up = up / np.linalg.norm(up)
    for view in ctx.plugins("RenderView"):
        if number(ctx.value(view, "dont_affect_settings")) == 1:
            continue
        t = first_key(ctx.stored(view, "transform"))
        if not isinstance(t, Transform):
            continue
        cols = np.asarray([tuple(c) for c in t.matrix.columns], dtype=np.float64)
        cam_up, look = cols[1], -cols[2]
        if not np.isfinite(cols).all() or np.linalg.norm(cam_up) == 0 or np.linalg.norm(look) == 0:
            continue
        cam_up, look = cam_up / np.linalg.norm(cam_up), look / np.linalg.norm(look)
        if abs(float(look @ up)) > ALONG_UP:
            continue
        seen = up - (up @ look) * look                # the scene's up as seen through the lens
        seen /= np.linalg.norm(seen)
        roll = math.degrees(math.acos(max(-1.0, min(1.0, float(seen @ cam_up)))))
        if roll > MAX_ROLL_DEG:
            axis = "scene_upDir" if any(ctx.is_set(p, "scene_upDir") for p in ctx.plugins("SettingsUnitsInfo")) \
                else "the default +Z (no scene_upDir)"
            yield ctx.finding(f"RenderView '{view.label}' is rolled {roll:.0f} degrees against the scene's up axis "
                              f"({axis}): the image renders on its side or upside down; expected the camera's up "
                              "within 45 degrees of it", view, "transform")
