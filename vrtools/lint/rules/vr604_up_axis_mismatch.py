"""VR604 up-axis-mismatch: the sun, or a half dome, disagrees with the scene's up axis.

The scene's up axis is ``SettingsUnitsInfo.scene_upDir``, +Z when left out (guide 6.6). Finds:

- a ``SunLight`` whose ``up_vector`` (default +Z) points another way (more than about 2.5
  degrees off), reported at its ``up_vector``;
- in a scene with such a sun, each ``LightDome`` with ``dome_spherical`` off: a half dome is
  centered on ``scene_upDir`` (guide A.1 LightDome), so with two up axes in the scene one of
  the dome and the sun lights it from the side. A half dome alone says nothing about which axis
  is up (a Z-up scene needs no ``scene_upDir``), so it is not reported otherwise.

Why: The guide says to set ``up_vector`` to (0, 1, 0) "if your scene up-axis is +Y to have
correct lighting" (A.1 SunLight): the sun's color and the sky depend on its elevation above the
horizon, measured against ``up_vector``. V-Ray's default up axis is Z, but scenes from Y-up
applications need it set (guide 1.6, 6.6).

Example: ``SettingsUnitsInfo { scene_upDir=Vector(0, 1, 0); }`` and a ``SunLight`` without
``up_vector``.
Fix: make them agree. When the file writes ``scene_upDir``, the unsafe fix sets the sun's
``up_vector`` to it (the lighting changes); when it does not, the intended axis is unclear and
there is no automatic fix.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ...parse.values import Vector
from ..context import LintContext
from ..rule import Finding, rule
from ...parse.values import key_values as keys
from ._settings import numbers, scene_up, show, vector, what

COS_TOLERANCE = 0.999  # about 2.5 degrees


def unit(v: tuple[float, float, float] | None) -> np.ndarray | None:
    if v is None:
        return None
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    return a / n if n > 1e-9 else None


@rule("VR604", "up-axis-mismatch", Severity.WARNING, "the sun, or a half dome, disagrees with the scene's up axis",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    suns = ctx.plugins("SunLight")
    if not suns:
        return  # both findings need a sun that disagrees
    up_raw, units = scene_up(ctx)
    up = unit(up_raw)
    if up is None or up_raw is None:
        return
    declared = units is not None and "scene_upDir" in units
    up_text = f"'SettingsUnitsInfo.scene_upDir' is {show(Vector(*up_raw))}" + ("" if declared else " (default)")
    off: list[tuple[str, str]] = []
    for sun in suns:
        value = ctx.value(sun, "up_vector")
        dirs = [unit(vector(v)) for v in keys(value)]
        bad = [d for d in dirs if d is not None and float(np.dot(d, up)) < COS_TOLERANCE]
        if not bad:
            continue
        state = show(value) + ("" if "up_vector" in sun else " (default)")
        off.append((what(sun), state))
        fix = ctx.set_fix(sun, "up_vector", Vector(*up_raw), safe=False) if declared else None
        yield ctx.finding(f"{what(sun)} has 'up_vector' {state} but {up_text}: the sun's elevation is measured "
                          f"against the wrong up axis; set both to the scene's up axis", sun, "up_vector", fix=fix)
    if not off:
        return
    sun_what, sun_state = off[0]
    for dome in ctx.plugins("LightDome"):
        if any(numbers(ctx.value(dome, "dome_spherical"))):
            continue
        yield ctx.finding(f"{what(dome)} is a half dome centered on the scene up axis ({up_text}), but "
                          f"{sun_what} has 'up_vector' {sun_state}: set 'scene_upDir' to the scene's real up "
                          f"axis, or make the dome spherical", dome, "dome_spherical")
