"""VR410 physical-camera-conflict: CameraPhysical together with SettingsMotionBlur or SettingsCameraDof.

Finds a ``CameraPhysical`` (without ``dont_affect_settings=1``) in a scene whose
``SettingsMotionBlur`` or ``SettingsCameraDof`` has ``on=1``; one finding for each.

Why: The guide (6.11) says of both plugins "Note that this plugin conflicts with
``CameraPhysical``": with a physical camera, motion blur and depth of field are the camera's
``use_moblur`` and ``use_dof`` (guide 6.7), and the two set-ups fight over the same effect.

Example: ``CameraPhysical { f_number=8; }`` and ``SettingsCameraDof { on=1; }``.
Fix: turn the settings plugin off and use ``CameraPhysical.use_moblur`` / ``use_dof`` instead (or
remove the physical camera).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import flag, physical_cameras

_INSTEAD = {"SettingsMotionBlur": ("motion blur", "use_moblur"), "SettingsCameraDof": ("depth of field", "use_dof")}


@rule("VR410", "physical-camera-conflict", Severity.WARNING,
      "CameraPhysical together with SettingsMotionBlur or SettingsCameraDof turned on")
def check(ctx: LintContext) -> Iterator[Finding]:
    cameras = physical_cameras(ctx)
    if not cameras:
        return
    for type_name, (effect, param) in _INSTEAD.items():
        for p in ctx.plugins(type_name):
            on = flag(ctx, p, "on")
            if on != 0:
                yield ctx.finding(f"'{type_name}.on' is {on} while 'CameraPhysical' '{cameras[0].label}' is present: "
                                  f"the guide says the two conflict; use 'CameraPhysical.{param}' for {effect}",
                                  p, "on")
